// Full in-process episodes: simulated fleet + robot stacks + coordinator + strategies.

#include <gtest/gtest.h>

#include "server/coordinator.h"
#include "sim/episode_runner.h"
#include "sim/oracle_strategy.h"
#include "sim/world.h"

namespace vorex {
namespace {

EpisodeResult RunOnce(const World& world, const std::string& strategy, EpisodeConfig config) {
  CoordinatorConfig cc;
  cc.map_geometry = world.geometry();
  cc.strategy = strategy;
  cc.seed = config.seed;
  Coordinator coordinator(cc);
  return RunEpisode(world, config, coordinator);
}

void ExpectPhysicallyPossible(const EpisodeResult& r, const EpisodeConfig& config) {
  ASSERT_EQ(r.tracks.size(), static_cast<size_t>(config.robots));
  for (const RobotTrack& t : r.tracks) {
    // No robot covers more ground than its top speed allows in the simulated time.
    EXPECT_LE(t.path_m, config.spec.max_linear_speed * r.time_s + 1e-6) << t.name;
  }
  EXPECT_GT(r.time_s, 0.0);
  EXPECT_GE(r.coverage, 0.0);
  EXPECT_LE(r.coverage, 1.0);
  EXPECT_GE(r.overlap, 0.0);
  EXPECT_LE(r.overlap, 1.0);
}

TEST(EpisodeTest, NearestExploresTheOfficeToNinetyPercent) {
  const World world = MakeWorld("office");
  EpisodeConfig config;
  config.seed = 3;
  const EpisodeResult r = RunOnce(world, "nearest", config);
  EXPECT_TRUE(r.success) << "coverage " << r.coverage << " end " << ToString(r.end);
  EXPECT_GE(r.coverage, 0.9);
  EXPECT_EQ(r.end, EpisodeEnd::kCoverage);
  EXPECT_GT(r.steps, 0);
  ExpectPhysicallyPossible(r, config);
}

TEST(EpisodeTest, TheOracleExploresTheOfficeToNinetyPercentDeterministically) {
  const World world = MakeWorld("office");
  EpisodeConfig config;
  config.seed = 3;
  auto run = [&] {
    CoordinatorConfig cc;
    cc.map_geometry = world.geometry();
    cc.seed = config.seed;
    Coordinator coordinator(cc, std::make_unique<OracleStrategy>(world));
    return RunEpisode(world, config, coordinator);
  };
  const EpisodeResult r = run();
  EXPECT_TRUE(r.success) << "coverage " << r.coverage << " end " << ToString(r.end);
  EXPECT_EQ(r.end, EpisodeEnd::kCoverage);
  ExpectPhysicallyPossible(r, config);
  for (const RobotTrack& t : r.tracks) {
    for (size_t g = 0; g < t.goals.size(); ++g) {
      EXPECT_TRUE(world.IsFreeDisc(t.goals[g], config.spec.radius)) << t.name << " goal " << g;
    }
  }
  const EpisodeResult again = run();
  EXPECT_EQ(r.steps, again.steps);
  EXPECT_EQ(r.time_s, again.time_s);
  EXPECT_EQ(r.coverage, again.coverage);
}

TEST(EpisodeTest, SameSeedGivesTheSameEpisode) {
  const World world = MakeWorld("office");
  EpisodeConfig config;
  config.seed = 11;
  config.spec.lidar.range_noise_stddev = 0.01;
  const EpisodeResult a = RunOnce(world, "cost", config);
  const EpisodeResult b = RunOnce(world, "cost", config);
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_EQ(a.time_s, b.time_s);
  EXPECT_EQ(a.coverage, b.coverage);
  EXPECT_EQ(a.overlap, b.overlap);
  EXPECT_EQ(a.path_m, b.path_m);
  EXPECT_EQ(a.scans, b.scans);
  ASSERT_EQ(a.tracks.size(), b.tracks.size());
  for (size_t i = 0; i < a.tracks.size(); ++i) {
    EXPECT_EQ(a.tracks[i].goals.size(), b.tracks[i].goals.size());
  }
}

TEST(EpisodeTest, DifferentSeedsStartDifferently) {
  const World world = MakeWorld("office");
  EpisodeConfig config;
  config.max_steps = 2;
  config.seed = 1;
  const EpisodeResult a = RunOnce(world, "nearest", config);
  config.seed = 2;
  const EpisodeResult b = RunOnce(world, "nearest", config);
  EXPECT_NE(a.tracks[0].poses.front(), b.tracks[0].poses.front());
}

TEST(EpisodeTest, StepCapEndsTheEpisode) {
  const World world = MakeWorld("hall");
  EpisodeConfig config;
  config.seed = 5;
  config.max_steps = 3;
  const EpisodeResult r = RunOnce(world, "nearest", config);
  EXPECT_EQ(r.steps, 3);
  EXPECT_EQ(r.end, EpisodeEnd::kStepCap);
  EXPECT_FALSE(r.success);
  ExpectPhysicallyPossible(r, config);
}

TEST(EpisodeTest, TimeCapEndsAStuckEpisodeAndSaysSo) {
  const World world = MakeWorld("hall");
  EpisodeConfig config;
  config.seed = 5;
  config.max_time_s = 20.0;
  const EpisodeResult r = RunOnce(world, "nearest", config);
  EXPECT_EQ(r.end, EpisodeEnd::kTimeCap);
  EXPECT_NEAR(r.time_s, 20.0, 0.11);
}

TEST(EpisodeTest, AsyncScheduleExploresTheOffice) {
  const World world = MakeWorld("office");
  EpisodeConfig config;
  config.seed = 3;
  config.schedule = Schedule::kAsync;
  const EpisodeResult r = RunOnce(world, "nearest", config);
  EXPECT_TRUE(r.success) << "coverage " << r.coverage << " end " << ToString(r.end);
  ExpectPhysicallyPossible(r, config);
}

TEST(EpisodeTest, EightRobotsExploreTogether) {
  const World world = MakeWorld("hall");
  EpisodeConfig config;
  config.seed = 2;
  config.robots = 8;
  const EpisodeResult r = RunOnce(world, "voronoi", config);
  EXPECT_TRUE(r.success) << "coverage " << r.coverage << " end " << ToString(r.end);
  ExpectPhysicallyPossible(r, config);
}

// A service that always sends each robot to where it already stands: nothing new is ever seen.
class StandStillService final : public DecisionService {
 public:
  RobotId Register(const RobotHello& hello) override {
    poses_.push_back(hello.start_pose.value_or(Pose2{}));
    return RobotId(static_cast<int>(poses_.size() - 1));
  }
  void Observe(RobotId robot, double, const Pose2& pose, const LaserScan&) override {
    poses_[static_cast<size_t>(robot.value)] = pose;
  }
  std::vector<GoalReply> RequestGoals(std::span<const RobotId> robots, double) override {
    std::vector<GoalReply> replies;
    ++step_;
    for (RobotId r : robots)
      replies.push_back({r, step_, poses_[static_cast<size_t>(r.value)].position()});
    return replies;
  }
  void ReportOutcome(RobotId, GoalStatus, double) override {}
  void Leave(RobotId) override {}

