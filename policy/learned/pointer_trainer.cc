#include "policy/learned/pointer_trainer.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <stdexcept>

#include "core/coverage.h"
#include "policy/joint_planner.h"
#include "policy/learned/networks.h"
#include "policy/learned/pointer_network.h"

namespace vorex {
namespace {

using torch::Tensor;
using torch::indexing::Slice;

constexpr const char* kPointerFormat = "vorex-pointer-checkpoint-1";
constexpr int64_t F = kCandidateFeatures;
constexpr int64_t G = kRobotFeatures;

// One recorded decision of one robot.
struct StepRecord {
  std::vector<float> features, robot, prior, privileged;
  std::vector<float> hidden;  // the actor's GRU state before this decision (empty: zeros)
  int count = 0;
  int action = 0;
  int teacher_action = -1;  // the teacher's slot on teacher episodes, else -1
  double coverage = 0.0;    // explorable coverage when deciding
  double time_s = 0.0;      // [s] when deciding
};

// One robot's decisions in one episode, with their rewards once the episode ended.
struct Sequence {
  std::vector<StepRecord> steps;
  std::vector<float> rewards;
};

learned::PointerActor MakePointerActor(const PointerConfig& c) {
  return learned::PointerActor(F, G, c.hidden, c.prior_weight, c.learned_starts_at_zero);
}

learned::PointerCritic MakePointerCritic(const PointerConfig& c) {
  return learned::PointerCritic(F, G, c.hidden);
}

// The actor's logits for one robot's observation, one round on from hidden state "h" (updated).
std::vector<float> StepLogits(learned::PointerActor& actor, const CandidateObservation& obs,
                              int64_t K, Tensor& h) {
  torch::NoGradGuard no_grad;
  std::vector<float> mask(static_cast<size_t>(K), 0.0f);
  for (int k = 0; k < obs.count; ++k) mask[static_cast<size_t>(k)] = 1.0f;
  auto blob = [](const std::vector<float>& v, at::IntArrayRef shape) {
    return torch::from_blob(const_cast<float*>(v.data()), shape).clone();
  };
  const Tensor x = blob(obs.features, {1, 1, K, F});
  const Tensor r = blob(obs.robot_features, {1, 1, G});
  const Tensor m = blob(mask, {1, 1, K});
  const Tensor p = blob(obs.prior, {1, 1, K});
  auto [logits, hT] = actor->forward(x, r, m, p, h);
  h = hT;
  const Tensor l = logits.reshape({K}).contiguous();
  return std::vector<float>(l.data_ptr<float>(), l.data_ptr<float>() + K);
}

int Argmax(const std::vector<float>& logits, int count) {
  int best = 0;
  for (int k = 1; k < count; ++k) {
    if (logits[static_cast<size_t>(k)] > logits[static_cast<size_t>(best)]) best = k;
  }
  return best;
}

int Sample(const std::vector<float>& logits, int count, std::mt19937_64& rng) {
  const float top = *std::max_element(logits.begin(), logits.begin() + count);
  std::vector<double> weights(static_cast<size_t>(count));
  for (int k = 0; k < count; ++k) {
    weights[static_cast<size_t>(k)] = std::exp(static_cast<double>(logits[k] - top));
  }
  std::discrete_distribution<int> pick(weights.begin(), weights.end());
  return pick(rng);
}

enum class Choice { kGreedy, kSample, kUtility, kVoronoi };

// vrptr acting: greedily (served), sampling, or as a teacher; optionally recording.
class PointerStrategy final : public Strategy {
 public:
  PointerStrategy(learned::PointerActor actor, const PointerConfig& config, Choice choice,
                  uint64_t seed, const PrivilegedView* privileged, bool record,
                  JointPlannerParams search = ServedSearchParams())
      : actor_(std::move(actor)),
        config_(config),
        choice_(choice),
        rng_(seed),
        privileged_(privileged),
        record_(record),
        search_params_(search),
        joint_(search) {
    actor_->eval();
  }

  // The served search's parameters: joint's, its own options beside the proposals.
  static JointPlannerParams ServedSearchParams() {
    JointPlannerParams p = JointStrategy::DefaultParams();
    p.proposals_and_own_options = true;
    return p;
  }

