#include "policy/learned/learned_config.h"

#include <nlohmann/json.hpp>
#include <stdexcept>

namespace vorex {

std::string_view AlgoName(Algo algo) {
  switch (algo) {
    case Algo::kVrMatd3:
      return "vrmatd3";
    case Algo::kRMatd3:
      return "rmatd3";
    case Algo::kMatd3:
      return "matd3";
    case Algo::kMappo:
      return "mappo";
  }
  return "vrmatd3";
}

std::optional<Algo> ParseAlgo(std::string_view name) {
  for (Algo a : {Algo::kVrMatd3, Algo::kRMatd3, Algo::kMatd3, Algo::kMappo}) {
    if (AlgoName(a) == name) return a;
  }
  return std::nullopt;
}

bool UsesVoronoi(Algo algo) { return algo == Algo::kVrMatd3; }
bool UsesGru(Algo algo) { return algo != Algo::kMatd3; }

// clang-format off
#define VOREX_CONFIG_FIELDS(X)                                                                \
  X(robots) X(hidden) X(max_steps) X(gamma) X(actor_lr) X(critic_lr) X(batch) X(noise_std)   \
  X(target_noise_std) X(target_noise_clip) X(policy_delay) X(tau) X(replay_episodes)          \
  X(warmup_episodes) X(updates_per_episode) X(ppo_rollout_episodes) X(ppo_epochs) X(ppo_clip) \
  X(gae_lambda) X(entropy_coef) X(initial_log_std) X(seed)
// clang-format on

std::string ConfigToJson(const LearnerConfig& c) {
  nlohmann::json j;
  j["algo"] = std::string(AlgoName(c.algo));
#define X(f) j[#f] = c.f;
  VOREX_CONFIG_FIELDS(X)
#undef X
  j["observation"] = {{"lidar_samples", c.observation.lidar_samples},
                      {"max_other_robots", c.observation.max_other_robots},
                      {"range_max", c.observation.range_max},
                      {"robot_distance_scale", c.observation.robot_distance_scale}};
  j["action"] = {{"d_min", c.action.d_min},
                 {"d_max", c.action.d_max},
                 {"discontinuity", c.action.discontinuity},
                 {"reach_search_radius", c.action.reach_search_radius}};
  const RewardConfig& r = c.reward;
  j["reward"] = {{"k0", r.k0},           {"dk0", r.dk0},
                 {"c0", r.c0},           {"k_switch_coverage", r.k_switch_coverage},
                 {"d1", r.d1},           {"p1", r.p1},
                 {"d2", r.d2},           {"p2", r.p2},
                 {"rc_base", r.rc_base}, {"c_target", r.c_target},
                 {"r0", r.r0},           {"max_proximity_count", r.max_proximity_count}};
  return j.dump();
}

namespace {
template <typename T>
void Get(const nlohmann::json& j, const char* key, T& value) {
  if (j.contains(key)) value = j.at(key).get<T>();
}
}  // namespace

LearnerConfig ConfigFromJson(const std::string& text) {
  LearnerConfig c;
  try {
    const nlohmann::json j = nlohmann::json::parse(text);
    std::string algo = "vrmatd3";
    Get(j, "algo", algo);
    const std::optional<Algo> parsed = ParseAlgo(algo);
    if (!parsed) throw std::runtime_error("unknown algorithm \"" + algo + "\"");
    c.algo = *parsed;
#define X(f) Get(j, #f, c.f);
    VOREX_CONFIG_FIELDS(X)
#undef X
    if (j.contains("observation")) {
      const auto& o = j["observation"];
      Get(o, "lidar_samples", c.observation.lidar_samples);
      Get(o, "max_other_robots", c.observation.max_other_robots);
      Get(o, "range_max", c.observation.range_max);
      Get(o, "robot_distance_scale", c.observation.robot_distance_scale);
    }
    if (j.contains("action")) {
      const auto& a = j["action"];
      Get(a, "d_min", c.action.d_min);
      Get(a, "d_max", c.action.d_max);
      Get(a, "discontinuity", c.action.discontinuity);
      Get(a, "reach_search_radius", c.action.reach_search_radius);
    }
    if (j.contains("reward")) {
      const auto& r = j["reward"];
      Get(r, "k0", c.reward.k0);
      Get(r, "dk0", c.reward.dk0);
      Get(r, "c0", c.reward.c0);
      Get(r, "k_switch_coverage", c.reward.k_switch_coverage);
      Get(r, "d1", c.reward.d1);
      Get(r, "p1", c.reward.p1);
      Get(r, "d2", c.reward.d2);
      Get(r, "p2", c.reward.p2);
      Get(r, "rc_base", c.reward.rc_base);
      Get(r, "c_target", c.reward.c_target);
      Get(r, "r0", c.reward.r0);
      Get(r, "max_proximity_count", c.reward.max_proximity_count);
    }
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(std::string("bad learner config: ") + e.what());
  }
  return c;
}

}  // namespace vorex
