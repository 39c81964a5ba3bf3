// mcap_sample: writes an MCAP file with every topic of a vorex export, from a real simulated
// episode (2 robots in "office", the "nearest" strategy, 3 decision rounds), and a JSON file of
// what an independent reader must find in it (check_mcap.mjs reads both).
//
//   mcap_sample OUT.mcap EXPECTED.json [zstd|lz4|none] [CHUNK_SIZE_BYTES] [no-scans]
//
// (no-scans leaves out /<robot>/scan, to measure the file without scans.)
//
// What comes from the episode: the poses (every 0.5 s simulated), the goals in their order, the
// final explored map, coverage, overlap and steps. What is derived here, since RunEpisode keeps
// no more: each goal's stamp (the first pose stamp after the robot came closest to the previous
// goal; the first goal at 0), the Voronoi cell at each goal (core/voronoi.h over the robots'
// poses at that stamp), the scans (sim/lidar.h at each pose), the map at stamp 0 (all unknown)
// and the metrics at stamp 0 (zero). Log time = publish time = header stamp, simulated time from
// the episode's start.

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "core/voronoi.h"
#include "proto/ros2_messages.h"
#include "server/coordinator.h"
#include "sim/episode_runner.h"
#include "sim/lidar.h"
#include "sim/world.h"
#include "web_export/mcap_writer.h"

