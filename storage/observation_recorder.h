#pragma once
// What `vorex sim --db`, `vorex eval --db` and vorexd record of the robots' observations beyond
// the decisions: the pose stream (decimated per robot) and, optionally, the scans. The recorder
// buffers them in memory; Flush writes the buffer to a RunStore in one transaction.

#include <map>
#include <vector>

#include "core/laser_scan.h"
#include "core/pose.h"
#include "storage/run_store.h"

namespace vorex {

struct RecordingOptions {
  // [s] of a robot's stamps between two recorded observations: an observation is recorded
  // when it is the robot's first or its stamp is at least this much after the last recorded
  // one's. 0: every observation. The default is the simulator's LiDAR period.
  double pose_interval_s = 0.2;
  bool scans = false;  // record the scans of the recorded observations too
};

class ObservationRecorder {
 public:
  explicit ObservationRecorder(RecordingOptions options = {}) : options_(options) {}

  // Buffers robot "robot_index"'s observation when RecordingOptions says so; true when it did.
  // Observations of one robot must come in stamp order (an earlier one is not recorded).
  bool Observe(int robot_index, double stamp_s, const Pose2& pose, const LaserScan& scan);

  // Writes the buffered poses and scans to "episode" of "store" in one transaction (a
  // savepoint in a caller's) and empties the buffer, also when the write fails (the
  // StorageError is rethrown; what was buffered is then lost, the decimation state kept).
  void Flush(RunStore& store, EpisodeId episode);

  const std::vector<NewPose>& poses() const { return poses_; }
  const std::vector<NewScan>& scans() const { return scans_; }
  const RecordingOptions& options() const { return options_; }

 private:
  RecordingOptions options_;
  std::map<int, double> last_stamp_s_;  // by robot index: the last recorded stamp [s]
  std::vector<NewPose> poses_;
  std::vector<NewScan> scans_;
};

}  // namespace vorex