  // With "proposals" > 0 (greedy choice only), each asking robot's "proposals" best slots by
  // the network's logits join the joint round planner's own options (policy/joint_planner.h),
  // which picks the round's assignment; 0: the network's argmax, as trained.
  void SetSearch(int proposals) { search_ = proposals; }

  std::string_view Name() const override { return "vrptr"; }
  void Reset(uint64_t seed) override {
    rng_.seed(seed);
    hidden_.clear();
    last_known_.clear();
    sequences_.clear();
  }

  // Checks "deadline" between robots. The cell is the robot's geodesic cell as the network saw
  // it: the goal cells of its candidate slots marked in-cell (feature 3).
  std::vector<DecisionRecord> Decide(const DecisionContext& context, Deadline deadline) override {
    CandidateOptions options;
    options.max_candidates = config_.max_candidates;
    CandidateRound round(context, options, record_ ? privileged_ : nullptr);
    const double known = KnownShare(context.map);
    const double coverage = record_ && privileged_ ? privileged_->Coverage(context.map) : 0.0;
    const int64_t K = config_.max_candidates;
    std::vector<DecisionRecord> decisions;
    std::vector<std::vector<Point2>> proposals;
    const bool search = search_ > 0 && choice_ == Choice::kGreedy &&
                        static_cast<int>(context.robots.size()) <= kMaxSearchRobots;
    for (const size_t r : round.asking()) {
      if (deadline.Expired()) return CompleteOutOfTime(context, std::move(decisions));
      const RobotId id = context.robots[r].id;
      const auto last = last_known_.find(id);
      const double last_gain = last == last_known_.end() ? 0.0 : known - last->second;
      last_known_[id] = known;
      const CandidateObservation obs = round.Observe(r, last_gain);
      std::vector<Cell> in_cell;
      for (int k = 0; k < obs.count; ++k) {
        const std::optional<Cell> c = context.map.geometry().CellOf(obs.goals[k]);
        if (c && obs.features[k * kCandidateFeatures + 3] > 0.5f) in_cell.push_back(*c);
      }
      DecisionRecord decision =
          RecordFor(context.robots[r], std::nullopt, DecisionCell::Geodesic(std::move(in_cell)));
      if (obs.count == 0) {
        decisions.push_back(decision);
        continue;
      }
      Tensor& h = hidden_[id];
      std::vector<float> h_before;
      if (record_ && h.defined()) {
        const Tensor c = h.contiguous().reshape({-1});
        h_before.assign(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
      }
      const std::vector<float> logits = StepLogits(actor_, obs, K, h);
      int slot = 0;
      switch (choice_) {
        case Choice::kGreedy:
          slot = Argmax(logits, obs.count);
          break;
        case Choice::kSample:
          slot = Sample(logits, obs.count, rng_);
          break;
        case Choice::kUtility:
          slot = obs.utility_choice;
          break;
        case Choice::kVoronoi:
          slot = obs.voronoi_choice;
          break;
      }
      decision.target = obs.goals[static_cast<size_t>(slot)];
      decision.no_target = NoTargetReason::kNone;
      if (search) {
        std::vector<int> order(static_cast<size_t>(obs.count));
        for (int k = 0; k < obs.count; ++k) order[static_cast<size_t>(k)] = k;
        std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
          return logits[static_cast<size_t>(a)] > logits[static_cast<size_t>(b)];
        });
        std::vector<Point2> mine;
        for (int k = 0; k < std::min(search_, obs.count); ++k) {
          mine.push_back(obs.goals[static_cast<size_t>(order[static_cast<size_t>(k)])]);
        }
        proposals.resize(decisions.size());
        proposals.push_back(std::move(mine));
      }
      round.Choose(r, *decision.target);
      decisions.push_back(decision);
      if (record_) {
        StepRecord step;
        step.features = obs.features;
        step.robot = obs.robot_features;
        step.prior = obs.prior;
        step.privileged = obs.privileged;
        step.hidden = std::move(h_before);
        step.count = obs.count;
        step.action = slot;
        step.teacher_action =
            choice_ == Choice::kUtility || choice_ == Choice::kVoronoi ? slot : -1;
        step.coverage = coverage;
        step.time_s = context.time_s;
        sequences_[id].steps.push_back(std::move(step));
      }
    }
    if (search && !decisions.empty()) {
      proposals.resize(decisions.size());
      model_ = ModelOf(context.map, search_params_.wall_threshold, walls_);
      const std::vector<DecisionRecord> planned =
          joint_.Plan(model_, /*same_model=*/false, context, deadline, proposals);
      for (DecisionRecord& d : decisions) {
        for (const DecisionRecord& p : planned) {
          if (p.robot == d.robot && p.target && d.target) d.target = p.target;
        }
      }
    }
    return decisions;
  }

