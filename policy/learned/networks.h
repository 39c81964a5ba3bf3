#pragma once
// INTERNAL to vorex_learned (includes torch): the networks of section 3.2.2 and the checkpoint
// archive helpers. Only the .cc files of policy/learned/ include this header.

#include <torch/torch.h>

#include <array>
#include <map>
#include <memory>
#include <string>
#include <tuple>
#include <vector>

#include "policy/learned/learned_config.h"

namespace vorex::learned {

// FC(hidden)-ReLU, GRU(hidden) (or, without GRU, FC(hidden)-ReLU), FC(hidden)-ReLU, FC(out):
// the trunk every actor, critic and value network shares. Input [T, B, in] (time first),
// "h0" [1, B, hidden] or undefined (zeros); returns the output [T, B, out] and the last hidden
// state [1, B, hidden] (h0 unchanged without GRU).
class TrunkImpl : public torch::nn::Module {
 public:
  TrunkImpl(int64_t in, int64_t hidden, int64_t out, bool gru);
  std::tuple<torch::Tensor, torch::Tensor> forward(const torch::Tensor& x, const torch::Tensor& h0);
  bool recurrent() const { return recurrent_; }
  int64_t hidden() const { return hidden_; }

 private:
  bool recurrent_;
  int64_t hidden_;
  torch::nn::Linear fc1_{nullptr}, mid_{nullptr}, fc2_{nullptr}, out_{nullptr};
  torch::nn::GRU gru_{nullptr};
};
TORCH_MODULE(Trunk);

// The shared actor: the trunk with a tanh output of 2 (the action in (-1, 1)), and for MAPPO a
// state-independent log standard deviation of its Gaussian.
class ActorImpl : public torch::nn::Module {
 public:
  ActorImpl(int64_t obs_size, int64_t hidden, bool gru, double initial_log_std);
  // [T, B, obs] -> the mean action [T, B, 2] in (-1, 1), and the hidden state.
  std::tuple<torch::Tensor, torch::Tensor> forward(const torch::Tensor& obs,
                                                   const torch::Tensor& h0);
  Trunk trunk{nullptr};
  torch::Tensor log_std;
};
TORCH_MODULE(Actor);

// A centralised critic (or MAPPO value function): the trunk with a linear scalar output on the
// joint input, [T, B, in] -> [T, B, 1].
Trunk MakeCritic(int64_t joint_size, int64_t hidden, bool gru);

Actor MakeActor(const LearnerConfig& config);
int64_t ObsSize(const LearnerConfig& config);

// Copies every parameter of "from" into "to" (same architecture), or the Polyak average
// to = tau * from + (1 - tau) * to.
void HardCopy(torch::nn::Module& from, torch::nn::Module& to);
void SoftUpdate(torch::nn::Module& from, torch::nn::Module& to, double tau);

// Reads the checkpoint archive at "path"; throws std::runtime_error naming the file when it is
// missing or not a vorex checkpoint.
torch::serialize::InputArchive OpenCheckpoint(const std::string& path);
std::string ReadString(torch::serialize::InputArchive& archive, const std::string& key,
                       const std::string& path);
int64_t ReadInt(torch::serialize::InputArchive& archive, const std::string& key,
                const std::string& path);
// The actor stored under "actor" with its config; throws std::runtime_error naming the file.
struct LoadedActor {
  LearnerConfig config;
  Actor actor{nullptr};
  int64_t episode = 0;
};
LoadedActor LoadActor(const std::string& path);

inline constexpr const char* kFormat = "vorex-learned-checkpoint-1";

// Sets torch's intra-op threads and OpenBLAS's (and, once per process, torch's inter-op
// threads).
void ApplyThreads(int threads);

}  // namespace vorex::learned

namespace vorex {
struct RoundObservation;
}

namespace vorex::learned {

// The shared actor run one decision round at a time, with one GRU hidden state per robot
// (zero at the episode's start and for a robot seen for the first time).
class ActorRunner {
 public:
  // The mean actions [n][2] of the robots of "round", advancing their hidden states.
  std::vector<std::array<float, 2>> Step(Actor& actor, const RoundObservation& round);
  void Reset() { hidden_.clear(); }
  // The robots' hidden states (Strategy::SaveState and RestoreState).
  std::map<RobotId, torch::Tensor>& hidden() { return hidden_; }
  const std::map<RobotId, torch::Tensor>& hidden() const { return hidden_; }

 private:
  std::map<RobotId, torch::Tensor> hidden_;
};

// A learned strategy's memory as bytes (Strategy::SaveState): per robot its GRU hidden state
// and, optionally, one number (vrptr's known share at the robot's last decision). Little-endian
// binary, "VXM1" first. DecodeMemory takes what EncodeMemory gave, every hidden state
// [1, 1, "hidden"]; it throws std::invalid_argument for bytes of another form or size.
std::string EncodeMemory(const std::map<RobotId, torch::Tensor>& hidden,
                         const std::map<RobotId, double>& scalars = {});
void DecodeMemory(std::string_view bytes, int64_t hidden, std::map<RobotId, torch::Tensor>& states,
                  std::map<RobotId, double>& scalars);

}  // namespace vorex::learned

namespace vorex {
class Strategy;
}

namespace vorex::learned {
// The greedy strategy of "loaded" (defined in learned_strategy.cc).
std::unique_ptr<Strategy> MakeGreedyStrategy(LoadedActor loaded);
}  // namespace vorex::learned
