#include <algorithm>
#include <cmath>
#include <functional>
#include <stdexcept>
#include <string>

#include "policy/cost_strategy.h"
#include "policy/joint_planner.h"
#include "policy/nearest_strategy.h"
#include "policy/rrt_strategy.h"
#include "policy/strategy.h"
#include "policy/utility_strategy.h"
#include "policy/voronoi_strategy.h"

namespace vorex {
namespace {

struct Entry {
  std::string name;
  StrategyMaker make;
  bool takes_parameters = false;
};

std::vector<Entry>& Registry() {
  static std::vector<Entry> registry = {
      {"nearest", [](const StrategyOptions&) { return std::make_unique<NearestStrategy>(); }},
      {"cost", [](const StrategyOptions&) { return std::make_unique<CostStrategy>(); }},
      {"utility", [](const StrategyOptions&) { return std::make_unique<UtilityStrategy>(); }},
      {"rrt", [](const StrategyOptions&) { return std::make_unique<RrtStrategy>(); }},
      {"voronoi", [](const StrategyOptions&) { return std::make_unique<VoronoiStrategy>(); }},
      {"joint", [](const StrategyOptions&) { return std::make_unique<JointStrategy>(); }},
  };
  return registry;
}

}  // namespace

std::vector<std::string> StrategyNames() {
  std::vector<std::string> names;
  for (const Entry& e : Registry()) names.emplace_back(e.name);
  return names;
}

namespace {

// "utility:w_gain=0.6:w_distance=0.2" and the like: the weights of utility or voronoi.
std::unique_ptr<Strategy> MakeWeighted(std::string_view spec) {
  const size_t colon = spec.find(':');
  const std::string_view base = spec.substr(0, colon);
  UtilityStrategyParams utility;
  VoronoiStrategyParams voronoi;
  std::string_view rest = spec.substr(colon + 1);
  while (!rest.empty()) {
    const size_t next = rest.find(':');
    const std::string_view item = rest.substr(0, next);
    rest = next == std::string_view::npos ? std::string_view() : rest.substr(next + 1);
    const size_t eq = item.find('=');
    const std::string key(item.substr(0, eq));
    double value = 0.0;
    try {
      size_t used = 0;
      const std::string text(eq == std::string_view::npos ? "" : item.substr(eq + 1));
      value = std::stod(text, &used);
      if (used != text.size() || !std::isfinite(value)) throw std::invalid_argument(text);
    } catch (const std::exception&) {
      throw std::invalid_argument("strategy \"" + std::string(spec) +
                                  "\": expected KEY=NUMBER, got \"" + std::string(item) + "\"");
    }
    double* target = nullptr;
    if (base == "utility") {
      if (key == "w_gain") target = &utility.w_gain;
      if (key == "w_distance") target = &utility.w_distance;
      if (key == "w_overlap") target = &utility.w_overlap;
    } else {
      if (key == "w_gain") target = &voronoi.w_gain;
      if (key == "w_distance") target = &voronoi.w_distance;
    }
    if (target == nullptr) {
      throw std::invalid_argument("strategy \"" + std::string(spec) + "\": " + std::string(base) +
                                  " has no weight \"" + key + "\"");
    }
    *target = value;
  }
  if (base == "utility") return std::make_unique<UtilityStrategy>(utility);
  return std::make_unique<VoronoiStrategy>(voronoi);
}

}  // namespace

std::unique_ptr<Strategy> MakeStrategy(std::string_view name, const StrategyOptions& options) {
  const std::string_view base = name.substr(0, name.find(':'));
  if (base.size() < name.size() && (base == "utility" || base == "voronoi")) {
    return MakeWeighted(name);
  }
  if (base.size() < name.size() && base == kJointStrategyName) {
    return std::make_unique<JointStrategy>(
        ParseJointPlannerParams(name, kJointStrategyName, JointStrategy::DefaultParams()));
  }
  for (const Entry& e : Registry()) {
    if (e.name == name) return e.make(options);
    if (base.size() < name.size() && e.name == base) {
      if (!e.takes_parameters) {
        throw std::invalid_argument("strategy \"" + std::string(base) +
                                    "\" takes no parameters: \"" + std::string(name) + "\"");
      }
      StrategyOptions with = options;
      with.parameters = std::string(name.substr(base.size() + 1));
      return e.make(with);
    }
  }
  std::string known;
  for (const Entry& e : Registry()) {
    if (!known.empty()) known += ", ";
    known += e.name;
  }
  throw std::invalid_argument("unknown strategy \"" + std::string(name) + "\"; known: " + known);
}

void RegisterStrategy(std::string name, StrategyMaker make, bool takes_parameters) {
  for (Entry& e : Registry()) {
    if (e.name == name) {
      e.make = std::move(make);
      e.takes_parameters = takes_parameters;
      return;
    }
  }
  Registry().push_back(Entry{std::move(name), std::move(make), takes_parameters});
}

}  // namespace vorex

namespace vorex {

DecisionRecord RecordFor(const RobotView& view, std::optional<Point2> target, DecisionCell cell) {
  DecisionRecord record;
  record.robot = view.id;
  record.target = target;
  record.no_target = target ? NoTargetReason::kNone : NoTargetReason::kNoFrontier;
  record.pose = view.pose;
  record.cell = std::move(cell);
  return record;
}

std::vector<DecisionRecord> CompleteOutOfTime(const DecisionContext& context,
                                              std::vector<DecisionRecord> decided) {
  std::vector<DecisionRecord> records;
  for (const RobotView& view : context.robots) {
    if (!view.needs_goal) continue;
    const auto it = std::find_if(decided.begin(), decided.end(),
                                 [&](const DecisionRecord& d) { return d.robot == view.id; });
    if (it != decided.end()) {
      records.push_back(std::move(*it));
      continue;
    }
    DecisionRecord record = NoTarget(view.id, NoTargetReason::kOutOfTime);
    record.pose = view.pose;
    record.out_of_time = true;
    records.push_back(std::move(record));
  }
  return records;
}

}  // namespace vorex