  std::map<RobotId, Sequence>& sequences() { return sequences_; }

  // The GRU state and the known share at the last decision, per robot.
  std::string SaveState() const override { return learned::EncodeMemory(hidden_, last_known_); }
  void RestoreState(std::string_view state) override {
    learned::DecodeMemory(state, config_.hidden, hidden_, last_known_);
  }

 private:
  learned::PointerActor actor_;
  PointerConfig config_;
  Choice choice_;
  std::mt19937_64 rng_;
  const PrivilegedView* privileged_;
  bool record_;
  std::map<RobotId, Tensor> hidden_;
  std::map<RobotId, double> last_known_;
  std::map<RobotId, Sequence> sequences_;
  int search_ = 0;  // proposals per robot for the joint search (SetSearch); 0: none
  JointPlannerParams search_params_;
  JointPlanner joint_;
  OccupancyGrid model_;
  std::shared_ptr<const WallPredictor> walls_;  // the search's, with wall_threshold > 0
};

class RecordedEpisode final : public PointerEpisode {
 public:
  RecordedEpisode(std::unique_ptr<PointerStrategy> strategy, PointerActing acting)
      : strategy_(std::move(strategy)), acting_(acting) {}
  Strategy& strategy() override { return *strategy_; }
  PointerActing acting() const override { return acting_; }
  PointerStrategy& pointer() { return *strategy_; }

