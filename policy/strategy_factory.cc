#include <functional>
#include <stdexcept>
#include <string>

#include "policy/cost_strategy.h"
#include "policy/nearest_strategy.h"
#include "policy/rrt_strategy.h"
#include "policy/strategy.h"
#include "policy/utility_strategy.h"
#include "policy/voronoi_strategy.h"

namespace vorex {
namespace {

struct Entry {
  std::string_view name;
  std::function<std::unique_ptr<Strategy>()> make;
};

const std::vector<Entry>& Registry() {
  static const std::vector<Entry> registry = {
      {"nearest", [] { return std::make_unique<NearestStrategy>(); }},
      {"cost", [] { return std::make_unique<CostStrategy>(); }},
      {"utility", [] { return std::make_unique<UtilityStrategy>(); }},
      {"rrt", [] { return std::make_unique<RrtStrategy>(); }},
      {"voronoi", [] { return std::make_unique<VoronoiStrategy>(); }},
  };
  return registry;
}

}  // namespace

std::vector<std::string> StrategyNames() {
  std::vector<std::string> names;
  for (const Entry& e : Registry()) names.emplace_back(e.name);
  return names;
}

std::unique_ptr<Strategy> MakeStrategy(std::string_view name) {
  for (const Entry& e : Registry()) {
    if (e.name == name) return e.make();
  }
  std::string known;
  for (const Entry& e : Registry()) {
    if (!known.empty()) known += ", ";
    known += e.name;
  }
  throw std::invalid_argument("unknown strategy \"" + std::string(name) + "\"; known: " + known);
}

}  // namespace vorex
