#pragma once
// The trainer of the learned strategies: MATD3 (vrmatd3, rmatd3, matd3) with a replay buffer of
// whole-episode sequences, or MAPPO, behind one interface that takes its experience from outside:
// BeginEpisode hands out a Strategy that acts with exploration and records each decision round
// (observations, actions, the PGAHR reward, whose coverage term is the explorable coverage of
// the merged map as the episode's PrivilegedView measures it); the caller runs it in an
// episode (sim/ and server/ live below policy/, so the loop is in cli/) and then calls
// EndEpisode, which stores the sequence and runs the gradient updates. Plain C++ (no torch).
//
// One RL step is one synchronous decision round in which every robot gets a target; the trainer
// needs config.robots robots asking together (Schedule::kSync), and ignores other rounds.
//
// Sequences: the replay holds whole episodes (at most max_steps = 20 rounds), and every update
// unrolls the GRUs of the actor and the critics over whole sampled episodes from a zero hidden
// state, exactly as they were acted. With 20-step episodes no burn-in is needed: a window would
// save little and lose the start-of-episode context the hidden state carries.
//
// Determinism: every random draw (weights via torch::manual_seed(seed), exploration and
// smoothing noise, sampling) derives from config.seed; with one torch thread the same seed and
// the same experience give bit-identical networks.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "policy/learned/learned_config.h"
#include "policy/privileged_view.h"
#include "policy/strategy.h"

namespace vorex {

// One episode's experience, time-major: step t, robot k (ascending id), element e.
struct EpisodeData {
  int steps = 0;
  int robots = 0;
  int obs_size = 0;
  std::vector<float> obs;        // steps * robots * obs_size
  std::vector<float> actions;    // steps * robots * 2: MATD3 the noisy action acted, MAPPO the
                                 // unclipped Gaussian sample
  std::vector<float> rewards;    // steps * robots, PGAHR per robot
  std::vector<float> log_probs;  // steps * robots (MAPPO only)
  std::vector<float> values;     // steps * robots (MAPPO only)
};

struct UpdateStats {
  int updates = 0;           // gradient updates run (MAPPO: PPO epochs)
  double critic_loss = 0.0;  // mean over them (MAPPO: value loss)
  double actor_loss = 0.0;   // mean over the actor updates
};

struct EpisodeSummary {
  int episode = 0;      // episodes done, this one included
  int steps = 0;        // RL steps recorded
  double reward = 0.0;  // the episode's return, mean over robots
  UpdateStats update;
};

class Trainer {
 public:
  // Fresh networks and an empty replay, seeded with config.seed.
  explicit Trainer(const LearnerConfig& config);
  // The trainer saved at "path" by Save, to resume: networks, optimiser states, replay, random
  // state and episode count. Throws std::runtime_error naming the file.
  static std::unique_ptr<Trainer> Load(const std::string& path);
  ~Trainer();
  Trainer(const Trainer&) = delete;
  Trainer& operator=(const Trainer&) = delete;

  const LearnerConfig& config() const;
  int episodes() const;
  int64_t gradient_updates() const;
  int replay_size() const;

  // The exploring, recording strategy for the next episode (noise seeded by "seed"). Its reward
  // measures coverage C(t) with "view" (the episode's ground truth: the explorable share the
  // evaluation reports); only the reward sees it, never the actor. It refers to this trainer
  // and to "view": keep both alive while it is used; one at a time. Throws
  // std::invalid_argument when "view" is null.
  std::unique_ptr<Strategy> BeginEpisode(uint64_t seed, const PrivilegedView* view);
  // Ends the episode begun last: the last step's reward uses "final_coverage" (the explorable
  // coverage at the end, EpisodeResult::coverage); "success" (the episode ended at the target
  // coverage) makes sure that step has the completion reward R_c. Stores the sequence and
  // trains (MATD3: updates_per_episode updates once warmup_episodes are stored; MAPPO: a PPO
  // iteration every ppo_rollout_episodes).
  EpisodeSummary EndEpisode(double final_coverage, bool success);

  // The current actor as a greedy strategy (what a checkpoint of it would do).
  std::unique_ptr<Strategy> MakeGreedyStrategy() const;

  // Everything, for Load (resume). SaveActor: config, episode and the actor only (small; what
  // policies/ ships). Throw std::runtime_error naming the file on failure.
  void Save(const std::string& path) const;
  void SaveActor(const std::string& path) const;
  // Save into / Load from memory (for RunStore::SaveCheckpoint blobs).
  std::vector<uint8_t> SaveToBytes() const;

  // For tests and benchmarks: experience from outside, updates on demand.
  void AddEpisode(EpisodeData episode);
  UpdateStats Update(int updates);
  // The mean critic loss (both critics) of MATD3 on replay episodes "indices", no update.
  double CriticLoss(const std::vector<int>& indices) const;
  // Every parameter of every network, flattened, in a fixed order (for bit-identity checks).
  std::vector<float> Parameters() const;

 private:
  struct Impl;
  explicit Trainer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace vorex