 private:
  std::unique_ptr<PointerStrategy> strategy_;
  PointerActing acting_;
};

learned::PointerActor CopyOf(const learned::PointerActor& actor, const PointerConfig& config) {
  learned::PointerActor copy = MakePointerActor(config);
  learned::HardCopy(*actor.ptr(), *copy);
  return copy;
}

// A padded batch of windows of robot sequences, time-major. Each window starts at a random
// decision of its sequence with the GRU state the actor had there, and holds up to
// "window" decisions that train plus the next one, which only gives the bootstrap value. Slots
// are padded to the largest candidate count in the batch, not to K (the networks take any).
struct PointerBatch {
  Tensor x, robot, mask, prior, critic_x, h0, action, teacher, has_teacher, reward, valid, done;
};

PointerBatch MakePointerBatch(const std::vector<const Sequence*>& seqs, int64_t K_max,
                              int64_t hidden, int64_t window, std::mt19937_64& rng) {
  const int64_t B = static_cast<int64_t>(seqs.size());
  std::vector<int64_t> first(B), length(B);
  int64_t T = 0, K = 1;
  for (int64_t b = 0; b < B; ++b) {
    const int64_t n = static_cast<int64_t>(seqs[b]->steps.size());
    std::uniform_int_distribution<int64_t> start(0, std::max<int64_t>(0, n - window));
    first[b] = start(rng);
    length[b] = std::min(n - first[b], window + 1);
    T = std::max(T, length[b]);
    for (int64_t t = 0; t < length[b]; ++t) {
      K = std::max<int64_t>(K, seqs[b]->steps[first[b] + t].count);
    }
  }
  K = std::min(K, K_max);
  std::vector<float> x(T * B * K * F, 0.0f), robot(T * B * G, 0.0f), mask(T * B * K, 0.0f),
      prior(T * B * K, 0.0f), priv(T * B * K, 0.0f), h0(B * hidden, 0.0f), reward(T * B, 0.0f),
      valid(T * B, 0.0f), done(T * B, 0.0f), has_teacher(T * B, 0.0f);
  std::vector<int64_t> action(T * B, 0), teacher(T * B, 0);
  for (int64_t b = 0; b < B; ++b) {
    const Sequence& s = *seqs[b];
    const int64_t n = static_cast<int64_t>(s.steps.size());
    const std::vector<float>& h = s.steps[first[b]].hidden;
    if (static_cast<int64_t>(h.size()) == hidden)
      std::copy(h.begin(), h.end(), h0.begin() + b * hidden);
    for (int64_t t = 0; t < length[b]; ++t) {
      const int64_t i = first[b] + t;
      const StepRecord& st = s.steps[i];
      const int64_t tb = t * B + b;
      for (int64_t k = 0; k < std::min<int64_t>(st.count, K); ++k) {
        std::copy(st.features.begin() + k * F, st.features.begin() + (k + 1) * F,
                  x.begin() + (tb * K + k) * F);
        prior[tb * K + k] = st.prior[k];
        priv[tb * K + k] = st.privileged[k];
        mask[tb * K + k] = 1.0f;
      }
      std::copy(st.robot.begin(), st.robot.end(), robot.begin() + tb * G);
      action[tb] = st.action;
      if (st.teacher_action >= 0) {
        teacher[tb] = st.teacher_action;
        has_teacher[tb] = 1.0f;
      }
      reward[tb] = s.rewards[i];
      // The extra decision past the window only bootstraps (unless the window holds it all).
      valid[tb] = t < window ? 1.0f : 0.0f;
      if (i == n - 1) done[tb] = 1.0f;
    }
  }
  auto f = [](std::vector<float>& v, at::IntArrayRef shape) {
    return torch::from_blob(v.data(), shape).clone();
  };
  auto l = [](std::vector<int64_t>& v, at::IntArrayRef shape) {
    return torch::from_blob(v.data(), shape, torch::kLong).clone();
  };
  PointerBatch batch;
  batch.x = f(x, {T, B, K, F});
  batch.robot = f(robot, {T, B, G});
  batch.mask = f(mask, {T, B, K});
  batch.prior = f(prior, {T, B, K});
  batch.critic_x = torch::cat({batch.x, f(priv, {T, B, K}).unsqueeze(3)}, 3);
  batch.h0 = f(h0, {1, B, hidden});
  batch.action = l(action, {T, B});
  batch.teacher = l(teacher, {T, B});
  batch.has_teacher = f(has_teacher, {T, B});
  batch.reward = f(reward, {T, B});
  batch.valid = f(valid, {T, B});
  batch.done = f(done, {T, B});
  return batch;
}

Tensor MaskedMean(const Tensor& x, const Tensor& mask) {
  return (x * mask).sum() / mask.sum().clamp_min(1.0);
}

}  // namespace

std::string PointerConfigToJson(const PointerConfig& c) {
  nlohmann::json j = {
      {"algo", "vrptr"},
      {"max_candidates", c.max_candidates},
      {"hidden", c.hidden},
      {"prior_weight", c.prior_weight},
      {"learned_starts_at_zero", c.learned_starts_at_zero},
      {"gamma", c.gamma},
      {"actor_lr", c.actor_lr},
      {"critic_lr", c.critic_lr},
      {"batch_sequences", c.batch_sequences},
      {"policy_delay", c.policy_delay},
      {"tau", c.tau},
      {"entropy", c.entropy},
      {"bc_weight", c.bc_weight},
      {"replay_episodes", c.replay_episodes},
      {"teacher_episodes", c.teacher_episodes},
      {"warmup_episodes", c.warmup_episodes},
      {"updates_per_episode", c.updates_per_episode},
      {"window", c.window},
      {"w_coverage", c.w_coverage},
      {"round_cost", c.round_cost},
      {"second_cost", c.second_cost},
      {"completion_bonus", c.completion_bonus},
      {"target_coverage", c.target_coverage},
      {"seed", c.seed},
  };
  return j.dump();
}

