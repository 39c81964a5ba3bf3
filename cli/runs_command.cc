// `vorex runs list` and `vorex runs show ID`: what is stored in a vorex SQLite file.

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "storage/run_store.h"

namespace vorex {
namespace {

RunStore OpenForReading(const std::string& path) {
  if (!std::filesystem::exists(path)) throw UsageError("--db: no such file: " + path);
  RunStoreOptions options;
  options.read_only = true;
  return RunStore(path, options);
}

template <typename T>
nlohmann::json OrNull(const std::optional<T>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

}  // namespace

void AddRunsCommands(CLI::App& runs, RunsOptions& o, CLI::App** list, CLI::App** show) {
  runs.require_subcommand(1);
  runs.add_option("--db", o.db, "The SQLite file")->capture_default_str();
  runs.add_flag("--json", o.json, "Print JSON for scripts");
  *list = runs.add_subcommand("list", "One line per stored run");
  *show = runs.add_subcommand("show", "A run's episodes, metrics and decisions per robot");
  (*show)->add_option("ID", o.run, "The run's id (see `vorex runs list`)")->required();
  for (CLI::App* sub : {*list, *show}) {
    sub->add_option("--db", o.db, "The SQLite file")->capture_default_str();
    sub->add_flag("--json", o.json, "Print JSON for scripts");
  }
}

int RunRunsList(const RunsOptions& o) {
  RunStore store = OpenForReading(o.db);
  const std::vector<StoredRun> runs = store.ListRuns();
  if (o.json) {
    for (const StoredRun& r : runs) {
      std::cout << nlohmann::json{{"id", r.id.value},
                                  {"started_at", r.started_at},
                                  {"ended_at", OrNull(r.ended_at)},
                                  {"strategy", r.strategy},
                                  {"world", r.world},
                                  {"status", std::string(ToString(r.status))},
                                  {"episodes", r.episode_count},
                                  {"host", r.host}}
                       .dump()
                << "\n";
    }
    return 0;
  }
  std::printf("%5s  %-24s  %-11s  %-9s  %8s  %s\n", "id", "started (UTC)", "status", "strategy",
              "episodes", "world");
  for (const StoredRun& r : runs) {
    std::printf("%5lld  %-24s  %-11s  %-9s  %8d  %s\n", static_cast<long long>(r.id.value),
                r.started_at.c_str(), std::string(ToString(r.status)).c_str(), r.strategy.c_str(),
                r.episode_count, r.world.c_str());
  }
  return 0;
}

int RunRunsShow(const RunsOptions& o) {
  RunStore store = OpenForReading(o.db);
  const std::optional<RunDetails> details = store.GetRun(RunId{o.run});
  if (!details) throw UsageError("ID: no run " + std::to_string(o.run) + " in " + o.db);
  const StoredRun& run = details->run;
  nlohmann::json out{{"id", run.id.value},
                     {"started_at", run.started_at},
                     {"ended_at", OrNull(run.ended_at)},
                     {"strategy", run.strategy},
                     {"world", run.world},
                     {"status", std::string(ToString(run.status))},
                     {"config", nlohmann::json::parse(run.config_json)},
                     {"episodes", nlohmann::json::array()}};
  for (const StoredEpisode& e : details->episodes) {
    // Decisions per robot: how many goals, and how they ended.
    std::map<std::string, std::map<std::string, int>> per_robot;
    for (const StoredDecision& d : store.ListDecisions(e.id)) {
      auto& counts = per_robot[d.robot_name];
      ++counts["goals"];
      counts[d.outcome ? std::string(ToString(*d.outcome)) : std::string("in_progress")]++;
    }
    out["episodes"].push_back({{"id", e.id.value},
                               {"index", e.index},
                               {"seed", e.seed},
                               {"status", std::string(ToString(e.status))},
                               {"started_at", e.started_at},
                               {"ended_at", OrNull(e.ended_at)},
                               {"steps", OrNull(e.steps)},
                               {"time_s", OrNull(e.time_s)},
                               {"true_coverage", OrNull(e.true_coverage)},
                               {"coverage", OrNull(e.coverage)},
                               {"overlap", OrNull(e.overlap)},
                               {"path_m", OrNull(e.path_m)},
                               {"decisions", per_robot}});
  }
  if (o.json) {
    std::cout << out.dump() << "\n";
    return 0;
  }
  std::printf("run %lld: %s on %s, %s, started %s\n", static_cast<long long>(run.id.value),
              run.strategy.c_str(), run.world.c_str(), std::string(ToString(run.status)).c_str(),
              run.started_at.c_str());
  for (const auto& e : out["episodes"]) {
    std::printf("  episode %d (seed %llu): %s", e["index"].get<int>(),
                static_cast<unsigned long long>(e["seed"].get<uint64_t>()),
                e["status"].get<std::string>().c_str());
    if (!e["steps"].is_null()) {
      std::printf(", %d steps, %.1f s, true coverage %.1f%%, overlap %.1f%%, path %.1f m",
                  e["steps"].get<int>(), e["time_s"].get<double>(),
                  100.0 * e["true_coverage"].get<double>(), 100.0 * e["overlap"].get<double>(),
                  e["path_m"].get<double>());
    }
    std::printf("\n");
    for (const auto& [robot, counts] : e["decisions"].items()) {
      std::printf("    %s:", robot.c_str());
      for (const auto& [k, v] : counts.items()) std::printf(" %s %d", k.c_str(), v.get<int>());
      std::printf("\n");
    }
  }
  return 0;
}

}  // namespace vorex
