// The learned strategies for inference: the shared actor of a checkpoint, acting greedily.

#include <cstdlib>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

#include "policy/learned/decision_step.h"
#include "policy/learned/learned_strategies.h"
#include "policy/learned/networks.h"
#include "policy/learned/pointer_trainer.h"
#include "policy/learned/wall_model.h"

#ifndef VOREX_POLICY_DIR
#define VOREX_POLICY_DIR "policies"
#endif

namespace vorex {
namespace {

class LearnedStrategy final : public Strategy {
 public:
  LearnedStrategy(learned::LoadedActor loaded, std::string name)
      : loaded_(std::move(loaded)), name_(std::move(name)) {}

  std::string_view Name() const override { return name_; }
  void Reset(uint64_t /*seed*/) override { runner_.Reset(); }
  // The network acts for every asking robot at once: the deadline is checked before it.
  std::vector<DecisionRecord> Decide(const DecisionContext& context, Deadline deadline) override {
    if (deadline.Expired()) return CompleteOutOfTime(context, {});
    const RoundObservation round = ObserveRound(context, loaded_.config.observation);
    const std::vector<std::array<float, 2>> actions = runner_.Step(loaded_.actor, round);
    return TargetsOf(context, round.robots, actions, UsesVoronoi(loaded_.config.algo),
                     loaded_.config.action);
  }
  // The actor's GRU state per robot (none for matd3's MLP, whose memory is empty).
  std::string SaveState() const override { return learned::EncodeMemory(runner_.hidden()); }
  void RestoreState(std::string_view state) override {
    std::map<RobotId, double> unused;
    learned::DecodeMemory(state, loaded_.actor->trunk->hidden(), runner_.hidden(), unused);
  }

 private:
  learned::LoadedActor loaded_;
  std::string name_;
  learned::ActorRunner runner_;
};

// "search=N" (proposals per robot; kServedSearchProposals when not given) and the round
// search's parameters (joint's keys, ParseJointPlannerParams) of "vrptr:PARAMETERS". Throws
// std::invalid_argument naming a bad parameter.
struct VrptrParameters {
  int search = kServedSearchProposals;
  std::optional<JointPlannerParams> joint;  // none: the served defaults
};
VrptrParameters ParseVrptrParameters(const std::string& parameters) {
  VrptrParameters out;
  std::string rest;  // the joint planner's keys
  std::string_view items = parameters;
  while (!items.empty()) {
    const size_t next = items.find(':');
    const std::string item(items.substr(0, next));
    items = next == std::string_view::npos ? "" : items.substr(next + 1);
    const std::string key = "search=";
    if (item.substr(0, key.size()) != key) {
      rest += ":" + item;
      continue;
    }
    const std::string value = item.substr(key.size());
    size_t used = 0;
    int n = -1;
    try {
      n = std::stoi(value, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (value.empty() || used != value.size() || n < 0 || n > 32) {
      throw std::invalid_argument("vrptr: expected search=N with N in [0, 32], got \"" + item +
                                  "\"");
    }
    out.search = n;
  }
  if (!rest.empty()) {
    JointPlannerParams served = JointStrategy::DefaultParams();
    served.proposals_and_own_options = true;
    try {
      out.joint = ParseJointPlannerParams("vrptr" + rest, "vrptr", served);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string(e.what()) + "; and search=N");
    }
  }
  return out;
}

}  // namespace

namespace learned {
std::unique_ptr<Strategy> MakeGreedyStrategy(LoadedActor loaded) {
  const std::string name(AlgoName(loaded.config.algo));
  return std::make_unique<LearnedStrategy>(std::move(loaded), name);
}
}  // namespace learned

std::vector<std::string> LearnedStrategyNames() {
  return {"vrptr", "vrmatd3", "rmatd3", "matd3", "mappo"};
}

std::string ShippedPolicyDir() {
  const char* env = std::getenv("VOREX_POLICY_DIR");
  if (env != nullptr && env[0] != '\0') return env;
  return VOREX_POLICY_DIR;
}

std::string ShippedPolicyPath(std::string_view algo) {
  return ShippedPolicyDir() + "/" + std::string(algo) + ".pt";
}

std::unique_ptr<Strategy> LoadLearnedStrategy(const std::string& path,
                                              std::string_view expected_algo) {
  learned::LoadedActor loaded = learned::LoadActor(path);
  const std::string_view algo = AlgoName(loaded.config.algo);
  if (!expected_algo.empty() && algo != expected_algo) {
    throw std::runtime_error("policy checkpoint " + path + " holds a " + std::string(algo) +
                             " actor, not " + std::string(expected_algo));
  }
  return learned::MakeGreedyStrategy(std::move(loaded));
}

void SetTorchThreads(int threads) { learned::ApplyThreads(threads); }

void RegisterLearnedStrategies() {
  static bool threads_set = false;
  if (!threads_set) {
    threads_set = true;
    learned::ApplyThreads(1);
  }
  SetWallPredictorLoader(LoadShippedWallPredictor);
  // "vrptr" searches the round jointly with kServedSearchProposals proposals per robot;
  // "vrptr:search=N" with N (0: the network's argmax alone, as trained); joint's keys
  // ("vrptr:depth=2") set the search's parameters.
  RegisterStrategy(
      "vrptr",
      [](const StrategyOptions& options) {
        const VrptrParameters parameters = ParseVrptrParameters(options.parameters);
        return LoadPointerStrategy(
            options.policy.empty() ? ShippedPolicyPath("vrptr") : options.policy, parameters.search,
            parameters.joint);
      },
      /*takes_parameters=*/true);
  for (const std::string& name : LearnedStrategyNames()) {
    if (name == "vrptr") continue;
    RegisterStrategy(name, [name](const StrategyOptions& options) {
      const std::string path = options.policy.empty() ? ShippedPolicyPath(name) : options.policy;
      return LoadLearnedStrategy(path, name);
    });
  }
}

}  // namespace vorex
