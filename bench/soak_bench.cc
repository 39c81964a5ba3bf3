// The soak benchmark: a simulated fleet (64 robots by default) against one vorexd for a set
// time (30 minutes by default), episode after episode; one table row per interval (a minute by
// default) with the daemon's resident memory (VmRSS) and the goal-request round trip (p50,
// p99, max over every robot's requests in the interval). See bench/soak_fleet.h for what a
// round does.
//
//   vorex_soak_bench [--robots 64] [--minutes 30] [--interval 60] [--strategy cost]
//                    [--world hall] [--rounds-per-episode 40] [--server URL --pid PID]
//
// Without --server it starts its own vorexd (loopback, port 0, a fresh database in a temporary
// folder, --no-dds), stops it with SIGTERM at the end and prints its exit code and the
// database's size. Exit 0 when no robot saw an error, 1 otherwise.

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>

#include "bench/soak_fleet.h"
#include "sim/world.h"
#include "tests/daemon_process.h"

int main(int argc, char** argv) {
  using namespace vorex;
  CLI::App app{"Soak: a simulated fleet against one vorexd, memory and round trip per interval"};
  soak::SoakOptions o;
  double minutes = 30.0;
  int interval_s = 60;
  std::string strategy = "cost";
  std::string world_name = "hall";
  int pid = 0;
  app.add_option("--robots", o.robots, "Robots in the fleet")
      ->check(CLI::Range(1, 1024))
      ->capture_default_str();
  app.add_option("--minutes", minutes, "Wall-clock length of the soak [min]")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--interval", interval_s, "Seconds per table row")
      ->check(CLI::Range(1, 3600))
      ->capture_default_str();
  app.add_option("--rounds-per-episode", o.rounds_per_episode,
                 "Decision rounds before the fleet ends its episode and starts a new one")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  app.add_option("--strategy", strategy, "vorexd --strategy (when it starts its own)")
      ->capture_default_str();
  app.add_option("--world", world_name, "The world the fleet explores")->capture_default_str();
  app.add_option("--server", o.url, "Soak this running vorexd (tcp://HOST:PORT) instead");
  app.add_option("--pid", pid, "With --server: the daemon's process id, for its VmRSS");
  CLI11_PARSE(app, argc, argv);

  const World world = MakeWorld(world_name);
  o.duration = std::chrono::seconds(static_cast<int64_t>(minutes * 60.0));
  o.interval = std::chrono::seconds(interval_s);
  testing::TempDir dir("soak");
  std::optional<testing::Daemon> daemon;
  if (o.url.empty()) {
    daemon.emplace(dir.path(),
                   std::vector<std::string>{"--strategy", strategy, "--log-level", "warn"});
    o.url = daemon->url();
    o.daemon_pid = daemon->process().pid();
  } else {
    o.daemon_pid = pid;
  }
  std::printf("soak: %d robots, %s, %s, world %s, %.1f min, a row every %d s\n", o.robots,
              o.url.c_str(), strategy.c_str(), world_name.c_str(), minutes, interval_s);
  std::fflush(stdout);

  std::printf("%6s %8s %10s %8s %9s %8s %9s %9s %9s\n", "row", "end s", "RSS MiB", "goals",
              "no-target", "episodes", "p50 ms", "p99 ms", "max ms");
  std::fflush(stdout);
  int rows = 0;
  int64_t rss_min = INT64_MAX, rss_max = 0;
  o.on_interval = [&](const soak::SoakInterval& row) {
    if (row.rss_kb >= 0) {
      rss_min = std::min(rss_min, row.rss_kb);
      rss_max = std::max(rss_max, row.rss_kb);
    }
    std::printf("%6d %8.0f %10.1f %8lld %9lld %8lld %9.2f %9.2f %9.2f\n", ++rows, row.end_s,
                row.rss_kb / 1024.0, static_cast<long long>(row.goals),
                static_cast<long long>(row.no_target), static_cast<long long>(row.episodes),
                row.p50_ms, row.p99_ms, row.max_ms);
    std::fflush(stdout);
  };

  const soak::SoakReport r = soak::RunSoak(world, o);

  std::printf("total: %lld goals, %lld episodes, %lld errors", static_cast<long long>(r.goals),
              static_cast<long long>(r.episodes), static_cast<long long>(r.errors));
  if (!r.intervals.empty() && rss_max > 0) {
    std::printf("; RSS first %.1f MiB, last %.1f MiB, min %.1f, max %.1f",
                r.intervals.front().rss_kb / 1024.0, r.intervals.back().rss_kb / 1024.0,
                rss_min / 1024.0, rss_max / 1024.0);
  }
  std::printf("\n");
  if (r.errors > 0) std::printf("first error: %s\n", r.first_error.c_str());
  if (daemon) {
    const int code = daemon->Stop();
    std::error_code ec;
    const auto db_bytes = std::filesystem::file_size(daemon->db(), ec);
    std::printf("vorexd exit code on SIGTERM: %d; database %.1f MiB\n", code,
                ec ? 0.0 : static_cast<double>(db_bytes) / (1024.0 * 1024.0));
  }
  return r.errors == 0 ? 0 : 1;
}
