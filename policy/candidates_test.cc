#include "policy/candidates.h"

#include <gtest/gtest.h>

#include <limits>
#include <numbers>

#include "core/astar.h"
#include "policy/exploration_snapshot.h"
#include "policy/test_worlds.h"
#include "policy/utility_strategy.h"

namespace vorex {
namespace {

using testing::Robot;
using testing::TwoDoorRoom;

// A room with four doors to unknown space: more candidates than a small K.

TEST(CandidateRoundTest, SlotZeroIsWhatUtilityPicks) {
  const auto world = testing::ManyDoorRoom();
  const std::vector<RobotView> robots = {Robot(0, 3.05, 2.05), Robot(1, 6.05, 4.05)};
  const DecisionContext context = world.Context(robots);
  UtilityStrategy utility;
  const auto expected = utility.Decide(context, Deadline::Never());
  CandidateRound round(context, CandidateOptions{});
  for (size_t k = 0; k < round.asking().size(); ++k) {
    const size_t r = round.asking()[k];
    const CandidateObservation obs = round.Observe(r, 0.0);
    ASSERT_GT(obs.count, 0);
    EXPECT_EQ(obs.utility_choice, 0);
    ASSERT_TRUE(expected[k].target.has_value());
    EXPECT_EQ(obs.goals[0].x, expected[k].target->x);
    EXPECT_EQ(obs.goals[0].y, expected[k].target->y);
    round.Choose(r, obs.goals[static_cast<size_t>(obs.utility_choice)]);
  }
}

TEST(CandidateRoundTest, PadsToKAndKeepsTheVoronoiChoice) {
  const auto world = testing::ManyDoorRoom();
  const std::vector<RobotView> robots = {Robot(0, 3.05, 2.05)};
  CandidateOptions options;
  options.max_candidates = 2;
  CandidateRound round(world.Context(robots), options);
  const CandidateObservation obs = round.Observe(0, 0.0);
  EXPECT_EQ(obs.count, 2);
  EXPECT_EQ(obs.features.size(), 2u * kCandidateFeatures);
  EXPECT_EQ(obs.robot_features.size(), static_cast<size_t>(kRobotFeatures));
  EXPECT_EQ(obs.prior.size(), 2u);
  ASSERT_GE(obs.voronoi_choice, 0);
  EXPECT_LT(obs.voronoi_choice, 2);
}

TEST(CandidateRoundTest, ALaterRobotSeesTheEarlierChoiceAsTaken) {
  const auto world = TwoDoorRoom();
  const std::vector<RobotView> robots = {Robot(0, 1.05, 2.05), Robot(1, 1.05, 1.05)};
  CandidateRound round(world.Context(robots), CandidateOptions{});
  const CandidateObservation first = round.Observe(0, 0.0);
  ASSERT_GT(first.count, 0);
  const Point2 chosen = first.goals[0];
  round.Choose(0, chosen);
  const CandidateObservation second = round.Observe(1, 0.0);
  bool found = false;
  for (int k = 0; k < second.count; ++k) {
    if (Distance(second.goals[static_cast<size_t>(k)], chosen) < 1e-9) {
      found = true;
      EXPECT_EQ(second.features[static_cast<size_t>(k * kCandidateFeatures + 10)], 1.0f);
      EXPECT_LT(second.prior[static_cast<size_t>(k)], -5.0f);
    }
  }
  EXPECT_TRUE(found);
}

TEST(CandidateRoundTest, DoesNotDependOnHowTheLidarNumbersItsBeams) {
  // vrptr's features come from the merged map and the poses; one physical scan reported from
  // angle_min -pi and from angle_min 0 (ranges rotated by half a turn) must not change them.
  LaserScan from_minus_pi;
  from_minus_pi.angle_min = -std::numbers::pi;
  from_minus_pi.angle_increment = 2.0 * std::numbers::pi / 720.0;
  from_minus_pi.range_max = 5.0;
  for (int i = 0; i < 720; ++i) from_minus_pi.ranges.push_back(0.5f + (i * 37 % 101) / 25.0f);
  LaserScan from_zero = from_minus_pi;
  from_zero.angle_min = 0.0;
  for (int i = 0; i < 720; ++i) from_zero.ranges[i] = from_minus_pi.ranges[(i + 360) % 720];
  const auto world = testing::ManyDoorRoom();
  auto observe = [&](const LaserScan& scan) {
    std::vector<RobotView> robots = {Robot(0, 3.05, 2.05), Robot(1, 6.05, 4.05)};
    for (RobotView& r : robots) r.scan = &scan;
    CandidateRound round(world.Context(robots), CandidateOptions{});
    std::vector<float> all;
    for (const size_t r : round.asking()) {
      const CandidateObservation obs = round.Observe(r, 0.0);
      all.insert(all.end(), obs.features.begin(), obs.features.end());
      all.insert(all.end(), obs.robot_features.begin(), obs.robot_features.end());
      round.Choose(r, obs.goals.at(0));
    }
    return all;
  };
  const std::vector<float> a = observe(from_minus_pi);
  EXPECT_FALSE(a.empty());
  EXPECT_EQ(a, observe(from_zero));
}

// Features 0, 1, 2 and 3 are what whole distance fields give (each robot's field from its
// start, ComputeDistanceField), whatever part of its fields the round grew; a robot that does
// not ask counts for the others' features 1-3.
TEST(CandidateRoundTest, PathCostFeaturesAreThoseOfWholeFields) {
  const auto world = testing::ManyDoorRoom();
  const std::vector<RobotView> robots = {Robot(0, 3.05, 2.05), Robot(1, 6.05, 4.05),
                                         Robot(2, 7.55, 1.55, false), Robot(3, 2.25, 4.65)};
  const DecisionContext context = world.Context(robots);
  std::vector<DistanceField> fields;
  for (const RobotView& v : robots) {
    const std::optional<Cell> start =
        NearestTraversableCell(world.map, world.costmap, v.pose.position(), 0.5);
    ASSERT_TRUE(start.has_value());
    fields.push_back(ComputeDistanceField(world.costmap, *start, ExplorationPlanOptions()));
  }
  const auto cost = [&](size_t r, Cell c) {
    const float v = fields[r].At(c);
    return std::isfinite(v) ? static_cast<double>(v) : std::numeric_limits<double>::infinity();
  };
  const auto scaled = [](double v) {
    return std::isfinite(v) ? static_cast<float>(std::min(v / 20.0, 3.0)) : 3.0f;
  };
  CandidateRound round(context, CandidateOptions{});
  int slots = 0;
  for (const size_t r : round.asking()) {
    const CandidateObservation obs = round.Observe(r, 0.0);
    for (int k = 0; k < obs.count; ++k) {
      const Cell c = *world.map.geometry().CellOf(obs.goals[static_cast<size_t>(k)]);
      double other = std::numeric_limits<double>::infinity();
      size_t owner = 0;
      for (size_t o = 0; o < robots.size(); ++o) {
        if (o != r) other = std::min(other, cost(o, c));
        if (cost(o, c) < cost(owner, c)) owner = o;
      }
      const float* f = &obs.features[static_cast<size_t>(k * kCandidateFeatures)];
      EXPECT_EQ(f[0], scaled(cost(r, c))) << r << " " << k;
      EXPECT_EQ(f[1], scaled(other)) << r << " " << k;
      EXPECT_EQ(f[2], static_cast<float>(std::clamp((cost(r, c) - other) / 20.0, -3.0, 3.0)));
      EXPECT_EQ(f[3], owner == r ? 1.0f : 0.0f) << r << " " << k;
      ++slots;
    }
    round.Choose(r, obs.goals.at(0));
  }
  EXPECT_GT(slots, 10);
}

TEST(CandidateRoundTest, NoCandidatesWhenNoFrontierIsLeft) {
  const auto world = TwoDoorRoom(0, 0);
  const std::vector<RobotView> robots = {Robot(0, 1.05, 2.05)};
  CandidateRound round(world.Context(robots), CandidateOptions{});
  const CandidateObservation obs = round.Observe(0, 0.0);
  EXPECT_EQ(obs.count, 0);
  EXPECT_EQ(obs.utility_choice, -1);
}

}  // namespace
}  // namespace vorex
