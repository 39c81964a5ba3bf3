#include "web_export/mcap_export.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <span>
#include <vector>

#include "core/cell_grid.h"
#include "proto/ros2_messages.h"

namespace vorex {
namespace {

// [s] -> [ns]; stamps before the episode's start are clamped to it.
uint64_t NsOf(double stamp_s) {
  if (!(stamp_s > 0.0)) return 0;
  return static_cast<uint64_t>(std::llround(stamp_s * 1e9));
}

ros2::Header HeaderAt(uint64_t ns, std::string frame) {
  return {ros2::TimeOfNs(ns), std::move(frame)};
}

ros2::PoseStamped PoseStampedOf(uint64_t ns, const Pose2& pose, const std::string& frame) {
  return {HeaderAt(ns, frame), ros2::PoseOf(pose)};
}

// The frame a robot's poses and scans are stored in: map, or an odom robot's own
// "<robot>/odom" (REP-105; StoredRobot::frame).
std::string PoseFrameOf(const StoredRobot& robot) {
  return robot.frame == GoalFrame::kOdom ? robot.name + "/odom" : std::string(ros2::kMapFrame);
}

// One message to write: encoded when written, so that only one map is in memory at a time.
struct Event {
  uint64_t time_ns = 0;
  std::string topic;
  std::string_view type;
  std::function<std::vector<uint8_t>()> encode;
};

}  // namespace

McapExportSummary ExportEpisodeMcap(RunStore& store, EpisodeId episode_id,
                                    const std::filesystem::path& path,
                                    const McapExportOptions& options) {
  const std::optional<StoredEpisode> episode = store.GetEpisode(episode_id);
  if (!episode) {
    throw StorageError("no episode " + std::to_string(episode_id.value) + " in '" +
                       store.path().string() + "'");
  }
  const std::vector<StoredRobot> robots = store.ListRobots(episode_id);
  std::map<StoredRobotId, const StoredRobot*> robot_of;
  for (const StoredRobot& r : robots) robot_of[r.id] = &r;
  const std::vector<StoredPose> poses = store.ListPoses(episode_id);
  const std::vector<StoredScan> scans = store.ListScans(episode_id);
  const std::vector<StoredDecision> decisions = store.ListDecisions(episode_id);
  const std::vector<StepMetrics> metrics = store.ListStepMetrics(episode_id);
  const std::vector<StoredAlignment> alignments = store.ListAlignments(episode_id);
  const std::vector<int> snapshot_steps = store.ListMapSnapshotSteps(episode_id);

  std::vector<Event> events;
  double last_stamp_s = 0.0;
  const auto note = [&](double stamp_s) { last_stamp_s = std::max(last_stamp_s, stamp_s); };

  // Poses and paths, per robot (ListPoses is by robot, then stamp).
  for (size_t begin = 0; begin < poses.size();) {
    size_t end = begin;
    while (end < poses.size() && poses[end].robot == poses[begin].robot) ++end;
    const StoredRobot* robot = robot_of.at(poses[begin].robot);
    const std::string frame = PoseFrameOf(*robot);
    double last_path_s = -std::numeric_limits<double>::infinity();
    for (size_t i = begin; i < end; ++i) {
      const StoredPose& p = poses[i];
      const uint64_t ns = NsOf(p.stamp_s);
      note(p.stamp_s);
      events.push_back(
          {ns, ros2::PoseTopic(robot->name), ros2::kPoseStampedType, [ns, pose = p.pose, frame] {
             return ros2::EncodePoseStamped(PoseStampedOf(ns, pose, frame));
           }});
      if (i + 1 == end || p.stamp_s - last_path_s >= options.path_period_s) {
        last_path_s = p.stamp_s;
        events.push_back(
            {ns, ros2::PathTopic(robot->name), ros2::kPathType, [ns, &poses, begin, i, frame] {
               std::vector<ros2::PoseStamped> path;
               path.reserve(i + 1 - begin);
               for (size_t k = begin; k <= i; ++k) {
                 path.push_back(PoseStampedOf(NsOf(poses[k].stamp_s), poses[k].pose, frame));
               }
               return ros2::EncodePath(HeaderAt(ns, frame), path);
             }});
      }
    }
    begin = end;
  }

  // Scans, each with the transform that places it (from the frame its pose is in).
  for (const StoredScan& s : scans) {
    const StoredRobot& robot = *robot_of.at(s.robot);
    const std::string& name = robot.name;
    const std::string parent = PoseFrameOf(robot);
    const uint64_t ns = NsOf(s.stamp_s);
    note(s.stamp_s);
    events.push_back({ns, ros2::ScanTopic(name), ros2::kLaserScanType, [ns, &s, name] {
                        return ros2::EncodeLaserScan(HeaderAt(ns, ros2::BaseLinkFrame(name)),
                                                     s.scan);
                      }});
    events.push_back(
        {ns, std::string(ros2::kTfTopic), ros2::kTfMessageType, [ns, &s, name, parent] {
           ros2::TransformStamped t;
           t.header = HeaderAt(ns, parent);
           t.child_frame_id = ros2::BaseLinkFrame(name);
           t.x = s.pose.x;
           t.y = s.pose.y;
           t.rotation = ros2::YawToQuaternion(s.pose.yaw);
           return ros2::EncodeTfMessage(std::span(&t, 1));
         }});
  }

  // The odom robots' frames in map: each estimate the server made (map -> <robot>/odom, as it
  // sent it on rt/tf). An estimate withdrawn (a merge undone) is not: /tf has no way to take
  // a transform back, and the robot's last one stays until the next.
  std::map<int, const StoredRobot*> robot_at;
  for (const StoredRobot& r : robots) robot_at[r.index] = &r;
  for (const StoredAlignment& a : alignments) {
    if (!a.alignment.aligned) continue;
    const auto robot = robot_at.find(a.robot_index);
    if (robot == robot_at.end()) continue;
    const uint64_t ns = NsOf(a.alignment.stamp_s);
    note(a.alignment.stamp_s);
    events.push_back(
        {ns, std::string(ros2::kTfTopic), ros2::kTfMessageType,
         [ns, pose = a.alignment.map_from_odom, child = robot->second->name + "/odom"] {
           ros2::TransformStamped t;
           t.header = HeaderAt(ns, std::string(ros2::kMapFrame));
           t.child_frame_id = child;
           t.x = pose.x;
           t.y = pose.y;
           t.rotation = ros2::YawToQuaternion(pose.yaw);
           return ros2::EncodeTfMessage(std::span(&t, 1));
         }});
  }

  // Decisions: goals and cells.
  for (const StoredDecision& d : decisions) {
    const uint64_t ns = NsOf(d.stamp_s);
    note(d.stamp_s);
    // An unaligned odom robot's decision is in its own odom frame (REP-105), not in map.
    const std::string frame =
        d.frame == GoalFrame::kOdom ? d.robot_name + "/odom" : std::string(ros2::kMapFrame);
    if (d.target) {
      const Point2 delta = *d.target - d.pose.position();
      const double yaw =
          (delta.x == 0.0 && delta.y == 0.0) ? d.pose.yaw : std::atan2(delta.y, delta.x);
      const Pose2 goal{d.target->x, d.target->y, yaw};
      events.push_back(
          {ns, ros2::GoalPoseTopic(d.robot_name), ros2::kPoseStampedType, [ns, goal, frame] {
             return ros2::EncodePoseStamped({HeaderAt(ns, frame), ros2::PoseOf(goal)});
           }});
    }
    if (!d.cell.empty()) {
      events.push_back(
          {ns, ros2::CellTopic(d.robot_name), ros2::kPolygonStampedType,
           [ns, &d, frame] { return ros2::EncodePolygonStamped(HeaderAt(ns, frame), d.cell); }});
    }
    if (d.cell_kind == CellKind::kGeodesic && CellGridOf(d.cell_runs, d.cell_geometry)) {
      events.push_back(
          {ns, ros2::CellGridTopic(d.robot_name), ros2::kOccupancyGridType, [ns, &d, frame] {
             return ros2::EncodeOccupancyGrid(HeaderAt(ns, frame),
                                              *CellGridOf(d.cell_runs, d.cell_geometry));
           }});
    }
  }

  // Metrics, and the stamp of each step (for the map snapshots).
  std::map<int, double> stamp_of_step;
  for (const StepMetrics& m : metrics) {
    const uint64_t ns = NsOf(m.stamp_s);
    note(m.stamp_s);
    stamp_of_step.emplace(m.step, m.stamp_s);
    events.push_back({ns, std::string(ros2::kMetricsTopic), ros2::kExplorationMetricsType, [ns, m] {
                        return ros2::EncodeExplorationMetrics(
                            HeaderAt(ns, std::string(ros2::kMapFrame)),
                            {static_cast<uint32_t>(std::max(0, m.step)), m.coverage,
                             std::numeric_limits<double>::quiet_NaN()});
                      }});
  }
  const double end_s = std::max(last_stamp_s, episode->time_s.value_or(0.0));
  const uint64_t end_ns = NsOf(end_s);
  if (episode->coverage) {
    const ros2::ExplorationMetrics totals{
        static_cast<uint32_t>(std::max(0, episode->steps.value_or(0))), *episode->coverage,
        episode->overlap.value_or(std::numeric_limits<double>::quiet_NaN())};
    events.push_back(
        {end_ns, std::string(ros2::kMetricsTopic), ros2::kExplorationMetricsType, [end_ns, totals] {
           return ros2::EncodeExplorationMetrics(HeaderAt(end_ns, std::string(ros2::kMapFrame)),
                                                 totals);
         }});
  }

  // Map snapshots: at their step's stamp, the newest again at the end.
  const auto map_event = [&store, episode_id](uint64_t ns, int step) {
    return [&store, episode_id, ns, step] {
      const std::optional<MapSnapshot> snapshot = store.LoadMapSnapshot(episode_id, step);
      return ros2::EncodeOccupancyGrid(HeaderAt(ns, std::string(ros2::kMapFrame)), snapshot->grid);
    };
  };
  uint64_t last_map_ns = 0;
  for (const int step : snapshot_steps) {
    double stamp_s = 0.0;
    if (const auto it = stamp_of_step.find(step); it != stamp_of_step.end()) {
      stamp_s = it->second;
    } else {
      for (const StoredDecision& d : decisions) {
        if (d.step <= step) stamp_s = std::max(stamp_s, d.stamp_s);
      }
    }
    const uint64_t ns = NsOf(stamp_s);
    last_map_ns = std::max(last_map_ns, ns);
    events.push_back(
        {ns, std::string(ros2::kMapTopic), ros2::kOccupancyGridType, map_event(ns, step)});
  }
  if (!snapshot_steps.empty() && last_map_ns < end_ns) {
    events.push_back({end_ns, std::string(ros2::kMapTopic), ros2::kOccupancyGridType,
                      map_event(end_ns, snapshot_steps.back())});
  }

  // Channels in a fixed order: the shared topics, then each robot's.
  std::vector<std::string> topic_order = {
      std::string(ros2::kMapTopic), std::string(ros2::kMetricsTopic), std::string(ros2::kTfTopic)};
  for (const StoredRobot& r : robots) {
    for (const std::string& t :
         {ros2::PoseTopic(r.name), ros2::PathTopic(r.name), ros2::GoalPoseTopic(r.name),
          ros2::CellTopic(r.name), ros2::CellGridTopic(r.name), ros2::ScanTopic(r.name)}) {
      topic_order.push_back(t);
    }
  }
  std::map<std::string, std::string_view> type_of_topic;
  for (const Event& e : events) type_of_topic.emplace(e.topic, e.type);

  mcap::McapWriter writer(path, options.writer);
  std::map<std::string_view, uint16_t> schema_of_type;
  std::map<std::string, uint16_t> channel_of_topic;
  for (const std::string& topic : topic_order) {
    const auto it = type_of_topic.find(topic);
    if (it == type_of_topic.end() || channel_of_topic.count(topic)) continue;
    auto schema = schema_of_type.find(it->second);
    if (schema == schema_of_type.end()) {
      schema = schema_of_type
                   .emplace(it->second,
                            writer.AddSchema(it->second, ros2::Ros2MsgDefinition(it->second)))
                   .first;
    }
    channel_of_topic[topic] = writer.AddChannel(topic, schema->second);
  }

  std::stable_sort(events.begin(), events.end(),
                   [](const Event& a, const Event& b) { return a.time_ns < b.time_ns; });
  McapExportSummary summary;
  for (const Event& e : events) {
    const std::vector<uint8_t> data = e.encode();
    writer.Write(channel_of_topic.at(e.topic), e.time_ns, e.time_ns, data);
    ++summary.messages;
    ++summary.messages_by_topic[e.topic];
  }
  writer.Close();
  summary.end_s = end_s;
  summary.file_bytes = std::filesystem::file_size(path);
  return summary;
}

}  // namespace vorex