PointerConfig PointerConfigFromJson(const std::string& text) {
  PointerConfig c;
  try {
    const nlohmann::json j = nlohmann::json::parse(text);
    if (j.value("algo", std::string()) != "vrptr") {
      throw std::runtime_error("not a vrptr configuration");
    }
#define VOREX_READ(field) c.field = j.value(#field, c.field)
    VOREX_READ(max_candidates);
    VOREX_READ(hidden);
    VOREX_READ(prior_weight);
    VOREX_READ(learned_starts_at_zero);
    VOREX_READ(gamma);
    VOREX_READ(actor_lr);
    VOREX_READ(critic_lr);
    VOREX_READ(batch_sequences);
    VOREX_READ(policy_delay);
    VOREX_READ(tau);
    VOREX_READ(entropy);
    VOREX_READ(bc_weight);
    VOREX_READ(replay_episodes);
    VOREX_READ(teacher_episodes);
    VOREX_READ(warmup_episodes);
    VOREX_READ(updates_per_episode);
    VOREX_READ(window);
    VOREX_READ(w_coverage);
    VOREX_READ(round_cost);
    VOREX_READ(second_cost);
    VOREX_READ(completion_bonus);
    VOREX_READ(target_coverage);
    VOREX_READ(seed);
#undef VOREX_READ
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(std::string("malformed vrptr configuration: ") + e.what());
  }
  if (c.max_candidates < 1 || c.hidden < 1) {
    throw std::runtime_error("vrptr configuration: max_candidates and hidden must be positive");
  }
  return c;
}

struct PointerTrainer::Impl {
  PointerConfig config;
  learned::PointerActor actor{nullptr};
  learned::PointerCritic critic1{nullptr}, critic2{nullptr}, target1{nullptr}, target2{nullptr};
  std::unique_ptr<torch::optim::Adam> actor_opt, critic_opt;
  std::vector<Sequence> replay;  // ring of sequences
  size_t replay_next = 0;
  int episodes = 0;
  int64_t updates = 0;
  std::mt19937_64 rng;

  explicit Impl(const PointerConfig& c) : config(c), rng(c.seed * 7919 + 17) {
    torch::manual_seed(c.seed);
    actor = MakePointerActor(c);
    critic1 = MakePointerCritic(c);
    critic2 = MakePointerCritic(c);
    target1 = MakePointerCritic(c);
    target2 = MakePointerCritic(c);
    learned::HardCopy(*critic1, *target1);
    learned::HardCopy(*critic2, *target2);
    std::vector<Tensor> actor_params;
    for (const Tensor& p : actor->parameters()) {
      if (p.requires_grad()) actor_params.push_back(p);
    }
    actor_opt =
        std::make_unique<torch::optim::Adam>(actor_params, torch::optim::AdamOptions(c.actor_lr));
    std::vector<Tensor> critic_params = critic1->parameters();
    for (const Tensor& p : critic2->parameters()) critic_params.push_back(p);
    critic_opt =
        std::make_unique<torch::optim::Adam>(critic_params, torch::optim::AdamOptions(c.critic_lr));
  }

  size_t Capacity() const { return static_cast<size_t>(std::max(1, config.replay_episodes) * 2); }

  void Store(Sequence s) {
    if (replay.size() < Capacity()) {
      replay.push_back(std::move(s));
    } else {
      replay[replay_next] = std::move(s);
      replay_next = (replay_next + 1) % Capacity();
    }
  }