namespace {

using namespace vorex;
using json = nlohmann::json;

constexpr uint64_t kPosePeriodNs = 500'000'000;  // RobotTrack::poses are 0.5 s apart

// FNV-1a over bytes; check_mcap.mjs hashes the decoded typed array's bytes the same way.
uint32_t Fnv1a(const void* data, size_t size) {
  uint32_t h = 2166136261u;
  const auto* p = static_cast<const uint8_t*>(data);
  for (size_t i = 0; i < size; ++i) h = (h ^ p[i]) * 16777619u;
  return h;
}

double F32(double v) { return static_cast<double>(static_cast<float>(v)); }

struct Event {
  uint64_t time_ns;
  uint16_t channel;
  std::vector<uint8_t> data;
  json fields;  // path -> expected decoded value
};

void AddTime(json& fields, const std::string& prefix, const ros2::Time& t) {
  fields[prefix + ".sec"] = t.sec;
  fields[prefix + ".nanosec"] = t.nanosec;
}

void AddPose(json& fields, const std::string& prefix, const ros2::Pose& p) {
  fields[prefix + ".position.x"] = p.x;
  fields[prefix + ".position.y"] = p.y;
  fields[prefix + ".position.z"] = p.z;
  fields[prefix + ".orientation.z"] = p.orientation.z;
  fields[prefix + ".orientation.w"] = p.orientation.w;
}

// Stamp of each goal of "track" (see the file comment).
std::vector<uint64_t> GoalStamps(const RobotTrack& track) {
  std::vector<uint64_t> stamps;
  size_t from = 0;
  for (size_t g = 0; g < track.goals.size(); ++g) {
    if (g == 0) {
      stamps.push_back(0);
      continue;
    }
    const Point2 previous = track.goals[g - 1];
    size_t best = from;
    double best_d = 1e300;
    for (size_t i = from; i < track.poses.size(); ++i) {
      const double d = Distance(track.poses[i].position(), previous);
      if (d < best_d) {
        best_d = d;
        best = i;
      }
    }
    from = std::min(best + 1, track.poses.empty() ? 0 : track.poses.size() - 1);
    stamps.push_back(std::max<uint64_t>(stamps.back() + 1, (best + 1) * kPosePeriodNs));
  }
  return stamps;
}

int Run(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr,
                 "usage: mcap_sample OUT.mcap EXPECTED.json [zstd|lz4|none] [CHUNK] [no-scans]\n");
    return 2;
  }
  mcap::WriterOptions options;
  if (argc > 3) {
    const std::string c = argv[3];
    options.compression = c == "lz4"    ? mcap::Compression::kLz4
                          : c == "none" ? mcap::Compression::kNone
                                        : mcap::Compression::kZstd;
  }
  if (argc > 4) options.chunk_size = std::stoull(argv[4]);
  const bool scans = !(argc > 5 && std::string(argv[5]) == "no-scans");

  const World world = MakeWorld("office");
  EpisodeConfig config;
  config.seed = 3;
  config.max_steps = 3;
  CoordinatorConfig cc;
  cc.map_geometry = world.geometry();
  cc.strategy = "nearest";
  Coordinator coordinator(cc);
  const EpisodeResult r = RunEpisode(world, config, coordinator);

  mcap::McapWriter writer(argv[1], options);
  std::map<std::string, uint16_t> schema_ids;
  json channels = json::array();
  auto channel = [&](const std::string& topic, std::string_view type) {
    auto [it, fresh] = schema_ids.try_emplace(std::string(type), 0);
    if (fresh) it->second = writer.AddSchema(type, ros2::Ros2MsgDefinition(type));
    channels.push_back({{"topic", topic}, {"schema", type}, {"count", 0}});
    return writer.AddChannel(topic, it->second);
  };
  std::vector<Event> events;
  auto add = [&](uint64_t t, uint16_t ch, std::vector<uint8_t> data, json fields) {
    events.push_back({t, ch, std::move(data), std::move(fields)});
  };

  // /map: all unknown at 0, the explored map at the end.
  const uint16_t map_ch = channel(std::string(ros2::kMapTopic), ros2::kOccupancyGridType);
  uint64_t end_ns = 0;
  for (const RobotTrack& t : r.tracks) {
    end_ns = std::max<uint64_t>(end_ns, t.poses.empty() ? 0 : (t.poses.size() - 1) * kPosePeriodNs);
  }
  for (const auto& [t, grid] :
       {std::pair<uint64_t, OccupancyGrid>{0, OccupancyGrid(world.geometry())},
        std::pair<uint64_t, OccupancyGrid>{end_ns, r.explored}}) {
    const ros2::Header h{ros2::TimeOfNs(t), std::string(ros2::kMapFrame)};
    json f;
    AddTime(f, "header.stamp", h.stamp);
    f["header.frame_id"] = h.frame_id;
    AddTime(f, "info.map_load_time", h.stamp);
    f["info.resolution"] = F32(grid.geometry().resolution());
    f["info.width"] = grid.geometry().width();
    f["info.height"] = grid.geometry().height();
    f["info.origin.position.x"] = grid.geometry().origin().x;
    f["info.origin.position.y"] = grid.geometry().origin().y;
    f["info.origin.orientation.w"] = 1.0;
    f["data.length"] = grid.data().size();
    f["data.@fnv1a"] = Fnv1a(grid.data().data(), grid.data().size());
    add(t, map_ch, ros2::EncodeOccupancyGrid(h, grid), f);
  }

  // Per robot: pose, path, goal_pose, cell, scan; /tf with every robot at each pose stamp.
  const uint16_t tf_ch = channel(std::string(ros2::kTfTopic), ros2::kTfMessageType);
  std::map<uint64_t, std::vector<ros2::TransformStamped>> tf_at;
  ScanSimulator lidar(config.spec.lidar);
  std::mt19937_64 rng(config.seed);
  for (size_t ri = 0; ri < r.tracks.size(); ++ri) {
    const RobotTrack& track = r.tracks[ri];
    const std::string& robot = track.name;
    const uint16_t pose_ch = channel(ros2::PoseTopic(robot), ros2::kPoseStampedType);
    const uint16_t path_ch = channel(ros2::PathTopic(robot), ros2::kPathType);
    const uint16_t goal_ch = channel(ros2::GoalPoseTopic(robot), ros2::kPoseStampedType);
    const uint16_t cell_ch = channel(ros2::CellTopic(robot), ros2::kPolygonStampedType);
    const uint16_t scan_ch = scans ? channel(ros2::ScanTopic(robot), ros2::kLaserScanType) : 0;
    std::vector<ros2::PoseStamped> path;
    for (size_t i = 0; i < track.poses.size(); ++i) {
      const uint64_t t = i * kPosePeriodNs;
      const ros2::PoseStamped p{{ros2::TimeOfNs(t), std::string(ros2::kMapFrame)},
                                ros2::PoseOf(track.poses[i])};
      path.push_back(p);
      json f;
      AddTime(f, "header.stamp", p.header.stamp);
      f["header.frame_id"] = "map";
      AddPose(f, "pose", p.pose);
      add(t, pose_ch, ros2::EncodePoseStamped(p), f);

      if (i % 4 == 0 || i + 1 == track.poses.size()) {  // the path so far, every 2 s and last
        json pf;
        AddTime(pf, "header.stamp", p.header.stamp);
        pf["header.frame_id"] = "map";
        pf["poses.length"] = path.size();
        AddPose(pf, "poses." + std::to_string(path.size() - 1) + ".pose", p.pose);
        AddTime(pf, "poses." + std::to_string(path.size() - 1) + ".header.stamp", p.header.stamp);
        AddPose(pf, "poses.0.pose", path.front().pose);
        add(t, path_ch, ros2::EncodePath(p.header, path), pf);
      }

      if (scans) {
        const ros2::Header sh{ros2::TimeOfNs(t), ros2::BaseLinkFrame(robot)};
        const LaserScan scan = lidar.Simulate(world, track.poses[i], {}, rng);
        json sf;
        AddTime(sf, "header.stamp", sh.stamp);
        sf["header.frame_id"] = sh.frame_id;
        sf["angle_min"] = F32(scan.angle_min);
        sf["angle_increment"] = F32(scan.angle_increment);
        sf["range_max"] = F32(scan.range_max);
        sf["ranges.length"] = scan.ranges.size();
        sf["ranges.@fnv1a"] = Fnv1a(scan.ranges.data(), scan.ranges.size() * sizeof(float));
        sf["intensities.length"] = 0;
        add(t, scan_ch, ros2::EncodeLaserScan(sh, scan), sf);
      }

      ros2::TransformStamped tf;
      tf.header = {ros2::TimeOfNs(t), std::string(ros2::kMapFrame)};
      tf.child_frame_id = ros2::BaseLinkFrame(robot);
      tf.x = track.poses[i].x;
      tf.y = track.poses[i].y;
      tf.rotation = ros2::YawToQuaternion(track.poses[i].yaw);
      tf_at[t].push_back(tf);
    }

    const std::vector<uint64_t> stamps = GoalStamps(track);
    for (size_t g = 0; g < track.goals.size(); ++g) {
      const uint64_t t = stamps[g];
      const ros2::PoseStamped goal{{ros2::TimeOfNs(t), std::string(ros2::kMapFrame)},
                                   ros2::PoseOf({track.goals[g].x, track.goals[g].y, 0.0})};
      json f;
      AddTime(f, "header.stamp", goal.header.stamp);
      AddPose(f, "pose", goal.pose);
      add(t, goal_ch, ros2::EncodePoseStamped(goal), f);

      // The cell: the Euclidean Voronoi partition of the fleet's poses at the goal's stamp.
      std::vector<Point2> fleet;
      for (const RobotTrack& other : r.tracks) {
        if (other.poses.empty()) continue;
        const size_t k = std::min<size_t>(t / kPosePeriodNs, other.poses.size() - 1);
        fleet.push_back(other.poses[k].position());
      }
      const std::vector<VoronoiCell> cells = EuclideanVoronoi(fleet, BoundsOf(world.geometry()));
      const std::vector<Point2>& vertices = cells.at(ri).polygon.vertices;
      const ros2::Header ch{ros2::TimeOfNs(t), std::string(ros2::kMapFrame)};
      json cf;
      AddTime(cf, "header.stamp", ch.stamp);
      cf["polygon.points.length"] = vertices.size();
      if (!vertices.empty()) {
        cf["polygon.points.0.x"] = F32(vertices.front().x);
        cf["polygon.points.0.y"] = F32(vertices.front().y);
        const std::string last = "polygon.points." + std::to_string(vertices.size() - 1);
        cf[last + ".x"] = F32(vertices.back().x);
        cf[last + ".y"] = F32(vertices.back().y);
      }
      add(t, cell_ch, ros2::EncodePolygonStamped(ch, vertices), cf);
    }
  }
  for (const auto& [t, transforms] : tf_at) {
    json f;
    f["transforms.length"] = transforms.size();
    for (size_t k = 0; k < transforms.size(); ++k) {
      const std::string p = "transforms." + std::to_string(k);
      f[p + ".header.frame_id"] = "map";
      f[p + ".child_frame_id"] = transforms[k].child_frame_id;
      f[p + ".transform.translation.x"] = transforms[k].x;
      f[p + ".transform.translation.y"] = transforms[k].y;
      f[p + ".transform.rotation.z"] = transforms[k].rotation.z;
      f[p + ".transform.rotation.w"] = transforms[k].rotation.w;
    }
    add(t, tf_ch, ros2::EncodeTfMessage(transforms), f);
  }

  // /vorex/metrics: zero at 0, the episode's result at the end.
  const uint16_t metrics_ch =
      channel(std::string(ros2::kMetricsTopic), ros2::kExplorationMetricsType);
  for (const auto& [t, m] :
       {std::pair<uint64_t, ros2::ExplorationMetrics>{0, {}},
        std::pair<uint64_t, ros2::ExplorationMetrics>{
            end_ns, {static_cast<uint32_t>(r.steps), r.coverage, r.overlap}}}) {
    const ros2::Header h{ros2::TimeOfNs(t), std::string(ros2::kMapFrame)};
    json f;
    AddTime(f, "header.stamp", h.stamp);
    f["step"] = m.step;
    f["coverage"] = m.coverage;
    f["overlap"] = m.overlap;
    add(t, metrics_ch, ros2::EncodeExplorationMetrics(h, m), f);
  }

  std::stable_sort(events.begin(), events.end(),
                   [](const Event& a, const Event& b) { return a.time_ns < b.time_ns; });
  json checks = json::array();
  std::map<uint16_t, int> index_on;
  for (const Event& e : events) {
    writer.Write(e.channel, e.time_ns, e.time_ns, e.data);
    const int index = index_on[e.channel]++;
    channels[e.channel]["count"] = index + 1;
    checks.push_back({{"channel", e.channel},
                      {"index", index},
                      {"log_time", std::to_string(e.time_ns)},
                      {"size", e.data.size()},
                      {"fields", e.fields}});
  }
  writer.Close();

  double robot_minutes = 0.0;
  for (const RobotTrack& t : r.tracks) {
    robot_minutes += t.poses.empty() ? 0.0 : (t.poses.size() - 1) * 0.5 / 60.0;
  }
  const json expected = {
      {"profile", "ros2"},    {"messages", events.size()}, {"schemas", schema_ids.size()},
      {"channels", channels}, {"checks", checks},          {"robot_minutes", robot_minutes}};
  std::ofstream out(argv[2]);
  out << expected.dump(1) << "\n";
  if (!out) throw std::runtime_error(std::string(argv[2]) + ": cannot write");
  std::printf("mcap_sample: %zu messages on %zu channels, %.2f robot-minutes -> %s\n",
              events.size(), channels.size(), robot_minutes, argv[1]);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return Run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mcap_sample: %s\n", e.what());
    return 1;
  }
}
