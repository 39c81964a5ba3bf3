#pragma once
// vrptr, the Voronoi-recurrent pointer policy, and its trainer. Plain C++ (no torch).
//
// The policy picks, for each asking robot in ascending id order, one of the candidate goals of
// policy/candidates.h (frontier goals, already reachable; a later robot sees the earlier ones'
// choices). Its logits are a learned pointer over the candidates plus prior_weight times the
// utility score, so an untrained policy acts as `utility` and learning is a correction on it.
//
// Training: episodes acted by teachers (`utility`, `voronoi`) warm the replay and the actor
// (cross-entropy to the teacher's choice), then the policy acts itself, sampling from its
// softmax. Updates are off-policy over whole robot sequences: twin critics Q(s, k) for every
// candidate slot (they see the privileged true gain of each candidate, the actor never does),
// target critics, clipped double Q with the exact expectation over the finite candidate set
// (discrete soft actor-critic), delayed actor updates, soft target updates.
//
// Reward of robot i between its decisions t and t+1, shared by the team:
//   w_coverage * (C(t+1) - C(t)) - round_cost - second_cost * (time(t+1) - time(t))
// with C the explorable coverage (the evaluation's metric, from the PrivilegedView), plus
// completion_bonus at the last decision of an episode that reached the target coverage.
//
// Threads: BeginEpisode and EndEpisode on one thread; the strategies of several begun episodes
// may run on other threads at once (each holds its own copy of the actor).

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "policy/candidates.h"
#include "policy/joint_planner.h"
#include "policy/privileged_view.h"
#include "policy/strategy.h"

namespace vorex {

struct PointerConfig {
  int max_candidates = 32;
  int hidden = 64;
  double prior_weight = 10.0;  // on the utility score in the logits
  // The learned part of the logits starts at zero (the policy starts as `utility`); false: at
  // random (for tests that watch a policy learn from nothing).
  bool learned_starts_at_zero = true;
  double gamma = 0.98;
  double actor_lr = 3e-4;
  double critic_lr = 1e-3;
  int batch_sequences = 16;   // robot sequences per update
  int policy_delay = 2;       // critic updates per actor update
  double tau = 0.01;          // soft target update
  double entropy = 0.01;      // alpha of the soft actor loss
  double bc_weight = 0.1;     // cross-entropy to the teacher on teacher sequences
  int replay_episodes = 800;  // [episodes]
  int teacher_episodes = 64;  // the first episodes are acted by the teachers, in turn
  int warmup_episodes = 16;   // episodes stored before the first update
  int updates_per_episode = 4;
  // Decisions per sampled window of a robot's sequence; the window starts from the GRU state
  // the actor had there when it acted (stored with each decision).
  int window = 12;
  double w_coverage = 10.0;
  double round_cost = 0.05;
  double second_cost = 0.01;  // [1/s]
  double completion_bonus = 2.0;
  double target_coverage = 0.9;
  uint64_t seed = 1;
};

// The config as JSON and back (missing fields keep their defaults); throws std::runtime_error.
std::string PointerConfigToJson(const PointerConfig& config);
PointerConfig PointerConfigFromJson(const std::string& json);

// Who acts in an episode.
enum class PointerActing { kPolicy, kUtilityTeacher, kVoronoiTeacher };

// One episode being acted and recorded.
class PointerEpisode {
 public:
  virtual ~PointerEpisode() = default;
  // The strategy to run the episode with (valid while this object lives).
  virtual Strategy& strategy() = 0;
  virtual PointerActing acting() const = 0;
};

struct PointerStats {
  int episode = 0;           // episodes stored, this one included
  int decisions = 0;         // robot decisions recorded in it
  double reward = 0.0;       // its return, mean over robots
  int updates = 0;           // gradient updates run after it
  double critic_loss = 0.0;  // mean over them
  double actor_loss = 0.0;   // mean over the actor updates
};

class PointerTrainer {
 public:
  explicit PointerTrainer(const PointerConfig& config);
  // The trainer saved by Save (networks, optimisers, episode count; not the replay). Throws
  // std::runtime_error naming the file.
  static std::unique_ptr<PointerTrainer> Load(const std::string& path);
  ~PointerTrainer();
  PointerTrainer(const PointerTrainer&) = delete;
  PointerTrainer& operator=(const PointerTrainer&) = delete;

  const PointerConfig& config() const;
  int episodes() const;
  int64_t gradient_updates() const;
  // Who acts in episode "episode" (0-based): for the first teacher_episodes the teachers, in
  // blocks of four (so that a mix of worlds taken in turn sees both on every world), then the
  // policy.
  PointerActing ActingFor(int episode) const;

  // An episode acted by "acting", seeded by "seed", its reward from "privileged" (which must
  // outlive it and may not be null).
  std::unique_ptr<PointerEpisode> BeginEpisode(uint64_t seed, PointerActing acting,
                                               const PrivilegedView* privileged);
  // Stores the episode with its end (explorable coverage and simulated time at the end, whether
  // it reached the target) and runs updates_per_episode updates once warmup_episodes are stored.
  PointerStats EndEpisode(std::unique_ptr<PointerEpisode> episode, double final_coverage,
                          double final_time_s, bool success);

  // The current actor, greedy (argmax), as a strategy named "vrptr".
  std::unique_ptr<Strategy> MakeGreedyStrategy() const;

  // Throw std::runtime_error naming the file on failure. SaveActor writes the config and the
  // actor only: what policies/vrptr.pt ships and LoadPointerStrategy reads.
  void Save(const std::string& path) const;
  void SaveActor(const std::string& path) const;

  // Every actor parameter, flattened (for determinism checks).
  std::vector<float> ActorParameters() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The proposals per asking robot that the served `vrptr` hands the joint round search, and the
// largest fleet whose rounds it searches (a larger fleet takes the network's argmax).
inline constexpr int kServedSearchProposals = 3;
inline constexpr int kMaxSearchRobots = kJointMaxSearchRobots;

// The greedy vrptr strategy of the actor checkpoint at "path" (SaveActor or Save). With
// "search_proposals" > 0 it decides the rounds of fleets of at most kMaxSearchRobots by the
// joint round planner (policy/joint_planner.h, on the merged map with unknown space taken as
// free), whose options are its own best ones plus each robot's "search_proposals" best slots
// by the network's logits; 0: the network's argmax, as trained. Throws std::runtime_error
// naming the file when it is missing or not a vrptr checkpoint, std::invalid_argument for a
// "search_proposals" outside [0, 32]. "search" holds the round search's parameters
// (JointStrategy::DefaultParams() with proposals_and_own_options set when not given).
std::unique_ptr<Strategy> LoadPointerStrategy(const std::string& path, int search_proposals = 0,
                                              std::optional<JointPlannerParams> search = {});
// An untrained vrptr actor (the prior with weight "prior_weight" and a zero learned part),
// greedy: for tests.
std::unique_ptr<Strategy> MakeUntrainedPointerStrategy(double prior_weight, uint64_t seed = 1);

}  // namespace vorex
