#include "policy/learned/networks.h"

#include <dlfcn.h>

#include <cstring>
#include <filesystem>
#include <set>
#include <stdexcept>

namespace vorex::learned {

TrunkImpl::TrunkImpl(int64_t in, int64_t hidden, int64_t out, bool gru)
    : recurrent_(gru), hidden_(hidden) {
  fc1_ = register_module("fc1", torch::nn::Linear(in, hidden));
  if (gru) {
    gru_ = register_module("gru", torch::nn::GRU(torch::nn::GRUOptions(hidden, hidden)));
  } else {
    mid_ = register_module("mid", torch::nn::Linear(hidden, hidden));
  }
  fc2_ = register_module("fc2", torch::nn::Linear(hidden, hidden));
  out_ = register_module("out", torch::nn::Linear(hidden, out));
}

std::tuple<torch::Tensor, torch::Tensor> TrunkImpl::forward(const torch::Tensor& x,
                                                            const torch::Tensor& h0) {
  torch::Tensor y = torch::relu(fc1_->forward(x));
  torch::Tensor h = h0;
  if (recurrent_) {
    if (!h.defined()) h = torch::zeros({1, x.size(1), hidden_}, x.options());
    std::tie(y, h) = gru_->forward(y, h);
  } else {
    y = torch::relu(mid_->forward(y));
  }
  y = torch::relu(fc2_->forward(y));
  return {out_->forward(y), h};
}

ActorImpl::ActorImpl(int64_t obs_size, int64_t hidden, bool gru, double initial_log_std) {
  trunk = register_module("trunk", Trunk(obs_size, hidden, 2, gru));
  log_std = register_parameter("log_std", torch::full({2}, initial_log_std));
}

std::tuple<torch::Tensor, torch::Tensor> ActorImpl::forward(const torch::Tensor& obs,
                                                            const torch::Tensor& h0) {
  auto [y, h] = trunk->forward(obs, h0);
  return {torch::tanh(y), h};
}

Trunk MakeCritic(int64_t joint_size, int64_t hidden, bool gru) {
  return Trunk(joint_size, hidden, 1, gru);
}

int64_t ObsSize(const LearnerConfig& config) { return ObservationSize(config.observation); }

Actor MakeActor(const LearnerConfig& config) {
  return Actor(ObsSize(config), config.hidden, UsesGru(config.algo), config.initial_log_std);
}

void HardCopy(torch::nn::Module& from, torch::nn::Module& to) {
  torch::NoGradGuard no_grad;
  auto source = from.parameters();
  auto target = to.parameters();
  for (size_t i = 0; i < source.size(); ++i) target[i].copy_(source[i]);
}

void SoftUpdate(torch::nn::Module& from, torch::nn::Module& to, double tau) {
  torch::NoGradGuard no_grad;
  auto source = from.parameters();
  auto target = to.parameters();
  for (size_t i = 0; i < source.size(); ++i) {
    target[i].mul_(1.0 - tau).add_(source[i], tau);
  }
}

torch::serialize::InputArchive OpenCheckpoint(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) {
    throw std::runtime_error("policy checkpoint " + path + " does not exist");
  }
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(path);
  } catch (const std::exception& e) {
    throw std::runtime_error("policy checkpoint " + path + " does not load (corrupt?)");
  }
  if (ReadString(archive, "format", path) != kFormat) {
    throw std::runtime_error("policy checkpoint " + path + " is not a vorex checkpoint");
  }
  return archive;
}

std::string ReadString(torch::serialize::InputArchive& archive, const std::string& key,
                       const std::string& path) {
  c10::IValue value;
  if (!archive.try_read(key, value) || !value.isString()) {
    throw std::runtime_error("policy checkpoint " + path + " has no \"" + key + "\"");
  }
  return value.toStringRef();
}

int64_t ReadInt(torch::serialize::InputArchive& archive, const std::string& key,
                const std::string& path) {
  c10::IValue value;
  if (!archive.try_read(key, value) || !value.isInt()) {
    throw std::runtime_error("policy checkpoint " + path + " has no \"" + key + "\"");
  }
  return value.toInt();
}

LoadedActor LoadActor(const std::string& path) {
  torch::serialize::InputArchive archive = OpenCheckpoint(path);
  LoadedActor loaded;
  loaded.config = ConfigFromJson(ReadString(archive, "config", path));
  loaded.episode = ReadInt(archive, "episode", path);
  loaded.actor = MakeActor(loaded.config);
  try {
    torch::serialize::InputArchive actor;
    if (!archive.try_read("actor", actor)) throw std::runtime_error("no actor");
    loaded.actor->load(actor);
  } catch (const std::exception& e) {
    throw std::runtime_error("policy checkpoint " + path + ": the actor does not load (" +
                             std::string(e.what()).substr(0, 200) + ")");
  }
  loaded.actor->eval();
  return loaded;
}

