// Learning that a test can see: vrmatd3 trained from scratch on a small world for a bounded
// number of episodes reaches a higher mean coverage within the step cap, on held-out seeds,
// than the very same actor before training. Seeded and single-threaded: deterministic. No
// timing asserts; about a minute in Release on one core.

#include <gtest/gtest.h>

#include <cstdio>

#include "cli/training_env.h"
#include "core/occupancy_grid.h"
#include "policy/learned/learned_strategies.h"
#include "policy/learned/pointer_trainer.h"
#include "policy/learned/trainer.h"
#include "policy/utility_strategy.h"

namespace vorex {
namespace {

void Fill(OccupancyGrid& map, int x0, int y0, int x1, int y1, int8_t value) {
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) map.Set({x, y}, value);
  }
}

// 12 m x 8 m at 0.1 m: five rooms, two below a wall at y = 4 m and three above it, joined by
// 1 m doors. Larger than one scan sees, small enough that 6 decision rounds can cover most of it
// when the targets are well chosen.
World FiveRooms() {
  OccupancyGrid map(GridGeometry(0.1, {0.0, 0.0}, {120, 80}), kFree);
  Fill(map, 0, 0, 119, 1, kOccupied);
  Fill(map, 0, 78, 119, 79, kOccupied);
  Fill(map, 0, 0, 1, 79, kOccupied);
  Fill(map, 118, 0, 119, 79, kOccupied);
  Fill(map, 0, 39, 119, 40, kOccupied);  // the middle wall, doors at x = 2, 6 and 10 m
  for (int door_x : {20, 60, 100}) Fill(map, door_x - 5, 39, door_x + 4, 40, kFree);
  Fill(map, 59, 0, 60, 39, kOccupied);  // below: two rooms, a door at y = 2 m
  Fill(map, 59, 15, 60, 24, kFree);
  for (int wall_x : {39, 79}) {  // above: three rooms, doors at y = 6 m
    Fill(map, wall_x, 40, wall_x + 1, 79, kOccupied);
    Fill(map, wall_x, 55, wall_x + 1, 64, kFree);
  }
  Fill(map, 28, 10, 32, 14, kOccupied);  // clutter
  Fill(map, 88, 58, 92, 70, kOccupied);
  return World("five-rooms", map);
}

TEST(LearningTest, TrainedVrmatd3CoversMoreThanTheSameActorUntrained) {
  SetTorchThreads(1);
  LearnerConfig config;
  config.algo = Algo::kVrMatd3;
  config.seed = 1;
  config.hidden = 64;  // the paper's layout at a quarter of the width, to fit the test's budget
  config.max_steps = 6;
  config.warmup_episodes = 8;
  config.updates_per_episode = 10;
  config.reward.c_target = 0.98;  // episodes run to the step cap
  Trainer trainer(config);

  const World world = FiveRooms();
  std::vector<uint64_t> held_out;
  for (uint64_t s = 0; s < 24; ++s) held_out.push_back(900000 + s);
  // The same actor before training: the trainer's initial weights, greedy.
  const double untrained =
      MeanCoverage([&] { return trainer.MakeGreedyStrategy(); }, world, config, held_out);

  std::vector<World> worlds;
  worlds.push_back(world);
  TrainingWorlds training(std::move(worlds));
  constexpr int kEpisodes = 240;
  for (int e = 0; e < kEpisodes; ++e) TrainOneEpisode(trainer, training);
  EXPECT_EQ(trainer.episodes(), kEpisodes);
  EXPECT_GT(trainer.gradient_updates(), 0);

  const double trained =
      MeanCoverage([&] { return trainer.MakeGreedyStrategy(); }, world, config, held_out);
  std::printf(
      "mean coverage in %d steps over %zu held-out seeds: untrained %.1f%%, trained "
      "%.1f%%\n",
      config.max_steps, held_out.size(), 100.0 * untrained, 100.0 * trained);
  EXPECT_GT(trained, untrained + 0.02);
}

// vrptr with its learned part at zero and a high prior drives whole episodes exactly as
// `utility` does: the same rounds, the same simulated time, the same coverage.
TEST(PointerLearningTest, AnUntrainedPointerWithAHighPriorRunsUtilitysEpisodes) {
  SetTorchThreads(1);
  const World world = FiveRooms();
  for (uint64_t seed : {3u, 4u}) {
    const EpisodeConfig config = PointerEpisodeConfig(2, 40, seed);
    const EpisodeResult u =
        RunWithStrategy(world, config, std::make_unique<UtilityStrategy>()).result;
    const EpisodeResult p =
        RunWithStrategy(world, config, MakeUntrainedPointerStrategy(100.0)).result;
    EXPECT_EQ(p.steps, u.steps);
    EXPECT_EQ(p.time_s, u.time_s);
    EXPECT_EQ(p.coverage, u.coverage);
  }
}

// Learning that a test can see for vrptr: a pointer policy that starts at random (no prior, a
// random learned part) and is trained for a bounded number of episodes (teachers first, then
// itself) explores the held-out seeds faster than the very same actor before training.
TEST(PointerLearningTest, TrainedVrptrExploresFasterThanTheSameActorUntrained) {
  SetTorchThreads(1);
  PointerConfig config;
  config.seed = 2;
  config.hidden = 32;
  config.prior_weight = 0.0;
  config.learned_starts_at_zero = false;
  config.teacher_episodes = 24;
  config.warmup_episodes = 8;
  config.updates_per_episode = 8;
  config.bc_weight = 1.0;
  PointerTrainer trainer(config);
  const World world = FiveRooms();
  constexpr int kMaxSteps = 40;
  auto mean_time = [&](Strategy& strategy) {
    double sum = 0.0;
    for (uint64_t s = 0; s < 12; ++s) {
      strategy.Reset(s);
      sum +=
          RunWithBorrowedStrategy(world, PointerEpisodeConfig(2, kMaxSteps, 800000 + s), strategy)
              .result.time_s;
    }
    return sum / 12.0;
  };
  const double untrained = mean_time(*trainer.MakeGreedyStrategy());

  std::vector<World> worlds;
  worlds.push_back(world);
  TrainingWorlds training(std::move(worlds));
  constexpr int kEpisodes = 48;
  const auto episodes = TrainPointerEpisodes(trainer, training, 2, kMaxSteps, kEpisodes, 2);
  EXPECT_EQ(static_cast<int>(episodes.size()), kEpisodes);
  EXPECT_EQ(trainer.episodes(), kEpisodes);
  EXPECT_GT(trainer.gradient_updates(), 0);

  const double trained = mean_time(*trainer.MakeGreedyStrategy());
  std::printf(
      "vrptr mean exploration time over 12 held-out seeds: untrained %.1f s, trained "
      "%.1f s\n",
      untrained, trained);
  EXPECT_LT(trained, 0.9 * untrained);
}

}  // namespace
}  // namespace vorex