 private:
  std::vector<Pose2> poses_;
  int step_ = 0;
};

TEST(EpisodeTest, AStrategyThatExploresNothingIsStoppedAndSaysSo) {
  const World world = MakeWorld("office");
  EpisodeConfig config;
  config.seed = 1;
  StandStillService service;
  const EpisodeResult r = RunEpisode(world, config, service);
  EXPECT_EQ(r.end, EpisodeEnd::kStalled);
  EXPECT_FALSE(r.success);
  EXPECT_LT(r.time_s, 60.0);
}

// The coordinator's answers for "rounds" rounds, then no target for every robot, robot k's
// reason being reasons[k]: a server that ends the episode for a reason of its own.
class EndingService final : public DecisionService {
 public:
  EndingService(Coordinator& inner, int rounds, std::vector<NoTargetReason> reasons)
      : inner_(inner), rounds_(rounds), reasons_(std::move(reasons)) {}
  RobotId Register(const RobotHello& hello) override { return inner_.Register(hello); }
  void Observe(RobotId robot, double stamp_s, const Pose2& pose, const LaserScan& scan) override {
    inner_.Observe(robot, stamp_s, pose, scan);
  }
  std::vector<GoalReply> RequestGoals(std::span<const RobotId> robots, double stamp_s) override {
    if (rounds_-- > 0) return inner_.RequestGoals(robots, stamp_s);
    std::vector<GoalReply> replies;
    for (RobotId id : robots) {
      replies.push_back({id, 0, std::nullopt, reasons_.at(static_cast<size_t>(id.value))});
    }
    return replies;
  }
  void ReportOutcome(RobotId robot, GoalStatus status, double stamp_s) override {
    inner_.ReportOutcome(robot, status, stamp_s);
  }
  void Leave(RobotId robot) override { inner_.Leave(robot); }

 private:
  Coordinator& inner_;
  int rounds_;
  std::vector<NoTargetReason> reasons_;
};

TEST(EpisodeTest, AnEpisodeTheServiceEndsEndsWithTheServicesReason) {
  const World world = MakeWorld("office");
  EpisodeConfig config;
  config.seed = 3;
  const auto end_with = [&](std::vector<NoTargetReason> reasons) {
    CoordinatorConfig cc;
    cc.map_geometry = world.geometry();
    cc.strategy = "nearest";
    cc.seed = config.seed;
    Coordinator coordinator(cc);
    EndingService service(coordinator, 2, std::move(reasons));
    const EpisodeResult r = RunEpisode(world, config, service);
    EXPECT_LE(r.steps, 2);
    EXPECT_FALSE(r.success);
    return r.end;
  };
  using R = NoTargetReason;
  EXPECT_EQ(end_with({R::kStopped, R::kStopped}), EpisodeEnd::kStopped);
  EXPECT_EQ(end_with({R::kStopped, R::kNoFrontier}), EpisodeEnd::kStopped);
  EXPECT_EQ(end_with({R::kReturnedHome, R::kReturnedHome}), EpisodeEnd::kReturnedHome);
  EXPECT_EQ(end_with({R::kReturnedHome, R::kNoFrontier}), EpisodeEnd::kReturnedHome)
      << "a robot that could not get home is answered no_frontier";
  EXPECT_EQ(end_with({R::kDone, R::kDone}), EpisodeEnd::kDone);
  EXPECT_EQ(end_with({R::kDone, R::kNoFrontier}), EpisodeEnd::kNoFrontier);
  EXPECT_EQ(end_with({R::kNoFrontier, R::kNoFrontier}), EpisodeEnd::kNoFrontier);
  EXPECT_EQ(ToString(EpisodeEnd::kReturnedHome), "returned_home");
}

class EveryStrategyTest : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryStrategyTest, ExploresTheCorridorWorld) {
  const World world = MakeWorld("corridor");
  EpisodeConfig config;
  config.seed = 4;
  const EpisodeResult r = RunOnce(world, GetParam(), config);
  EXPECT_TRUE(r.success) << GetParam() << ": coverage " << r.coverage << " end " << ToString(r.end);
  ExpectPhysicallyPossible(r, config);
}

INSTANTIATE_TEST_SUITE_P(Classical, EveryStrategyTest,
                         ::testing::Values("nearest", "cost", "utility", "rrt", "voronoi"));

}  // namespace
}  // namespace vorex
