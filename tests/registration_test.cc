// Map registration (core/map_registration.h, issue 14) on maps made the way the server makes
// them: LiDAR scans (sim/lidar.h) of the built-in worlds and of Nav2's maps in ../shared,
// integrated into a merged map in "map" and into a robot's own map in its odom frame, whose
// pose in "map" is known to the test only.

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <numbers>
#include <random>
#include <string>

#include "core/log_odds_map.h"
#include "core/map_registration.h"
#include "server/coordinator.h"
#include "sim/episode_runner.h"
#include "sim/lidar.h"
#include "sim/world.h"
#include "storage/run_store.h"

namespace vorex {
namespace {

std::string Spec(const std::string& name) {
  if (name.find(".yaml") == std::string::npos) return name;
  const char* source = std::getenv("VOREX_SOURCE_DIR");
  return (std::filesystem::path(source != nullptr ? source : ".") / ".." / "shared" / "maps" /
          "nav2" / name)
      .string();
}

struct Case {
  std::string world;
  // The robot's odom frame relative to its first pose, as a robot's odometry starts: at its
  // own origin with an offset and a rotation nobody knows. Registration must find the odom
  // frame's pose in "map".
  Pose2 odom_offset;
  // False for a world whose symmetry makes the match ambiguous (TurtleBot3's sandbox, a
  // hexagon around a 3 x 3 grid of pillars): the best pose is still found, but not accepted.
  bool accepted = true;
};

// One robot of "world" whose odom frame is "offset" from its first pose: the merged map of two
// teams' scans (one of them where the robot is) and the robot's own map from scans near that
// team's poses (not the same ones), in its odom frame; what registration makes of them, and
// the true map -> odom.
std::pair<RegistrationResult, Pose2> RegisterOneRobot(const World& world, const Pose2& offset,
                                                      uint64_t seed) {
  RobotSpec spec;
  spec.lidar.range_noise_stddev = 0.01;
  std::mt19937_64 rng(11 + seed);
  // The merged map: two teams' scans, one of them where the robot is.
  LogOddsMap merged(world.geometry());
  const std::vector<Pose2> team = world.SampleStarts(12, spec.radius, 3 + 10 * seed);
  std::vector<Pose2> seen = team;
  for (const Pose2& p : world.SampleStarts(12, spec.radius, 4 + 10 * seed)) seen.push_back(p);
  for (const Pose2& p : seen) merged.Integrate(p, SimulateScan(world, p, spec.lidar, {}, rng));

  // The robot's own map: scans from near the first team's poses (not the same ones), in its
  // odom frame.
  std::uniform_real_distribution<double> jitter(-0.4, 0.4);
  std::vector<Pose2> mine;
  for (const Pose2& p : team) {
    const Pose2 q{p.x + jitter(rng), p.y + jitter(rng), NormalizeAngle(p.yaw + jitter(rng))};
    if (world.IsFreeDisc(q.position(), spec.radius)) mine.push_back(q);
  }
  if (mine.empty()) mine.push_back(team.front());
  const Pose2 map_from_odom = Compose(mine.front(), offset);
  const Pose2 odom_from_map = Inverse(map_from_odom);
  double lo_x = 1e9, lo_y = 1e9, hi_x = -1e9, hi_y = -1e9;
  for (const Pose2& p : mine) {
    const Point2 o = Apply(odom_from_map, p.position());
    lo_x = std::min(lo_x, o.x), lo_y = std::min(lo_y, o.y);
    hi_x = std::max(hi_x, o.x), hi_y = std::max(hi_y, o.y);
  }
  const double res = world.geometry().resolution(), margin = spec.lidar.range_max + 1.0;
  const GridGeometry odom_grid(res, {lo_x - margin, lo_y - margin},
                               {static_cast<int>((hi_x - lo_x + 2 * margin) / res),
                                static_cast<int>((hi_y - lo_y + 2 * margin) / res)});
  LogOddsMap own(odom_grid);
  for (const Pose2& p : mine) {
    own.Integrate(Compose(odom_from_map, p), SimulateScan(world, p, spec.lidar, {}, rng));
  }

  return {RegisterMaps(merged.ToOccupancyGrid(), own.ToOccupancyGrid()), map_from_odom};
}

class RegistrationTest : public ::testing::TestWithParam<Case> {};

// Four robots (teams, offsets) per world. Every accepted match is within 0.1 m and 2 degrees
// of the truth (a wrong merge is never accepted); a world without symmetry accepts at least
// three of four, the symmetric one at most one, refusing the others as ambiguous.
TEST_P(RegistrationTest, RecoversARobotsOdomFrameFromItsScans) {
  const Case& c = GetParam();
  const World world = MakeWorld(Spec(c.world));
  int accepted = 0;
  for (uint64_t k = 0; k < 4; ++k) {
    SCOPED_TRACE("robot " + std::to_string(k));
    const Pose2 offset{c.odom_offset.x - 0.7 * k, c.odom_offset.y + 0.5 * k,
                       NormalizeAngle(c.odom_offset.yaw + 1.3 * k)};
    const auto [r, t] = RegisterOneRobot(world, offset, k);
    const double error_m = std::hypot(r.transform.x - t.x, r.transform.y - t.y);
    const double error_deg =
        std::abs(NormalizeAngle(r.transform.yaw - t.yaw)) * 180.0 / std::numbers::pi;
    if (r.accepted) {
      ++accepted;
      EXPECT_LT(error_m, 0.1) << r.transform.x << ", " << r.transform.y << " vs " << t.x << ", "
                              << t.y;
      EXPECT_LT(error_deg, 2.0) << r.transform.yaw << " vs " << t.yaw;
    } else {
      EXPECT_NE(r.reason.find("ambiguous"), std::string::npos) << r.reason;
    }
  }
  if (c.accepted) {
    EXPECT_GE(accepted, 3);
  } else {
    EXPECT_LE(accepted, 1);
  }
}

INSTANTIATE_TEST_SUITE_P(
    BuiltInAndNav2Maps, RegistrationTest,
    ::testing::Values(Case{"corridor", {0.8, -0.5, 2.2}}, Case{"hall", {-1.5, 2.0, -0.6}},
                      Case{"office", {1.2, 0.8, 3.1}}, Case{"depot.yaml", {-0.6, 0.3, 1.4}},
                      Case{"warehouse.yaml", {1.2, -2.0, -2.5}},
                      Case{"tb3_sandbox.yaml", {0.5, -1.5, 0.9}, false}),
    [](const ::testing::TestParamInfo<Case>& info) {
      std::string name = info.param.world.substr(0, info.param.world.find('.'));
      for (char& ch : name) ch = std::isalnum(static_cast<unsigned char>(ch)) ? ch : '_';
      return name;
    });

// The hall's episode of three odom robots up to 10 m apart with "cost", in process: the
// coordinator's odom robots (server/coordinator.h AlignmentParams) with "witness_scans".
EpisodeResult HallOdomEpisode(uint64_t seed, int witness_scans, int64_t* undone = nullptr) {
  const World world = MakeWorld("hall");
  EpisodeConfig config;
  config.robots = 3;
  config.seed = seed;
  config.unknown_start = true;
  config.start_spread_m = 10.0;
  CoordinatorConfig coordinator_config;
  coordinator_config.map_geometry = UnknownStartMapGeometry(world.geometry(), config.seed);
  coordinator_config.strategy = "cost";
  coordinator_config.seed = config.seed;
  coordinator_config.alignment.witness_scans = witness_scans;
  Coordinator coordinator(coordinator_config);
  EpisodeResult result = RunEpisode(world, config, coordinator);
  if (undone) *undone = coordinator.merges_undone();
  return result;
}

// The maps alone, without witnesses, on a world of rows of rooms alike: the hall, seed 1 (its
// trajectory is deterministic). robot1's first rooms match onto the wrong ones, the merge is
// undone once the certain robot's map shows it is no longer unique, and robot1 ends aligned
// within 0.1 m.
TEST(OdomRobotTest, AWrongMergeIsUndoneAndTheRobotEndsAlignedRight) {
  int64_t undone = 0;
  const EpisodeResult result = HallOdomEpisode(1, /*witness_scans=*/0, &undone);
  EXPECT_TRUE(result.success);
  ASSERT_EQ(result.tracks.size(), 3u);
  const AlignmentTrack& robot1 = result.tracks[1].alignment;
  EXPECT_GE(robot1.wrong, 1);
  EXPECT_GE(robot1.undone, 1);
  EXPECT_GE(undone, 1);
  EXPECT_TRUE(robot1.aligned_at_end);
  EXPECT_LE(robot1.error_m, 0.1);
  EXPECT_LE(robot1.error_rad, 2.0 * std::numbers::pi / 180.0);
}

// Hall seed 4: robot2's map matches onto a copy of its rooms 5.2 m from the truth (the booths'
// period), and nothing in the two maps ever contradicts it: without witnesses the wrong merge
// is accepted and still stands at the end. With them (the default), robot0's scans ran through
// the place robot2 would have stood, the match is refused, and every robot ends aligned right.
TEST(OdomRobotTest, WitnessesRefuseAMatchTheMapsCannot) {
  const EpisodeResult blind = HallOdomEpisode(4, /*witness_scans=*/0);
  ASSERT_EQ(blind.tracks.size(), 3u);
  EXPECT_GE(blind.tracks[2].alignment.wrong, 1);
  EXPECT_TRUE(blind.tracks[2].alignment.aligned_at_end);
  EXPECT_GT(blind.tracks[2].alignment.error_m, 1.0);

  const EpisodeResult witnessed = HallOdomEpisode(4, AlignmentParams{}.witness_scans);
  EXPECT_TRUE(witnessed.success);
  ASSERT_EQ(witnessed.tracks.size(), 3u);
  for (const RobotTrack& track : witnessed.tracks) {
    EXPECT_EQ(track.alignment.wrong, 0) << track.name;
    EXPECT_TRUE(track.alignment.aligned_at_end) << track.name;
    EXPECT_LE(track.alignment.error_m, 0.1) << track.name;
    EXPECT_LE(track.alignment.error_rad, 2.0 * std::numbers::pi / 180.0) << track.name;
  }
}

// Before it is aligned an odom robot is decided for on its own map: its goals are in its odom
// frame (and its odom target is that same goal); once aligned, in "map" with the odom target
// the estimate gives.
TEST(OdomRobotTest, GoalsAreInTheRobotsOwnFrameUntilItIsAligned) {
  const World world = MakeWorld("office");
  CoordinatorConfig coordinator_config;
  coordinator_config.map_geometry = UnknownStartMapGeometry(world.geometry(), 3);
  coordinator_config.strategy = "cost";
  Coordinator coordinator(coordinator_config);
  const std::vector<Pose2> starts = world.SampleStarts(2, 0.105, 3, 10.0);
  RobotSpec spec;
  const RobotId first = coordinator.Register({"robot0", spec, std::nullopt});
  const RobotId second = coordinator.Register({"robot1", spec, std::nullopt});
  EXPECT_TRUE(coordinator.alignment(first).aligned);  // it defines "map"
  EXPECT_FALSE(coordinator.alignment(second).aligned);
  std::mt19937_64 rng(5);
  // Each robot's odometry starts at its own origin: poses relative to its start.
  for (int k = 0; k < 2; ++k) {
    const RobotId id = k == 0 ? first : second;
    const LaserScan scan = SimulateScan(world, starts[k], spec.lidar, {}, rng);
    coordinator.Observe(id, 0.0, Pose2{}, scan);
  }
  const std::array<RobotId, 2> ids{first, second};
  const std::vector<GoalReply> replies = coordinator.RequestGoals(ids, 0.0);
  ASSERT_EQ(replies.size(), 2u);
  EXPECT_EQ(replies[0].frame, GoalFrame::kMap);
  ASSERT_TRUE(replies[1].target.has_value());
  EXPECT_EQ(replies[1].frame, GoalFrame::kOdom);
  EXPECT_EQ(replies[1].odom_target, replies[1].target);
  EXPECT_EQ(coordinator.decisions().size(), 2u);
  EXPECT_EQ(coordinator.decisions()[1].robot, second);
  // The records say so too, and are stored so (storage/SCHEMA.md, decisions.frame).
  EXPECT_EQ(coordinator.decisions()[0].frame, GoalFrame::kMap);
  EXPECT_EQ(coordinator.decisions()[1].frame, GoalFrame::kOdom);
  EXPECT_EQ(ToNewDecision(EpisodeId{1}, 1, 0.0, coordinator.decisions()[1],
                          coordinator.merged_map().geometry())
                .frame,
            GoalFrame::kOdom);
}

}  // namespace
}  // namespace vorex
