#pragma once
// The compression of map snapshot cells in the database (map_snapshots.encoding 'zlib'): a zlib
// stream (RFC 1950, with its Adler-32 check) of the row-major int8 cells, and the CRC-32 of the
// uncompressed cells (map_snapshots.cells_crc32) that recognises an unchanged map.

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace vorex {

// "cells" compressed (zlib's fast run-length strategy: occupancy grids are long runs of -1, 0
// and 100). Throws StorageError only if zlib fails (out of memory).
std::vector<uint8_t> CompressCells(std::span<const uint8_t> cells);
// The cells of "compressed". Throws StorageError when it is not a complete zlib stream of
// exactly "cell_count" bytes (a truncated, corrupt or oversized blob).
std::vector<uint8_t> DecompressCells(std::span<const uint8_t> compressed, size_t cell_count);
// The CRC-32 of "cells" (ISO-HDLC, as zlib, gzip and Python's zlib.crc32 compute it).
uint32_t CellsCrc32(std::span<const uint8_t> cells);

}  // namespace vorex