void ApplyThreads(int threads) {
  static bool interop_set = false;
  if (!interop_set) {
    interop_set = true;
    try {
      at::set_num_interop_threads(1);
    } catch (const std::exception&) {
      // Already fixed by earlier torch work in this process; intra-op threads still apply.
    }
  }
  at::set_num_threads(std::max(1, threads));
  // Torch sets OpenMP's and MKL's threads, not OpenBLAS's, whose own pool (as many threads as
  // cores, busy-waiting) then runs every matrix product beside the caller's threads: with two
  // rollout threads and the update thread on two cores that cost a quarter of the training's
  // wall time in spinning. The symbol is looked up at run time so that another BLAS behind
  // libblas.so.3 also works (it is then simply absent).
  using SetBlasThreads = void (*)(int);
  if (auto set =
          reinterpret_cast<SetBlasThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"))) {
    set(std::max(1, threads));
  }
}

}  // namespace vorex::learned

#include "policy/learned/decision_step.h"

namespace vorex::learned {

std::vector<std::array<float, 2>> ActorRunner::Step(Actor& actor, const RoundObservation& round) {
  const int64_t n = static_cast<int64_t>(round.robots.size());
  std::vector<std::array<float, 2>> actions;
  if (n == 0) return actions;
  const int64_t d = static_cast<int64_t>(round.obs[0].size());
  torch::Tensor obs = torch::empty({1, n, d});
  std::vector<torch::Tensor> h;
  const int64_t hidden = actor->trunk->hidden();
  for (int64_t k = 0; k < n; ++k) {
    obs[0][k].copy_(torch::from_blob(const_cast<float*>(round.obs[k].data()), {d}));
    auto it = hidden_.find(round.robots[k]);
    h.push_back(it == hidden_.end() ? torch::zeros({1, 1, hidden}) : it->second);
  }
  torch::NoGradGuard no_grad;
  auto [mean, h_out] = actor->forward(obs, torch::cat(h, 1));
  const torch::Tensor m = mean.contiguous();
  const float* p = m.data_ptr<float>();
  for (int64_t k = 0; k < n; ++k) {
    actions.push_back({p[2 * k], p[2 * k + 1]});
    hidden_[round.robots[k]] = h_out.slice(1, k, k + 1).clone();
  }
  return actions;
}

namespace {

constexpr std::string_view kMemoryMagic = "VXM1";

template <typename T>
void Put(std::string& out, T value) {
  out.append(reinterpret_cast<const char*>(&value), sizeof value);
}

template <typename T>
T Get(std::string_view& in) {
  if (in.size() < sizeof(T)) throw std::invalid_argument("strategy memory: truncated");
  T value;
  std::memcpy(&value, in.data(), sizeof value);
  in.remove_prefix(sizeof value);
  return value;
}

}  // namespace

std::string EncodeMemory(const std::map<RobotId, torch::Tensor>& hidden,
                         const std::map<RobotId, double>& scalars) {
  std::set<RobotId> robots;
  for (const auto& [id, h] : hidden) robots.insert(id);
  for (const auto& [id, v] : scalars) robots.insert(id);
  std::string out(kMemoryMagic);
  Put<uint32_t>(out, static_cast<uint32_t>(robots.size()));
  for (const RobotId id : robots) {
    Put<int32_t>(out, static_cast<int32_t>(id.value));
    const auto s = scalars.find(id);
    Put<uint8_t>(out, s != scalars.end());
    Put<double>(out, s != scalars.end() ? s->second : 0.0);
    const auto h = hidden.find(id);
    if (h == hidden.end() || !h->second.defined()) {
      Put<uint32_t>(out, 0);
      continue;
    }
    const torch::Tensor c = h->second.to(torch::kFloat).contiguous().reshape({-1});
    Put<uint32_t>(out, static_cast<uint32_t>(c.numel()));
    out.append(reinterpret_cast<const char*>(c.data_ptr<float>()),
               static_cast<size_t>(c.numel()) * sizeof(float));
  }
  return out;
}

void DecodeMemory(std::string_view bytes, int64_t hidden, std::map<RobotId, torch::Tensor>& states,
                  std::map<RobotId, double>& scalars) {
  if (bytes.substr(0, kMemoryMagic.size()) != kMemoryMagic) {
    throw std::invalid_argument("strategy memory: not a learned strategy's memory");
  }
  bytes.remove_prefix(kMemoryMagic.size());
  std::map<RobotId, torch::Tensor> h_out;
  std::map<RobotId, double> s_out;
  const uint32_t count = Get<uint32_t>(bytes);
  for (uint32_t k = 0; k < count; ++k) {
    const RobotId id(Get<int32_t>(bytes));
    const bool has_scalar = Get<uint8_t>(bytes) != 0;
    const double scalar = Get<double>(bytes);
    if (has_scalar) s_out[id] = scalar;
    const uint32_t n = Get<uint32_t>(bytes);
    if (n == 0) continue;
    if (static_cast<int64_t>(n) != hidden || bytes.size() < n * sizeof(float)) {
      throw std::invalid_argument("strategy memory: a hidden state of " + std::to_string(n) +
                                  " values, the network has " + std::to_string(hidden));
    }
    torch::Tensor t = torch::empty({1, 1, hidden});
    std::memcpy(t.data_ptr<float>(), bytes.data(), n * sizeof(float));
    bytes.remove_prefix(n * sizeof(float));
    h_out[id] = t;
  }
  if (!bytes.empty()) throw std::invalid_argument("strategy memory: trailing bytes");
  states = std::move(h_out);
  scalars = std::move(s_out);
}

}  // namespace vorex::learned
