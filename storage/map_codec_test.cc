#include "storage/map_codec.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <random>
#include <string_view>

#include "storage/sqlite.h"

namespace vorex {
namespace {

using ::testing::HasSubstr;

std::vector<uint8_t> MapLikeCells(size_t count) {
  std::vector<uint8_t> cells(count, 0xff);
  for (size_t i = 0; i < count / 2; ++i) cells[i] = i % 97 < 3 ? 100 : 0;
  return cells;
}

TEST(MapCodecTest, RoundTripsBitForBitAndCompressesMapLikeCells) {
  const std::vector<uint8_t> cells = MapLikeCells(200000);
  const std::vector<uint8_t> compressed = CompressCells(cells);
  EXPECT_LT(compressed.size() * 50, cells.size()) << compressed.size() << " bytes";
  EXPECT_EQ(DecompressCells(compressed, cells.size()), cells);

  std::mt19937 random(4);
  std::vector<uint8_t> noise(5000);
  for (uint8_t& b : noise) b = static_cast<uint8_t>(random());
  EXPECT_EQ(DecompressCells(CompressCells(noise), noise.size()), noise);
  EXPECT_TRUE(DecompressCells(CompressCells({}), 0).empty());
}

TEST(MapCodecTest, RefusesABlobThatIsNotExactlyTheExpectedCells) {
  const std::vector<uint8_t> cells = MapLikeCells(4096);
  const std::vector<uint8_t> compressed = CompressCells(cells);
  const auto error = [](std::span<const uint8_t> blob, size_t count) -> std::string {
    try {
      DecompressCells(blob, count);
    } catch (const StorageError& e) {
      return e.what();
    }
    return "decoded";
  };
  EXPECT_THAT(error(compressed, cells.size() + 1), HasSubstr("holds 4096 cells"));
  EXPECT_THAT(error(compressed, cells.size() - 1), HasSubstr("more cells"));
  EXPECT_THAT(error(std::span(compressed).first(compressed.size() - 3), cells.size()),
              HasSubstr("truncated or corrupt"));
  std::vector<uint8_t> trailing = compressed;
  trailing.push_back(0);
  EXPECT_THAT(error(trailing, cells.size()), HasSubstr("bytes follow the end"));
  std::vector<uint8_t> flipped = compressed;
  flipped[flipped.size() / 2] ^= 0x55;
  EXPECT_NE(error(flipped, cells.size()), "decoded");
  const std::string_view text = "not zlib at all";
  EXPECT_THAT(error(std::span(reinterpret_cast<const uint8_t*>(text.data()), text.size()), 10),
              HasSubstr("corrupt"));
}

TEST(MapCodecTest, Crc32IsTheStandardOne) {
  const std::string_view check = "123456789";  // the CRC catalogue's check input
  EXPECT_EQ(CellsCrc32(std::span(reinterpret_cast<const uint8_t*>(check.data()), check.size())),
            0xCBF43926u);
  EXPECT_EQ(CellsCrc32({}), 0u);
}

}  // namespace
}  // namespace vorex
