#include "storage/map_codec.h"

#include <zlib.h>

#include <array>
#include <limits>
#include <string>

#include "storage/sqlite.h"

namespace vorex {
namespace {

// Run-length matching (Z_RLE: matches at distance one only) suits occupancy grids, which are
// long runs of -1, 0 and 100: on a 4096 x 4096 map it is about 3x faster than the default
// strategy at level 1 and smaller (16 KB for an all-unknown map instead of 73 KB).
constexpr int kLevel = Z_BEST_SPEED;
constexpr int kZlibWindowBits = 15;  // a zlib (RFC 1950) stream, as compress() writes
constexpr int kMemLevel = 8;         // zlib's default

}  // namespace

std::vector<uint8_t> CompressCells(std::span<const uint8_t> cells) {
  const auto fail = [&](int rc) {
    return StorageError("cannot compress a map snapshot of " + std::to_string(cells.size()) +
                        " cells (zlib error " + std::to_string(rc) + ")");
  };
  if (cells.size() > std::numeric_limits<uInt>::max()) throw fail(Z_BUF_ERROR);
  z_stream stream{};
  const int init = deflateInit2(&stream, kLevel, Z_DEFLATED, kZlibWindowBits, kMemLevel, Z_RLE);
  if (init != Z_OK) throw fail(init);
  stream.next_in = const_cast<Bytef*>(cells.data());  // zlib's API is not const-correct
  stream.avail_in = static_cast<uInt>(cells.size());
  // Through a small buffer: a map compresses 100-1000x, and a buffer of deflateBound bytes
  // (more than the cells) would cost more to allocate and touch than the compression.
  std::vector<uint8_t> out;
  std::array<uint8_t, 64 * 1024> chunk;
  int rc = Z_OK;
  while (rc == Z_OK) {
    stream.next_out = chunk.data();
    stream.avail_out = static_cast<uInt>(chunk.size());
    rc = deflate(&stream, Z_FINISH);
    out.insert(out.end(), chunk.data(), stream.next_out);
  }
  deflateEnd(&stream);
  if (rc != Z_STREAM_END) throw fail(rc);
  return out;
}

std::vector<uint8_t> DecompressCells(std::span<const uint8_t> compressed, size_t cell_count) {
  // One byte more than expected, so that a stream holding more cells is seen.
  std::vector<uint8_t> cells(cell_count + 1);
  uLongf size = static_cast<uLongf>(cells.size());
  uLong consumed = static_cast<uLong>(compressed.size());
  const int rc = uncompress2(cells.data(), &size, compressed.data(), &consumed);
  if (rc != Z_OK || size != cell_count || consumed != compressed.size()) {
    std::string why;
    if (rc == Z_OK && size > cell_count) {
      why = "it holds more cells";
    } else if (rc == Z_OK && size < cell_count) {
      why = "it holds " + std::to_string(size) + " cells";
    } else if (rc == Z_OK) {
      why = "bytes follow the end of its stream";
    } else if (rc == Z_DATA_ERROR || rc == Z_BUF_ERROR) {
      why = "it is truncated or corrupt";
    } else {
      why = "zlib error " + std::to_string(rc);
    }
    throw StorageError("compressed map cells do not decode to the expected " +
                       std::to_string(cell_count) + " cells: " + why);
  }
  cells.resize(cell_count);
  return cells;
}

uint32_t CellsCrc32(std::span<const uint8_t> cells) {
  // crc32_z takes a size_t length: maps beyond 4 GiB cells need no chunking.
  return static_cast<uint32_t>(crc32_z(crc32_z(0, nullptr, 0), cells.data(), cells.size()));
}

}  // namespace vorex
