#include "storage/map_codec.h"

#include <zlib.h>

#include <string>

#include "storage/sqlite.h"

namespace vorex {
namespace {

// Level 1 compresses a typical merged map 100-1000x at a few hundred MB/s; higher levels gain
// little on such runs and cost several times the time, on the hub's thread.
constexpr int kLevel = Z_BEST_SPEED;

}  // namespace

std::vector<uint8_t> CompressCells(std::span<const uint8_t> cells) {
  uLongf size = compressBound(static_cast<uLong>(cells.size()));
  std::vector<uint8_t> out(size);
  const int rc =
      compress2(out.data(), &size, cells.data(), static_cast<uLong>(cells.size()), kLevel);
  if (rc != Z_OK) {
    throw StorageError("cannot compress a map snapshot of " + std::to_string(cells.size()) +
                       " cells (zlib error " + std::to_string(rc) + ")");
  }
  out.resize(size);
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
