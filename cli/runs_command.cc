// `vorex runs list`, `vorex runs show ID` and `vorex runs prune`: what is stored in a vorex
// SQLite file, and its retention. The JSON output is documented in storage/SCHEMA.md.

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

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

// printf into a std::string.
template <typename... Args>
std::string Format(const char* format, Args... args) {
  char text[256];
  std::snprintf(text, sizeof text, format, args...);
  return text;
}

// ", 20 steps, 31.5 s, ..." for the totals an episode has: an interrupted one has only some of
// them (or none), a real robot's none of the simulator's true coverage.
std::string TotalsText(const nlohmann::json& e) {
  std::string text;
  const auto add = [&](const char* key, const char* format, double scale) {
    if (e[key].is_null()) return;
    text += ", " + Format(format, scale * e[key].get<double>());
  };
  if (!e["steps"].is_null()) text += Format(", %d steps", e["steps"].get<int>());
  add("time_s", "%.1f s", 1.0);
  add("coverage", "coverage %.1f%%", 100.0);
  add("true_coverage", "true coverage %.1f%%", 100.0);
  add("overlap", "overlap %.1f%%", 100.0);
  add("path_m", "path %.1f m", 1.0);
  return text;
}

std::string Megabytes(int64_t bytes) { return Format("%.1f MB", static_cast<double>(bytes) / 1e6); }

}  // namespace

void AddRunsCommands(CLI::App& runs, RunsOptions& o, CLI::App** list, CLI::App** show,
                     CLI::App** prune_out) {
  runs.require_subcommand(1);
  runs.add_option("--db", o.db, "The SQLite file")->capture_default_str();
  runs.add_flag("--json", o.json, "Print JSON for scripts");
  *list = runs.add_subcommand("list", "One line per stored run");
  *show = runs.add_subcommand("show", "A run's episodes, metrics and decisions per robot");
  (*show)->add_option("ID", o.run, "The run's id (see `vorex runs list`)")->required();
  CLI::App* prune = runs.add_subcommand(
      "prune",
      "Delete old runs with everything they hold (episodes, robots, decisions, metrics, map "
      "snapshots; checkpoints stay). A run is kept when --keep or --older-than keeps it; a "
      "running run is never deleted. A file a vorexd owns is refused (the daemon's retention "
      "setting prunes it); --dry-run works on it.");
  prune->add_option("--keep", o.keep, "Keep the newest N ended runs")
      ->check(CLI::Range(0, 1000000000));
  prune
      ->add_option("--older-than", o.older_than_days,
                   "Delete only runs that ended more than DAYS days ago (fractions allowed)")
      ->check(CLI::NonNegativeNumber);
  prune->add_flag("--dry-run", o.dry_run, "Say what would be deleted, delete nothing");
  prune->add_flag("--vacuum", o.vacuum,
                  "Then VACUUM, so the file shrinks (rewrites it: needs its size in free disk)");
  for (CLI::App* sub : {*list, *show, prune}) {
    sub->add_option("--db", o.db, "The SQLite file")->capture_default_str();
    sub->add_flag("--json", o.json, "Print JSON for scripts");
  }
  *prune_out = prune;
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
    std::printf("  episode %d (seed %llu): %s%s\n", e["index"].get<int>(),
                static_cast<unsigned long long>(e["seed"].get<uint64_t>()),
                e["status"].get<std::string>().c_str(), TotalsText(e).c_str());
    for (const auto& [robot, counts] : e["decisions"].items()) {
      std::printf("    %s:", robot.c_str());
      for (const auto& [k, v] : counts.items()) std::printf(" %s %d", k.c_str(), v.get<int>());
      std::printf("\n");
    }
  }
  return 0;
}

int RunRunsPrune(const RunsOptions& o) {
  if (!o.keep && !o.older_than_days) {
    throw UsageError("runs prune: give --keep N and/or --older-than DAYS (see --help)");
  }
  if (!std::filesystem::exists(o.db)) throw UsageError("--db: no such file: " + o.db);
  RunStoreOptions options;
  // A dry run only reads: it works while a daemon owns the file.
  options.read_only = o.dry_run;
  RunStore store(o.db, options);
  RetentionPolicy policy;
  policy.keep_runs = o.keep;
  policy.max_age_days = o.older_than_days;
  policy.dry_run = o.dry_run;
  policy.vacuum = o.vacuum && !o.dry_run;
  const PruneResult result = store.Prune(policy);
  if (o.json) {
    nlohmann::json runs = nlohmann::json::array();
    for (const RunId run : result.runs) runs.push_back(run.value);
    std::cout << nlohmann::json{{"dry_run", o.dry_run},
                                {"runs", runs},
                                {"episodes", result.episodes},
                                {"decisions", result.decisions},
                                {"map_snapshots", result.map_snapshots},
                                {"file_bytes_before", result.file_bytes_before},
                                {"file_bytes_after", result.file_bytes_after}}
                     .dump()
              << "\n";
    return 0;
  }
  std::string ids;
  for (const RunId run : result.runs) ids += (ids.empty() ? "" : ", ") + std::to_string(run.value);
  std::printf("%s %zu run(s)%s: %lld episode(s), %lld decision(s), %lld map snapshot(s)\n",
              o.dry_run ? "would delete" : "deleted", result.runs.size(),
              ids.empty() ? "" : (" (" + ids + ")").c_str(),
              static_cast<long long>(result.episodes), static_cast<long long>(result.decisions),
              static_cast<long long>(result.map_snapshots));
  if (!o.dry_run && !result.runs.empty()) {
    if (o.vacuum) {
      std::printf("%s: %s -> %s\n", o.db.c_str(), Megabytes(result.file_bytes_before).c_str(),
                  Megabytes(result.file_bytes_after).c_str());
    } else {
      std::printf("%s stays %s: the freed pages are reused by later runs (--vacuum shrinks it)\n",
                  o.db.c_str(), Megabytes(result.file_bytes_after).c_str());
    }
  }
  return 0;
}

}  // namespace vorex
