// `vorex export RUN [--episode N] --db FILE [--mcap FILE] [--html FILE]`: a stored run as files
// people look at. Each output is one flag and one block in RunExport.

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <optional>

#include "cli/commands.h"
#include "storage/run_store.h"
#include "storage/schema.h"
#include "web_export/html_report.h"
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
                 "The episode's index within the run (0, 1, ...; `vorex runs show RUN`): the one "
                 "--mcap writes (default 0) and the only one --html shows (default: every one)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--db", o.db, "The vorex SQLite file that holds the run")->capture_default_str();
  app.add_option("--mcap", o.mcap,
                 "Write the episode as an MCAP file (ROS 2 messages: /map, /<robot>/pose, path, "
                 "goal_pose, cell, scan, /tf, /vorex/metrics) for Foxglove Studio or Lichtblick");
  app.add_option("--html", o.html,
                 "Write the run as one self-contained HTML report (episode table, coverage and "
                 "overlap plot, strategy comparison, map replay with a time slider), to open "
                 "offline in any browser");
  app.footer(
      "Exit codes: 0 written, 1 a file could not be read or written, 2 bad input (no such run, "
      "episode or database).");
}

int RunExport(const ExportOptions& o) {
  if (o.mcap.empty() && o.html.empty()) {
    throw UsageError("nothing to export: give --mcap FILE and/or --html FILE");
  }
  RunStore store = OpenForExport(o.db);
  const std::optional<RunDetails> run = store.GetRun(RunId{o.run});
  if (!run) {
    throw UsageError("no run " + std::to_string(o.run) + " in '" + o.db +
                     "' (`vorex runs list --db " + o.db + "` lists them)");
  }
  const int index = o.episode.value_or(0);
  const StoredEpisode* episode = nullptr;
  for (const StoredEpisode& e : run->episodes) {
    if (e.index == index) episode = &e;
  }
  if (!episode && (!o.mcap.empty() || o.episode)) {
    throw UsageError("run " + std::to_string(o.run) + " has no episode " + std::to_string(index) +
                     " (it has " + std::to_string(run->episodes.size()) + ": indexes 0 to " +
                     std::to_string(static_cast<int>(run->episodes.size()) - 1) + ")");
  }
  if (!o.mcap.empty()) {
    const std::string what = "run " + std::to_string(o.run) + " episode " + std::to_string(index) +
                             " (" + episode->strategy + ", " + episode->world + ")";
    const auto start = std::chrono::steady_clock::now();
    const McapExportSummary s = ExportEpisodeMcap(store, episode->id, o.mcap);
    const double wall_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("%s: %s, %lld messages on %zu topics, %.1f s of episode, %.2f MB in %.2f s\n",
                o.mcap.c_str(), what.c_str(), static_cast<long long>(s.messages),
                s.messages_by_topic.size(), s.end_s, s.file_bytes / 1e6, wall_s);
  }
  if (!o.html.empty()) {
    const auto start = std::chrono::steady_clock::now();
    ReportInput input = LoadReportInput(store, RunId{o.run});
    if (o.episode) {
      std::erase_if(input.episodes, [&](const ReportEpisode& e) { return e.index != *o.episode; });
    }
    WriteHtmlReport(input, o.html);  // a file it cannot write: runtime_error, exit 1 in main
    const double wall_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("%s: run %lld, %zu episode(s), %.2f MB in %.2f s\n", o.html.c_str(),
                static_cast<long long>(o.run), input.episodes.size(),
                static_cast<double>(std::filesystem::file_size(o.html)) / 1e6, wall_s);
  }
  return 0;
}

}  // namespace vorex
