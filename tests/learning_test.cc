// Learning that a test can see: vrmatd3 trained from scratch on a small world for a bounded
// number of episodes reaches a higher mean coverage within the step cap, on held-out seeds,
// than the very same actor before training. Seeded and single-threaded: deterministic. No
// timing asserts; about a minute in Release on one core.

#include <gtest/gtest.h>

#include <cstdio>

#include "cli/training_env.h"
#include "core/occupancy_grid.h"
#include "policy/learned/learned_strategies.h"
#include "policy/learned/trainer.h"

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
  const double untrained = MeanCoverage(
      [&] { return trainer.MakeGreedyStrategy(); }, world, config, held_out);

  std::vector<World> worlds;
  worlds.push_back(world);
  TrainingWorlds training(std::move(worlds));
  constexpr int kEpisodes = 240;
  for (int e = 0; e < kEpisodes; ++e) TrainOneEpisode(trainer, training);
  EXPECT_EQ(trainer.episodes(), kEpisodes);
  EXPECT_GT(trainer.gradient_updates(), 0);

  const double trained = MeanCoverage(
      [&] { return trainer.MakeGreedyStrategy(); }, world, config, held_out);
  std::printf("mean coverage in %d steps over %zu held-out seeds: untrained %.1f%%, trained "
              "%.1f%%\n",
              config.max_steps, held_out.size(), 100.0 * untrained, 100.0 * trained);
  EXPECT_GT(trained, untrained + 0.02);
}

}  // namespace
}  // namespace vorex
