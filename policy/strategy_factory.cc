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
  std::string name;
  StrategyMaker make;
};

std::vector<Entry>& Registry() {
  static std::vector<Entry> registry = {
      {"nearest", [](const StrategyOptions&) { return std::make_unique<NearestStrategy>(); }},
      {"cost", [](const StrategyOptions&) { return std::make_unique<CostStrategy>(); }},
      {"utility", [](const StrategyOptions&) { return std::make_unique<UtilityStrategy>(); }},
      {"rrt", [](const StrategyOptions&) { return std::make_unique<RrtStrategy>(); }},
      {"voronoi", [](const StrategyOptions&) { return std::make_unique<VoronoiStrategy>(); }},
  };
  return registry;
}

}  // namespace

std::vector<std::string> StrategyNames() {
  std::vector<std::string> names;
  for (const Entry& e : Registry()) names.emplace_back(e.name);
  return names;
}

std::unique_ptr<Strategy> MakeStrategy(std::string_view name, const StrategyOptions& options) {
  for (const Entry& e : Registry()) {
    if (e.name == name) return e.make(options);
  }
  std::string known;
  for (const Entry& e : Registry()) {
    if (!known.empty()) known += ", ";
    known += e.name;
  }
  throw std::invalid_argument("unknown strategy \"" + std::string(name) + "\"; known: " + known);
}

void RegisterStrategy(std::string name, StrategyMaker make) {
  for (Entry& e : Registry()) {
    if (e.name == name) {
      e.make = std::move(make);
      return;
    }
  }
  Registry().push_back(Entry{std::move(name), std::move(make)});
}

}  // namespace vorex
