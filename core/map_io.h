#pragma once
// ROS map_server files: a YAML description and a PGM image (nav2_map_server semantics).

#include <filesystem>
#include <stdexcept>
#include <string>

#include "core/occupancy_grid.h"

namespace vorex {

enum class MapMode { kTrinary, kScale, kRaw };

// A map file could not be read or written. what() names the file and, for a bad field, the
// field: "depot.yaml: field 'resolution': expected a positive number, got 'abc'".
class MapFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct MapFile {
  OccupancyGrid grid;
  MapMode mode = MapMode::kTrinary;
  double origin_yaw = 0.0;  // [rad], as written in the YAML; vorex grids do not rotate
};

// Loads "yaml_path" and the image it names (a path relative to the YAML's folder, or
// absolute). Accepts `image`, `resolution`, `origin`, `negate`, `occupied_thresh`,
// `free_thresh` and `mode` (trinary, the default; scale; raw) as nav2_map_server does.
// Throws MapFileError on any malformed or missing file or field.
MapFile LoadMap(const std::filesystem::path& yaml_path);

// Writes "grid" as "yaml_path" plus a PGM beside it with the same stem, in "mode" (as
// nav2_map_saver: trinary writes 254 free, 0 occupied, 205 unknown). Throws MapFileError.
void SaveMap(const OccupancyGrid& grid, const std::filesystem::path& yaml_path,
             MapMode mode = MapMode::kTrinary);

}  // namespace vorex