  // One critic update and, every policy_delay, one actor update; returns the losses.
  std::pair<double, double> Update() {
    const int64_t K = config.max_candidates;
    std::vector<const Sequence*> seqs;
    std::uniform_int_distribution<size_t> pick(0, replay.size() - 1);
    for (int b = 0; b < config.batch_sequences; ++b) seqs.push_back(&replay[pick(rng)]);
    const PointerBatch batch = MakePointerBatch(seqs, K, config.hidden, config.window, rng);
    const int64_t T = batch.x.size(0), B = batch.x.size(1);
    actor->train();
    auto [logits, hT] = actor->forward(batch.x, batch.robot, batch.mask, batch.prior, batch.h0);
    const Tensor log_p = torch::log_softmax(logits, 2);
    const Tensor p = log_p.exp();
    const double alpha = config.entropy;
    Tensor y;
    {
      torch::NoGradGuard no_grad;
      const Tensor q_min = torch::min(target1->forward(batch.critic_x, batch.robot, batch.mask),
                                      target2->forward(batch.critic_x, batch.robot, batch.mask));
      const Tensor v = (p.detach() * (q_min - alpha * log_p.detach())).sum(2);  // [T, B]
      const Tensor v_next = torch::cat({v.slice(0, 1, T), torch::zeros({1, B})}, 0);
      y = batch.reward + config.gamma * (1.0 - batch.done) * v_next;
    }
    const Tensor a = batch.action.unsqueeze(2);
    const Tensor q1 =
        critic1->forward(batch.critic_x, batch.robot, batch.mask).gather(2, a).squeeze(2);
    const Tensor q2 =
        critic2->forward(batch.critic_x, batch.robot, batch.mask).gather(2, a).squeeze(2);
    const Tensor critic_loss =
        MaskedMean((q1 - y).pow(2), batch.valid) + MaskedMean((q2 - y).pow(2), batch.valid);
    critic_opt->zero_grad();
    critic_loss.backward();
    torch::nn::utils::clip_grad_norm_(critic_opt->param_groups()[0].params(), 10.0);
    critic_opt->step();
    ++updates;

    double actor_loss_value = 0.0;
    if (updates % std::max(1, config.policy_delay) == 0) {
      Tensor q_min;
      {
        torch::NoGradGuard no_grad;
        q_min = torch::min(critic1->forward(batch.critic_x, batch.robot, batch.mask),
                           critic2->forward(batch.critic_x, batch.robot, batch.mask));
      }
      const Tensor soft = (p * (alpha * log_p - q_min)).sum(2);  // [T, B]
      const Tensor ce = -log_p.gather(2, batch.teacher.unsqueeze(2)).squeeze(2);
      const Tensor actor_loss = MaskedMean(soft, batch.valid) +
                                config.bc_weight * MaskedMean(ce, batch.valid * batch.has_teacher);
      actor_opt->zero_grad();
      actor_loss.backward();
      torch::nn::utils::clip_grad_norm_(actor_opt->param_groups()[0].params(), 10.0);
      actor_opt->step();
      actor_loss_value = actor_loss.item<double>();
      learned::SoftUpdate(*critic1, *target1, config.tau);
      learned::SoftUpdate(*critic2, *target2, config.tau);
    }
    return {critic_loss.item<double>(), actor_loss_value};
  }

  torch::serialize::OutputArchive Archive(bool actor_only) const {
    torch::serialize::OutputArchive archive;
    archive.write("format", c10::IValue(std::string(kPointerFormat)));
    archive.write("config", c10::IValue(PointerConfigToJson(config)));
    archive.write("episode", c10::IValue(static_cast<int64_t>(episodes)));
    archive.write("full", c10::IValue(static_cast<int64_t>(actor_only ? 0 : 1)));
    auto module = [&](const char* name, const torch::nn::Module& m) {
      torch::serialize::OutputArchive sub;
      m.save(sub);
      archive.write(name, sub);
    };
    module("actor", *actor);
    if (!actor_only) {
      module("critic1", *critic1);
      module("critic2", *critic2);
      module("target1", *target1);
      module("target2", *target2);
      archive.write("updates", c10::IValue(updates));
      torch::serialize::OutputArchive actor_state, critic_state;
      actor_opt->save(actor_state);
      critic_opt->save(critic_state);
      archive.write("actor_opt", actor_state);
      archive.write("critic_opt", critic_state);
      std::ostringstream rng_state;
      rng_state << rng;
      archive.write("rng", c10::IValue(rng_state.str()));
    }
    return archive;
  }
};

