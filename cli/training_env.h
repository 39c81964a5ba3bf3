#pragma once
// The trainer's environment: the episode loop that policy/learned/ cannot own (sim/ and
// server/ sit below policy/). Each episode runs the simulated fleet against a Coordinator that
// holds the trainer's recording strategy, then hands the end-of-episode signal (the merged map's
// known share, success) back to the trainer. Also the `vorex train` command's options.

#include <CLI/CLI.hpp>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/coverage.h"
#include "policy/learned/pointer_trainer.h"
#include "policy/learned/trainer.h"
#include "policy/privileged_view.h"
#include "policy/strategy.h"
#include "sim/episode_runner.h"
#include "sim/world.h"

namespace vorex {

// The worlds of a training run: built-in names, YAML maps and random:SEED, plus "random",
// which stands for a procedural world that changes from episode to episode (one of
// kRandomPool worlds derived from the training seed), and "mix" for corridor,hall,office,random.
class TrainingWorlds {
 public:
  static constexpr int kRandomPool = 64;
  // Throws std::invalid_argument naming a world that does not exist.
  TrainingWorlds(const std::vector<std::string>& specs, uint64_t seed);
  // Exactly "worlds", in turn (for tests with hand-made worlds).
  explicit TrainingWorlds(std::vector<World> worlds);
  // The world of episode "episode" (0-based): the specs in turn.
  const World& For(int episode);

 private:
  std::vector<std::string> specs_;
  uint64_t seed_ = 0;
  std::map<std::string, World> cache_;
};

struct EpisodeOutcome {
  EpisodeResult result;
  double known_fraction = 0.0;  // the merged map's KnownFraction at the end
};

// One episode of "strategy" on "world" with a fresh Coordinator (as `vorex sim` runs it).
EpisodeOutcome RunWithStrategy(const World& world, const EpisodeConfig& config,
                               std::unique_ptr<Strategy> strategy);

// The episode config of training and evaluation for "trainer_config": robots, step cap,
// target coverage 90 %, the sync schedule (one RL step = one decision round).
EpisodeConfig TrainingEpisodeConfig(const LearnerConfig& trainer_config, uint64_t seed);

// The seed of training episode "episode" (0-based) of a run seeded "seed".
uint64_t TrainingEpisodeSeed(uint64_t seed, int episode);

struct TrainedEpisode {
  EpisodeSummary summary;
  EpisodeOutcome outcome;
  std::string world;
};
// Trains "trainer" for one more episode on "worlds", its reward measured on the episode's
// ground truth (a WorldPrivilegedView of the world and the episode's start poses).
TrainedEpisode TrainOneEpisode(Trainer& trainer, TrainingWorlds& worlds);

// The mean final true coverage, in [0, 1], of the strategies "make" builds, over "seeds" on
// "world" with the training episode config.
double MeanCoverage(const std::function<std::unique_ptr<Strategy>()>& make, const World& world,
                    const LearnerConfig& config, const std::vector<uint64_t>& seeds);

// The ground truth of one episode for the reward and the critics of a learned strategy: the
// explorable area of "world" from the episode's start poses (as RunEpisode samples them).
class WorldPrivilegedView final : public PrivilegedView {
 public:
  WorldPrivilegedView(const World& world, const EpisodeConfig& config);
  double Coverage(const OccupancyGrid& map) const override;
  // Cells of the explorable area, unknown in "map", met by 120 rays cast on the truth.
  double TrueGain(const OccupancyGrid& map, Point2 from, double range) const override;

 private:
  const World& world_;
  ExplorableArea area_;
};

// One episode of "strategy" (not owned, alive for the call) on "world".
EpisodeOutcome RunWithBorrowedStrategy(const World& world, const EpisodeConfig& config,
                                       Strategy& strategy);

// The episode config of vrptr's training: "robots", step cap "max_steps", 90 %, sync.
EpisodeConfig PointerEpisodeConfig(int robots, int max_steps, uint64_t seed);

struct PointerTrainedEpisode {
  PointerStats stats;
  EpisodeOutcome outcome;
  std::string world;
  PointerActing acting = PointerActing::kPolicy;
  double wall_s = 0.0;
};
// Trains "trainer" for "count" more episodes on "worlds", up to "jobs" of them acted at once
// on their own threads, stored and trained on in episode order. A pipeline one batch deep: the
// episodes of a batch act with the actor as it was before the previous batch's updates, which
// run on the calling thread while they act. "on_stored" (if set) is called on the calling
// thread after each episode is stored and its updates ran (the trainer may be saved there),
// and the episodes are returned only when it is not set. Deterministic for a given count and jobs.
std::vector<PointerTrainedEpisode> TrainPointerEpisodes(
    PointerTrainer& trainer, TrainingWorlds& worlds, int robots, int max_steps, int count, int jobs,
    const std::function<void(const PointerTrainedEpisode&)>& on_stored = {});

struct TrainOptions {
  std::string algo = "vrmatd3";
  std::string world = "hall";
  int episodes = 800;
  uint64_t seed = 1;
  std::string out;        // full training checkpoint; default ALGO.ckpt
  std::string actor_out;  // actor-only checkpoint; default: --out with .pt
  std::string resume;
  std::string csv;  // default: --out with .csv
  std::string db;   // also store the final checkpoint in this SQLite file
  int threads = 1;
  int robots = 2;
  int max_steps = 0;  // 0: the algorithm's default (20 for the paper's, 60 for vrptr)
  int jobs = 2;       // vrptr: episodes acted at once
  int updates_per_episode = 10;
  int save_every = 50;
  int epochs = 8;  // walls: passes over the collected crops
  bool quiet = false;
};
void AddTrainOptions(CLI::App& app, TrainOptions& options);
int RunTrain(const TrainOptions& options);
// `vorex train --algo walls` (cli/wall_train.cc): the wall predictor of the round search.
int RunWallTrain(const TrainOptions& options);

}  // namespace vorex
