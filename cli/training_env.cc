#include "cli/training_env.h"

#include <algorithm>
#include <sstream>
#include <stdexcept>

#include "policy/learned/decision_step.h"
#include "server/coordinator.h"

namespace vorex {

TrainingWorlds::TrainingWorlds(const std::vector<std::string>& specs, uint64_t seed)
    : seed_(seed) {
  for (const std::string& s : specs) {
    if (s == "mix") {
      for (const char* w : {"corridor", "hall", "office", "random"}) specs_.push_back(w);
    } else {
      specs_.push_back(s);
    }
  }
  if (specs_.empty()) throw std::invalid_argument("no training world given");
  for (const std::string& s : specs_) {
    if (s != "random" && !cache_.count(s)) cache_.emplace(s, MakeWorld(s));
  }
}

TrainingWorlds::TrainingWorlds(std::vector<World> worlds) {
  for (World& w : worlds) {
    specs_.push_back(w.name());
    cache_.emplace(w.name(), std::move(w));
  }
  if (specs_.empty()) throw std::invalid_argument("no training world given");
}

const World& TrainingWorlds::For(int episode) {
  std::string spec = specs_[static_cast<size_t>(episode) % specs_.size()];
  if (spec == "random") {
    const uint64_t index = (static_cast<uint64_t>(episode) / specs_.size()) % kRandomPool;
    spec = "random:" + std::to_string(seed_ * 1000 + 100 + index);
  }
  auto it = cache_.find(spec);
  if (it == cache_.end()) it = cache_.emplace(spec, MakeWorld(spec)).first;
  return it->second;
}

EpisodeOutcome RunWithStrategy(const World& world, const EpisodeConfig& config,
                               std::unique_ptr<Strategy> strategy) {
  CoordinatorConfig coordinator_config;
  coordinator_config.map_geometry = world.geometry();
  coordinator_config.seed = config.seed;
  coordinator_config.inflation.robot_radius = config.spec.radius;
  Coordinator coordinator(coordinator_config, std::move(strategy));
  EpisodeOutcome outcome;
  outcome.result = RunEpisode(world, config, coordinator);
  outcome.known_fraction = KnownFraction(coordinator.merged_map().ToOccupancyGrid());
  outcome.result.explored = {};
  outcome.result.tracks.clear();
  return outcome;
}

EpisodeConfig TrainingEpisodeConfig(const LearnerConfig& trainer_config, uint64_t seed) {
  EpisodeConfig config;
  config.robots = trainer_config.robots;
  config.seed = seed;
  config.max_steps = trainer_config.max_steps;
  config.target_coverage = trainer_config.reward.c_target;
  config.schedule = Schedule::kSync;
  return config;
}

uint64_t TrainingEpisodeSeed(uint64_t seed, int episode) {
  return seed * 1000003ULL + static_cast<uint64_t>(episode) + 1;
}

TrainedEpisode TrainOneEpisode(Trainer& trainer, TrainingWorlds& worlds) {
  const int episode = trainer.episodes();
  const uint64_t seed = TrainingEpisodeSeed(trainer.config().seed, episode);
  const World& world = worlds.For(episode);
  TrainedEpisode trained;
  trained.world = world.name();
  trained.outcome = RunWithStrategy(world, TrainingEpisodeConfig(trainer.config(), seed),
                                    trainer.BeginEpisode(seed));
  trained.summary =
      trainer.EndEpisode(trained.outcome.known_fraction, trained.outcome.result.success);
  return trained;
}

double MeanCoverage(const std::function<std::unique_ptr<Strategy>()>& make, const World& world,
                    const LearnerConfig& config, const std::vector<uint64_t>& seeds) {
  double sum = 0.0;
  for (uint64_t s : seeds) {
    sum += RunWithStrategy(world, TrainingEpisodeConfig(config, s), make()).result.coverage;
  }
  return seeds.empty() ? 0.0 : sum / static_cast<double>(seeds.size());
}

}  // namespace vorex