namespace {

// Reads a vrptr checkpoint: its config and the archive positioned for its modules.
std::pair<PointerConfig, torch::serialize::InputArchive> OpenPointerCheckpoint(
    const std::string& path) {
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(path);
  } catch (const std::exception&) {
    throw std::runtime_error("policy checkpoint " + path + " is missing or not a checkpoint");
  }
  c10::IValue format;
  if (!archive.try_read("format", format) || !format.isString() ||
      format.toStringRef() != kPointerFormat) {
    throw std::runtime_error("policy checkpoint " + path + " is not a vrptr checkpoint");
  }
  PointerConfig config = PointerConfigFromJson(learned::ReadString(archive, "config", path));
  return {config, std::move(archive)};
}

void ReadModule(torch::serialize::InputArchive& archive, const char* name, torch::nn::Module& m,
                const std::string& path) {
  torch::serialize::InputArchive sub;
  try {
    archive.read(name, sub);
    m.load(sub);
  } catch (const std::exception&) {
    throw std::runtime_error("policy checkpoint " + path + " has no valid \"" + name + "\"");
  }
}

}  // namespace

PointerTrainer::PointerTrainer(const PointerConfig& config)
    : impl_(std::make_unique<Impl>(config)) {}

PointerTrainer::~PointerTrainer() = default;

std::unique_ptr<PointerTrainer> PointerTrainer::Load(const std::string& path) {
  auto [config, archive] = OpenPointerCheckpoint(path);
  if (learned::ReadInt(archive, "full", path) != 1) {
    throw std::runtime_error("policy checkpoint " + path +
                             " holds an actor only; training resumes from a full checkpoint");
  }
  auto trainer = std::make_unique<PointerTrainer>(config);
  Impl& impl = *trainer->impl_;
  ReadModule(archive, "actor", *impl.actor, path);
  ReadModule(archive, "critic1", *impl.critic1, path);
  ReadModule(archive, "critic2", *impl.critic2, path);
  ReadModule(archive, "target1", *impl.target1, path);
  ReadModule(archive, "target2", *impl.target2, path);
  impl.episodes = static_cast<int>(learned::ReadInt(archive, "episode", path));
  impl.updates = learned::ReadInt(archive, "updates", path);
  try {
    torch::serialize::InputArchive actor_state, critic_state;
    archive.read("actor_opt", actor_state);
    archive.read("critic_opt", critic_state);
    impl.actor_opt->load(actor_state);
    impl.critic_opt->load(critic_state);
  } catch (const std::exception&) {
    throw std::runtime_error("policy checkpoint " + path + " has no valid optimiser state");
  }
  std::istringstream rng_state(learned::ReadString(archive, "rng", path));
  rng_state >> impl.rng;
  return trainer;
}

const PointerConfig& PointerTrainer::config() const { return impl_->config; }
int PointerTrainer::episodes() const { return impl_->episodes; }
int64_t PointerTrainer::gradient_updates() const { return impl_->updates; }

PointerActing PointerTrainer::ActingFor(int episode) const {
  if (episode >= impl_->config.teacher_episodes) return PointerActing::kPolicy;
  return (episode / 4) % 2 == 0 ? PointerActing::kUtilityTeacher : PointerActing::kVoronoiTeacher;
}

std::unique_ptr<PointerEpisode> PointerTrainer::BeginEpisode(uint64_t seed, PointerActing acting,
                                                             const PrivilegedView* privileged) {
  if (privileged == nullptr) throw std::invalid_argument("BeginEpisode: no PrivilegedView");
  const Choice choice = acting == PointerActing::kPolicy           ? Choice::kSample
                        : acting == PointerActing::kUtilityTeacher ? Choice::kUtility
                                                                   : Choice::kVoronoi;
  auto strategy = std::make_unique<PointerStrategy>(CopyOf(impl_->actor, impl_->config),
                                                    impl_->config, choice, seed, privileged, true);
  return std::make_unique<RecordedEpisode>(std::move(strategy), acting);
}

