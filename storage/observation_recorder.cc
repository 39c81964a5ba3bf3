#include "storage/observation_recorder.h"

#include <utility>

namespace vorex {

bool ObservationRecorder::Observe(int robot_index, double stamp_s, const Pose2& pose,
                                  const LaserScan& scan) {
  const auto last = last_stamp_s_.find(robot_index);
  if (last != last_stamp_s_.end()) {
    // A nanosecond of slack: stamps that are multiples of the interval in exact arithmetic
    // (0.4 - 0.2) may fall just short of it in floating point.
    if (stamp_s < last->second) return false;
    if (stamp_s - last->second < options_.pose_interval_s - 1e-9) return false;
  }
  last_stamp_s_[robot_index] = stamp_s;
  poses_.push_back({robot_index, stamp_s, pose});
  if (options_.scans) scans_.push_back({robot_index, stamp_s, pose, scan});
  return true;
}

void ObservationRecorder::Flush(RunStore& store, EpisodeId episode) {
  std::vector<NewPose> poses = std::exchange(poses_, {});
  std::vector<NewScan> scans = std::exchange(scans_, {});
  if (poses.empty() && scans.empty()) return;
  Transaction transaction(store.database());
  store.RecordPoses(episode, poses);
  store.RecordScans(episode, scans);
  transaction.Commit();
}

}  // namespace vorex
