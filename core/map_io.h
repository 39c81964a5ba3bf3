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
// absolute), with nav2_map_server's (Humble..Jazzy) pixel rules. `image`, `resolution` (> 0)
// and `origin` ([x, y, yaw], finite) are required; `negate` (0/1/true/false, default 0),
// `occupied_thresh` and `free_thresh` (in [0, 1], free < occupied, defaults 0.65 and 0.25) and
// `mode` (trinary, the default; scale; raw; any case) are optional. A pixel's shade is the mean
// of its colour channels on [0, 1]; p = 1 - shade (shade when negated).
//   trinary: p > occupied_thresh -> 100, p < free_thresh -> 0, else -1; an alpha channel is
//            averaged in with the colour channels, as nav2 does.
//   scale:   any transparency -> -1; otherwise as trinary, but p between the thresholds maps
//            linearly to rint(0..100).
//   raw:     the 8-bit value itself when in [0, 100], else -1 (negate and alpha ignored).
// Image row 0 (the top) becomes grid row height - 1. 8- and 16-bit images with 1 to 4 channels
// are read (PGM, PNG, PPM, PAM, ... whatever OpenCV decodes). Throws MapFileError on any
// malformed or missing file or field.
MapFile LoadMap(const std::filesystem::path& yaml_path);

// Writes "grid" as "yaml_path" plus an image beside it with the same stem, in "mode", the way
// nav2_map_saver does; the YAML names the image by file name only. Each file is written to a
// temporary beside it and renamed into place.
//   trinary: PGM; values <= 25 -> 254, >= 65 -> 0, others and unknown -> 205. The YAML says
//            occupied_thresh 0.65 and free_thresh 0.196 (nav2 writes 0.25, with which its own
//            205 would reload as free), so -1/0/100 grids round-trip exactly.
//   scale:   PNG with alpha; grey rint(255 * (100 - v) / 100), unknown transparent; thresholds
//            0.65 / 0.25. Reloading keeps -1, 0 and 100; values in between come back rescaled.
//   raw:     PGM; the value itself, out of [0, 100] -> 255; any -1..100 grid round-trips.
// Origin yaw is written as 0. Throws MapFileError (an empty grid, an unwritable path).
void SaveMap(const OccupancyGrid& grid, const std::filesystem::path& yaml_path,
             MapMode mode = MapMode::kTrinary);

}  // namespace vorex
