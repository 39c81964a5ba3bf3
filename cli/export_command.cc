// `vorex export RUN [--episode N] --db FILE --mcap FILE`: a stored episode as files people
// look at. Each output is one flag and one block in RunExport.

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <optional>

#include "cli/commands.h"
#include "storage/run_store.h"
#include "storage/schema.h"
#include "web_export/mcap_export.h"

namespace vorex {
namespace {

// The store of "db" for reading: read-only, unless its schema is older than this build's
// (then opened for writing once, which upgrades it; refused while another process owns it).
RunStore OpenForExport(const std::string& db) {
  if (!std::filesystem::exists(db)) throw UsageError("--db: no such file '" + db + "'");
  int64_t version = 0;
  {
    Database probe(db, DatabaseOptions{.read_only = true});
    version = probe.QueryInt("PRAGMA user_version");
  }
  return RunStore(db, RunStoreOptions{.read_only = version >= LatestSchemaVersion()});
}

}  // namespace

void AddExportOptions(CLI::App& app, ExportOptions& o) {
  app.add_option("run", o.run, "The run's id (`vorex runs list`)")->required();
  app.add_option("--episode", o.episode,
                 "The episode's index within the run (0, 1, ...; `vorex runs show RUN`)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--db", o.db, "The vorex SQLite file that holds the run")->capture_default_str();
  app.add_option("--mcap", o.mcap,
                 "Write the episode as an MCAP file (ROS 2 messages: /map, /<robot>/pose, path, "
                 "goal_pose, cell, scan, /tf, /vorex/metrics) for Foxglove Studio or Lichtblick");
  app.footer(
      "Exit codes: 0 written, 1 a file could not be read or written, 2 bad input (no such run, "
      "episode or database).");
}

int RunExport(const ExportOptions& o) {
  if (o.mcap.empty()) throw UsageError("nothing to export: give --mcap FILE");
  RunStore store = OpenForExport(o.db);
  const std::optional<RunDetails> run = store.GetRun(RunId{o.run});
  if (!run) {
    throw UsageError("no run " + std::to_string(o.run) + " in '" + o.db +
                     "' (`vorex runs list --db " + o.db + "` lists them)");
  }
  const StoredEpisode* episode = nullptr;
  for (const StoredEpisode& e : run->episodes) {
    if (e.index == o.episode) episode = &e;
  }
  if (!episode) {
    throw UsageError("run " + std::to_string(o.run) + " has no episode " +
                     std::to_string(o.episode) + " (it has " +
                     std::to_string(run->episodes.size()) + ": indexes 0 to " +
                     std::to_string(static_cast<int>(run->episodes.size()) - 1) + ")");
  }
  const std::string what = "run " + std::to_string(o.run) + " episode " +
                           std::to_string(o.episode) + " (" + episode->strategy + ", " +
                           episode->world + ")";

  if (!o.mcap.empty()) {
    const auto start = std::chrono::steady_clock::now();
    const McapExportSummary s = ExportEpisodeMcap(store, episode->id, o.mcap);
    const double wall_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("%s: %s, %lld messages on %zu topics, %.1f s of episode, %.2f MB in %.2f s\n",
                o.mcap.c_str(), what.c_str(), static_cast<long long>(s.messages),
                s.messages_by_topic.size(), s.end_s, s.file_bytes / 1e6, wall_s);
  }
  return 0;
}

}  // namespace vorex
