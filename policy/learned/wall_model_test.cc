// The learned wall predictor. Links torch: labelled "torch", not in the sanitizer build.

#include "policy/learned/wall_model.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "policy/learned/learned_strategies.h"

namespace vorex {
namespace {

std::filesystem::path TempFile(const std::string& name) {
  return std::filesystem::temp_directory_path() /
         (name + "-" + std::to_string(::getpid()) + "-" +
          ::testing::UnitTest::GetInstance()->current_test_info()->name());
}

// A 6 m x 6 m room at 0.1 m with a straight wall across it at a random column or row, seen up
// to a random point along it: the map knows the free space on one side and the wall's first
// part; the truth goes on straight. What a predictor can learn: walls continue.
struct Scene {
  OccupancyGrid map, truth;
};
Scene RandomScene(std::mt19937_64& rng) {
  const GridGeometry g(0.1, {0.0, 0.0}, {60, 60});
  Scene s{OccupancyGrid(g, kUnknown), OccupancyGrid(g, kFree)};
  std::uniform_int_distribution<int> at(20, 40), seen(15, 35);
  const int k = at(rng), until = seen(rng);
  const bool vertical = rng() % 2 == 0;
  for (int a = 0; a < 60; ++a) {
    for (int b = 0; b < 60; ++b) {
      const int x = vertical ? a : b, y = vertical ? b : a;  // a across the wall, b along it
      if (a == k) s.truth.Set({x, y}, kOccupied);
      if (a < k && a > k - 12 && b < until) s.map.Set({x, y}, kFree);
      if (a == k && b < until) s.map.Set({x, y}, kOccupied);
    }
  }
  return s;
}

std::vector<WallSample> Crops(int scenes, const WallModelConfig& config, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<WallSample> out;
  for (int i = 0; i < scenes; ++i) {
    const Scene s = RandomScene(rng);
    const CoarseMap view(s.map, config.band_cells, config.margin_cells);
    AppendWallCrops(view, view.Labels(s.truth), 32, 2, rng, out);
  }
  return out;
}

TEST(WallModelTest, LearnsThatWallsGoOnOnHeldOutScenes) {
  SetTorchThreads(1);
  WallModelConfig config;
  config.channels = 8;
  config.seed = 3;
  const std::vector<WallSample> train = Crops(60, config, 11), held_out = Crops(20, config, 12);
  WallModel model(config);
  // The loss of the best constant guess, the share of walls among the held-out band cells.
  const WallScores untrained = model.Score(held_out, 0.5);
  const double rate = double(untrained.walls) / double(untrained.cells);
  const double constant = -(rate * std::log(rate) + (1 - rate) * std::log(1 - rate));
  std::mt19937_64 rng(5);
  for (int epoch = 0; epoch < 25; ++epoch) model.TrainEpoch(train, 8, 3e-3, rng);
  const WallScores trained = model.Score(held_out, 0.5);
  EXPECT_LT(trained.loss, 0.6 * constant) << "constant " << constant;
  EXPECT_GT(trained.recall(), 0.5);
  EXPECT_GT(trained.precision(), 0.5);
}

TEST(WallModelTest, ACheckpointRoundTripsAndABadOneIsRefusedNamingTheFile) {
  WallModelConfig config;
  config.channels = 4;
  config.seed = 9;
  const WallModel model(config);
  std::mt19937_64 rng(1);
  const Scene s = RandomScene(rng);
  const CoarseMap view(s.map, config.band_cells, config.margin_cells);
  const auto path = TempFile("walls.pt");
  model.Save(path.string());
  const auto loaded = WallModel::Load(path.string());
  EXPECT_EQ(loaded->config().channels, 4);
  EXPECT_EQ(loaded->OccupiedProbability(view), model.OccupiedProbability(view));
  std::filesystem::remove(path);

  const auto junk = TempFile("walls-junk.pt");
  std::ofstream(junk) << "not a checkpoint";
  try {
    WallModel::Load(junk.string());
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(junk.string()), std::string::npos);
  }
  std::filesystem::remove(junk);
  EXPECT_THROW(WallModel::Load(ShippedPolicyPath("vrptr")), std::runtime_error);
  EXPECT_THROW(WallModel::Load(TempFile("missing.pt").string()), std::runtime_error);
}

TEST(WallModelTest, TheShippedPredictorLoadsAndGivesAProbabilityPerCoarseCell) {
  const std::shared_ptr<const WallPredictor> shipped = LoadShippedWallPredictor();
  std::mt19937_64 rng(2);
  const Scene s = RandomScene(rng);
  const CoarseMap view(s.map, shipped->band_cells(), shipped->margin_cells());
  const std::vector<float> p = shipped->OccupiedProbability(view);
  ASSERT_EQ(p.size(), view.state().size());
  for (const float x : p) {
    EXPECT_GE(x, 0.0f);
    EXPECT_LE(x, 1.0f);
  }
}

}  // namespace
}  // namespace vorex
