#pragma once
// The configuration of a learned strategy and its trainer: which algorithm, the networks'
// size, the MATD3 / MAPPO hyperparameters (defaults: the paper's table 1), and the observation,
// action and reward settings it was trained with. Plain C++: no torch.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "policy/action_transform.h"
#include "policy/observation.h"
#include "policy/reward.h"

namespace vorex {

enum class Algo {
  kVrMatd3,  // Voronoi cells + GRU actor and critics, MATD3 (the paper's V-R-MATD3)
  kRMatd3,   // GRU, no Voronoi
  kMatd3,    // MLP (no GRU), no Voronoi
  kMappo,    // PPO with a centralised value function, GRU, no Voronoi (Yu et al. 2022)
};
std::string_view AlgoName(Algo algo);  // "vrmatd3", "rmatd3", "matd3", "mappo"
std::optional<Algo> ParseAlgo(std::string_view name);
bool UsesVoronoi(Algo algo);
bool UsesGru(Algo algo);

struct LearnerConfig {
  Algo algo = Algo::kVrMatd3;
  int robots = 2;             // the fleet size the centralised critics are built for
  int hidden = 256;           // table 1: hidden units of every layer
  int max_steps = 20;         // table 1: RL steps (decision rounds) per episode
  double gamma = 0.9;         // table 1
  double actor_lr = 2.5e-4;   // table 1
  double critic_lr = 2.5e-4;  // table 1
  // Table 1: transitions (RL steps) per gradient update. The update samples whole episodes,
  // ceil(batch / max_steps) of them: 4 sequences of 20 steps for the defaults.
  int batch = 64;
  double noise_std = 0.3;  // table 1: Gaussian exploration noise on the actions
  // MATD3 (Fujimoto et al. 2018 defaults).
  double target_noise_std = 0.2;  // target policy smoothing
  double target_noise_clip = 0.5;
  int policy_delay = 2;        // critic updates per actor (and target) update
  double tau = 0.005;          // soft target update
  int replay_episodes = 2000;  // replay capacity [episodes]
  int warmup_episodes = 16;    // episodes collected before the first update
  // Gradient updates after each episode; TD3 updates once per environment step, which with
  // 20-step episodes would be 20. 10 (one per two RL steps) keeps 800 hall episodes within the
  // issue's 20 minutes on two cores.
  int updates_per_episode = 10;
  // MAPPO.
  int ppo_rollout_episodes = 8;  // episodes per PPO iteration
  int ppo_epochs = 4;
  double ppo_clip = 0.2;
  double gae_lambda = 0.95;
  double entropy_coef = 0.01;
  double initial_log_std = -1.2;  // exp(-1.2) = 0.3, the table's noise std
  uint64_t seed = 1;

  ObservationConfig observation;
  ActionConfig action;
  RewardConfig reward;
};

// The config as a JSON object string and back (every field above; missing fields keep their
// defaults). Throws std::runtime_error on malformed JSON or an unknown algorithm.
std::string ConfigToJson(const LearnerConfig& config);
LearnerConfig ConfigFromJson(const std::string& json);

}  // namespace vorex