PointerStats PointerTrainer::EndEpisode(std::unique_ptr<PointerEpisode> episode,
                                        double final_coverage, double final_time_s, bool success) {
  auto* recorded = dynamic_cast<RecordedEpisode*>(episode.get());
  if (recorded == nullptr) throw std::invalid_argument("EndEpisode: not this trainer's episode");
  const PointerConfig& c = impl_->config;
  PointerStats stats;
  double total = 0.0;
  int robots = 0;
  for (auto& [id, seq] : recorded->pointer().sequences()) {
    const size_t n = seq.steps.size();
    if (n == 0) continue;
    seq.rewards.assign(n, 0.0f);
    double ret = 0.0;
    for (size_t t = 0; t < n; ++t) {
      const double next_coverage = t + 1 < n ? seq.steps[t + 1].coverage : final_coverage;
      const double next_time = t + 1 < n ? seq.steps[t + 1].time_s : final_time_s;
      double r = c.w_coverage * (next_coverage - seq.steps[t].coverage) - c.round_cost -
                 c.second_cost * std::max(0.0, next_time - seq.steps[t].time_s);
      if (t + 1 == n && success) r += c.completion_bonus;
      seq.rewards[t] = static_cast<float>(r);
      ret += r;
    }
    stats.decisions += static_cast<int>(n);
    total += ret;
    ++robots;
    impl_->Store(std::move(seq));
  }
  ++impl_->episodes;
  stats.episode = impl_->episodes;
  stats.reward = robots > 0 ? total / robots : 0.0;
  if (impl_->episodes >= c.warmup_episodes && !impl_->replay.empty()) {
    int actor_updates = 0;
    for (int u = 0; u < c.updates_per_episode; ++u) {
      const auto [critic_loss, actor_loss] = impl_->Update();
      stats.critic_loss += critic_loss;
      if (impl_->updates % std::max(1, c.policy_delay) == 0) {
        stats.actor_loss += actor_loss;
        ++actor_updates;
      }
      ++stats.updates;
    }
    if (stats.updates > 0) stats.critic_loss /= stats.updates;
    if (actor_updates > 0) stats.actor_loss /= actor_updates;
  }
  return stats;
}

std::unique_ptr<Strategy> PointerTrainer::MakeGreedyStrategy() const {
  return std::make_unique<PointerStrategy>(CopyOf(impl_->actor, impl_->config), impl_->config,
                                           Choice::kGreedy, 1, nullptr, false);
}

void PointerTrainer::Save(const std::string& path) const {
  try {
    impl_->Archive(false).save_to(path);
  } catch (const std::exception& e) {
    throw std::runtime_error("cannot write checkpoint " + path + ": " +
                             std::string(e.what()).substr(0, 200));
  }
}

void PointerTrainer::SaveActor(const std::string& path) const {
  try {
    impl_->Archive(true).save_to(path);
  } catch (const std::exception& e) {
    throw std::runtime_error("cannot write checkpoint " + path + ": " +
                             std::string(e.what()).substr(0, 200));
  }
}

std::vector<float> PointerTrainer::ActorParameters() const {
  std::vector<float> out;
  for (const Tensor& p : impl_->actor->parameters()) {
    const Tensor c = p.detach().contiguous().reshape({-1});
    out.insert(out.end(), c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
  }
  return out;
}

std::unique_ptr<Strategy> LoadPointerStrategy(const std::string& path, int search_proposals,
                                              std::optional<JointPlannerParams> search) {
  if (search_proposals < 0 || search_proposals > 32) {
    throw std::invalid_argument("vrptr: search must be an integer in [0, 32], got " +
                                std::to_string(search_proposals));
  }
  auto [config, archive] = OpenPointerCheckpoint(path);
  learned::PointerActor actor = MakePointerActor(config);
  ReadModule(archive, "actor", *actor, path);
  auto strategy = std::make_unique<PointerStrategy>(
      std::move(actor), config, Choice::kGreedy, 1, nullptr, false,
      search ? *search : PointerStrategy::ServedSearchParams());
  strategy->SetSearch(search_proposals);
  return strategy;
}

std::unique_ptr<Strategy> MakeUntrainedPointerStrategy(double prior_weight, uint64_t seed) {
  PointerConfig config;
  config.prior_weight = prior_weight;
  torch::manual_seed(seed);
  return std::make_unique<PointerStrategy>(MakePointerActor(config), config, Choice::kGreedy, seed,
                                           nullptr, false);
}

}  // namespace vorex
