#include "policy/wall_prediction.h"

#include <gtest/gtest.h>

#include <functional>
#include <memory>
#include <stdexcept>
#include <vector>

#include "policy/joint_planner.h"
#include "policy/test_worlds.h"

namespace vorex {
namespace {

// Says "wall" with probability 1 for the coarse cells "is_wall" names (x, y of the crop), 0
// elsewhere.
class FakePredictor final : public WallPredictor {
 public:
  explicit FakePredictor(std::function<bool(int, int)> is_wall) : is_wall_(std::move(is_wall)) {}
  std::vector<float> OccupiedProbability(const CoarseMap& view) const override {
    std::vector<float> p(view.state().size(), 0.0f);
    for (int y = 0; y < view.height(); ++y) {
      for (int x = 0; x < view.width(); ++x) {
        if (is_wall_(x, y)) p[static_cast<size_t>(y) * view.width() + x] = 1.0f;
      }
    }
    return p;
  }
  int band_cells() const override { return 2; }
  int margin_cells() const override { return 100; }

 private:
  std::function<bool(int, int)> is_wall_;
};

TEST(CoarseMapTest, SeesAFineMapAtATenthOfAMetreObstaclesFirst) {
  // 8 x 4 cells at 0.05 m: coarse 4 x 2 cells at 0.1 m.
  OccupancyGrid map(GridGeometry(0.05, {0.0, 0.0}, {8, 4}), kUnknown);
  map.Set({0, 0}, kFree);
  map.Set({1, 0}, kOccupied);  // coarse (0, 0): occupied wins over free
  map.Set({2, 1}, kFree);      // coarse (1, 0): free
  const CoarseMap view(map, /*band_cells=*/1, /*margin_cells=*/10);
  ASSERT_EQ(view.width(), 4);
  ASSERT_EQ(view.height(), 2);
  EXPECT_EQ(view.state()[0], CoarseMap::kOccupiedState);
  EXPECT_EQ(view.state()[1], CoarseMap::kFreeState);
  EXPECT_EQ(view.state()[2], CoarseMap::kUnknownState);
  // The band: unknown cells one step from (0, 0) or (1, 0).
  const std::vector<uint8_t> band = {0, 0, 1, 0, 1, 1, 1, 0};
  EXPECT_EQ(view.band(), band);
  EXPECT_EQ(view.band_count(), 4);
  EXPECT_EQ(view.CoarseIndexOf(7, 3), 7);
  EXPECT_EQ(view.CoarseIndexOf(3, 1), 1);
  EXPECT_EQ(view.CoarseIndexOf(8, 0), -1);

  OccupancyGrid truth(map.geometry(), kFree);
  truth.Set({6, 3}, kOccupied);
  const std::vector<uint8_t> labels = {0, 0, 0, 0, 0, 0, 0, 1};
  EXPECT_EQ(view.Labels(truth), labels);
  EXPECT_THROW(view.Labels(OccupancyGrid(GridGeometry(0.05, {0.0, 0.0}, {4, 4}))),
               std::invalid_argument);
}

TEST(CoarseMapTest, CropsToTheKnownPartGrownByTheMarginAndTakesCoarseMapsAsTheyAre) {
  OccupancyGrid map(GridGeometry(0.1, {0.0, 0.0}, {50, 40}), kUnknown);
  map.Set({20, 10}, kFree);
  map.Set({22, 12}, kFree);
  const CoarseMap view(map, /*band_cells=*/3, /*margin_cells=*/2);
  EXPECT_EQ(view.width(), 7);   // 18 .. 24
  EXPECT_EQ(view.height(), 7);  // 8 .. 14
  EXPECT_EQ(view.CoarseIndexOf(18, 8), 0);
  EXPECT_EQ(view.CoarseIndexOf(17, 8), -1);
  EXPECT_TRUE(CoarseMap(OccupancyGrid(map.geometry(), kUnknown), 3, 2).empty());
}

TEST(PredictedWallsModelTest, MakesWallsOfPredictedBandCellsOnlyWhereTheMapIsUnknown) {
  OccupancyGrid map(GridGeometry(0.1, {0.0, 0.0}, {10, 1}), kUnknown);
  map.Set({0, 0}, kFree);
  map.Set({1, 0}, kFree);
  // Band: cells 2 and 3 (2 steps). The predictor says wall for every cell from x = 1 on.
  const FakePredictor predictor([](int x, int /*y*/) { return x >= 1; });
  const OccupancyGrid model = PredictedWallsModel(map, predictor, 0.5);
  EXPECT_EQ(model.At({0, 0}), kFree);
  EXPECT_EQ(model.At({1, 0}), kFree);  // known: kept
  EXPECT_EQ(model.At({2, 0}), kOccupied);
  EXPECT_EQ(model.At({3, 0}), kOccupied);
  EXPECT_EQ(model.At({4, 0}), kModelUnknown);  // beyond the band
  const FakePredictor none([](int, int) { return false; });
  EXPECT_EQ(PredictedWallsModel(map, none, 0.5).data(), OptimisticModel(map).data());
}

TEST(JointStrategyWallsTest, ADoorThePredictorClosesDrawsNobodyAndAGuessNeverEndsExploring) {
  const auto world = testing::TwoDoorRoom();
  // A robot a little left of the room's middle goes through the left door on the optimistic
  // model.
  const std::vector<RobotView> robots = {testing::Robot(0, 2.85, 2.05)};
  JointPlannerParams params = JointStrategy::DefaultParams();
  {
    JointStrategy joint(params);
    const auto d = joint.Decide(world.Context(robots), Deadline::Never());
    ASSERT_EQ(d.size(), 1u);
    ASSERT_TRUE(d[0].target);
    EXPECT_LT(d[0].target->x, 1.0);
  }
  params.wall_threshold = 0.5;
  // The predictor closes what lies left of the left door: the robot goes right.
  SetWallPredictorLoader(
      [] { return std::make_shared<FakePredictor>([](int x, int) { return x < 4; }); });
  {
    JointStrategy joint(params);
    const auto d = joint.Decide(world.Context(robots), Deadline::Never());
    ASSERT_EQ(d.size(), 1u);
    ASSERT_TRUE(d[0].target);
    EXPECT_GT(d[0].target->x, 5.0);
  }
  // Walls everywhere: no frontier is left on the predicted model, so the round is planned on
  // the optimistic one.
  SetWallPredictorLoader(
      [] { return std::make_shared<FakePredictor>([](int, int) { return true; }); });
  {
    JointStrategy joint(params);
    const auto d = joint.Decide(world.Context(robots), Deadline::Never());
    ASSERT_EQ(d.size(), 1u);
    ASSERT_TRUE(d[0].target);
    EXPECT_LT(d[0].target->x, 1.0);
  }
  SetWallPredictorLoader({});
  JointStrategy joint(params);
  EXPECT_THROW(joint.Decide(world.Context(robots), Deadline::Never()), std::runtime_error);
}

TEST(JointStrategyWallsTest, TheWallsKeyIsAThresholdInZeroToOne) {
  EXPECT_EQ(ParseJointPlannerParams("joint:walls=0.6", "joint").wall_threshold, 0.6);
  EXPECT_EQ(ParseJointPlannerParams("joint", "joint").wall_threshold, 0.0);
  EXPECT_THROW(ParseJointPlannerParams("joint:walls=1.5", "joint"), std::invalid_argument);
  EXPECT_THROW(ParseJointPlannerParams("joint:walls=-0.1", "joint"), std::invalid_argument);
}

}  // namespace
}  // namespace vorex
