#pragma once
// One stored episode as an MCAP file (the `ros2` profile, `cdr` messages, `ros2msg` schemas;
// web_export/mcap_writer.h) that Foxglove Studio and Lichtblick draw by picking topics. What it
// holds, every message logged (and stamped) at its stored stamp [s] from the episode's start:
//
//   /map                 nav_msgs/msg/OccupancyGrid     each stored snapshot, at the stamp of
//                                                       its step's metrics (else of the last
//                                                       decision of that step), and the newest
//                                                       again at the episode's end
//   /<robot>/pose        geometry_msgs/msg/PoseStamped  every stored pose (RunStore::ListPoses)
//   /<robot>/path        nav_msgs/msg/Path              the poses so far, once per
//                                                       "path_period_s" of stamps and at the
//                                                       robot's last pose
//   /<robot>/goal_pose   geometry_msgs/msg/PoseStamped  each decision with a target, facing
//                                                       away from the robot's pose
//   /<robot>/cell        geometry_msgs/msg/PolygonStamped  each decision with a stored
//                                                       Euclidean cell
//   /<robot>/cell_grid   nav_msgs/msg/OccupancyGrid     each decision with a stored geodesic
//                                                       cell of at least one map cell: the
//                                                       cell's bounding box at the map's
//                                                       resolution, 100 on the robot's cells,
//                                                       0 elsewhere (core/cell_grid.h)
//   /<robot>/scan        sensor_msgs/msg/LaserScan      each stored scan, frame <robot>/base_link
//   /tf                  tf2_msgs/msg/TFMessage         map -> <robot>/base_link at each scan
//   /vorex/metrics       vorex_msgs/msg/ExplorationMetrics  each step's metrics (overlap NaN:
//                                                       not stored per step), and the episode's
//                                                       totals at its end
//
// Frames: "map" for everything but the scans. Topics without a message are not written
// (no /scan and /tf without recorded scans). Messages are written in log-time order.

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>

#include "storage/run_store.h"
#include "web_export/mcap_writer.h"

namespace vorex {

struct McapExportOptions {
  mcap::WriterOptions writer{};
  double path_period_s = 1.0;  // [s] of stamps between two /<robot>/path messages
};

struct McapExportSummary {
  int64_t messages = 0;
  std::map<std::string, int64_t> messages_by_topic{};
  double end_s = 0.0;       // [s] the last log time
  uint64_t file_bytes = 0;  // [bytes] of the written file
};

// Writes "episode" of "store" to "path" (created or truncated). Throws StorageError when the
// episode does not exist or its stored data cannot be read, mcap::McapError (naming the file)
// when the file cannot be written.
McapExportSummary ExportEpisodeMcap(RunStore& store, EpisodeId episode,
                                    const std::filesystem::path& path,
                                    const McapExportOptions& options = {});

}  // namespace vorex
