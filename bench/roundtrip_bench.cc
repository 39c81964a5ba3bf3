// Goal-request round trip through a real vorexd: the time from a robot sending its
// GoalRequest to it holding the Goal, over TCP and over DDS, for fleets of 2, 16 and 64
// simulated robots, each with its own connection (or participant) and thread.
//
// Each round every robot scans its surroundings (ray-cast in the world, the other robots
// visible), sends the observation, then all ask for goals at once (a sync round: the server
// answers when the last request is in, so the figures include the round's decision for the
// whole fleet). A robot is then moved to its goal (teleported: the benchmark measures the
// server, not the driving) and reports it reached, so the merged map grows as in a real run.
//
//   vorex_roundtrip_bench [--transports tcp,dds] [--robots 2,16,64] [--rounds 30]
//                         [--strategy cost] [--world hall]
//
// Prints one table row per transport and fleet size: p50, p90, p99 and max [ms] over every
// robot's requests after the first round (which includes registration warm-up).

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <barrier>
#include <chrono>
#include <cstdio>
#include <mutex>
#include <random>
#include <thread>

#include "bench/soak_fleet.h"
#include "client/robot_client.h"
#include "client/robot_link.h"
#include "sim/lidar.h"
#include "sim/world.h"
#include "tests/daemon_process.h"

namespace vorex {
namespace {

std::vector<std::string> Split(const std::string& s) {
  std::vector<std::string> out;
  size_t start = 0;
  while (start <= s.size()) {
    const size_t comma = s.find(',', start);
    const std::string item =
        s.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    if (!item.empty()) out.push_back(item);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const size_t k =
      std::min(v.size() - 1, static_cast<size_t>(p * static_cast<double>(v.size() - 1) + 0.5));
  return v[k];
}

struct Row {
  std::vector<double> latencies_ms;
  int nulls = 0;
};

Row RunFleet(const World& world, const std::string& url, int robots, int rounds) {
  const RobotSpec spec;
  const std::vector<Pose2> starts = soak::FleetStarts(world, robots, spec.radius);
  std::vector<Pose2> poses = starts;
  std::vector<std::unique_ptr<RobotClient>> clients;
  for (int i = 0; i < robots; ++i) {
    LinkOptions link;
    link.dds_config = VOREX_DEPLOY_DIR "/cyclonedds-loopback.xml";
    clients.push_back(std::make_unique<RobotClient>(OpenLink(url, link), std::chrono::seconds(60)));
    wire::HelloInfo hello;
    hello.robot_name = "robot" + std::to_string(i);
    hello.spec = spec;
    hello.start_pose = starts[i];
    hello.fleet_size = static_cast<uint32_t>(robots);
    hello.map_hint = world.geometry();
    hello.episode_seed = 1;
    clients.back()->Hello(hello);
  }
  Row row;
  std::mutex mutex;
  std::barrier sync(robots);
  std::vector<std::thread> threads;
  for (int i = 0; i < robots; ++i) {
    threads.emplace_back([&, i] {
      std::mt19937_64 rng(static_cast<uint64_t>(i) + 1);
      RobotClient& client = *clients[i];
      for (int round = 0; round < rounds; ++round) {
        const double stamp = round * 10.0;
        std::vector<Disc> others;
        {
          std::lock_guard lock(mutex);
          for (int j = 0; j < robots; ++j) {
            if (j != i) others.push_back({poses[j].position(), spec.radius});
          }
        }
        const LaserScan scan = SimulateScan(world, poses[i], spec.lidar, others, rng);
        client.Observe(stamp, poses[i], scan);
        sync.arrive_and_wait();
        const auto t0 = std::chrono::steady_clock::now();
        const wire::GoalInfo goal = client.RequestGoal(stamp + 0.1);
        const double ms =
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                .count();
        {
          std::lock_guard lock(mutex);
          if (round > 0) row.latencies_ms.push_back(ms);
          if (!goal.target) ++row.nulls;
          if (goal.target && world.IsFreeDisc(goal.target->position(), spec.radius)) {
            poses[i] = *goal.target;
          }
        }
        client.ReportOutcome(GoalStatus::kReached, stamp + 5.0);
        sync.arrive_and_wait();
      }
    });
  }
  for (std::thread& t : threads) t.join();
  for (auto& c : clients) c->Bye("benchmark done");
  return row;
}

}  // namespace
}  // namespace vorex

int main(int argc, char** argv) {
  using namespace vorex;
  CLI::App app{"Goal-request round trip through a real vorexd, over TCP and DDS"};
  std::string transports = "tcp,dds";
  std::string robots = "2,16,64";
  std::string strategy = "cost";
  std::string world_name = "hall";
  int rounds = 30;
  std::string server;
  app.add_option("--transports", transports, "tcp, dds or both")->capture_default_str();
  app.add_option("--robots", robots, "Fleet sizes")->capture_default_str();
  app.add_option("--rounds", rounds, "Decision rounds per fleet")
      ->check(CLI::Range(2, 10000))
      ->capture_default_str();
  app.add_option("--strategy", strategy, "vorexd --strategy")->capture_default_str();
  app.add_option("--world", world_name, "The world the fleet explores")->capture_default_str();
  app.add_option("--server", server,
                 "Use this running vorexd (tcp://HOST:PORT or dds://DOMAIN) instead of starting "
                 "one per row");
  CLI11_PARSE(app, argc, argv);

  const World world = MakeWorld(world_name);
  testing::TempDir dir("roundtrip");
  std::printf("%-9s %-6s %-10s %6s %9s %9s %9s %9s %7s\n", "transport", "robots", "strategy",
              "rounds", "p50 ms", "p90 ms", "p99 ms", "max ms", "no-goal");
  uint32_t domain = testing::LeaseDdsDomain();
  for (const std::string& transport : Split(transports)) {
    for (const std::string& n : Split(robots)) {
      const int count = std::stoi(n);
      std::vector<std::string> flags = {"--strategy", strategy, "--log-level", "warn"};
      std::string url;
      if (transport == "dds") {
        flags.insert(flags.end(), {"--dds-domain", std::to_string(domain), "--dds-config",
                                   VOREX_DEPLOY_DIR "/cyclonedds-loopback.xml", "--dds-loopback"});
      }
      std::optional<testing::Daemon> daemon;
      if (server.empty()) {
        daemon.emplace(dir.path(), flags, transport + n + ".db");
        url = transport == "dds" ? "dds://" + std::to_string(domain) : daemon->url();
      } else {
        url = server;
      }
      const Row row = RunFleet(world, url, count, rounds);
      std::printf("%-9s %-6d %-10s %6d %9.3f %9.3f %9.3f %9.3f %7d\n", transport.c_str(), count,
                  strategy.c_str(), rounds, Percentile(row.latencies_ms, 0.5),
                  Percentile(row.latencies_ms, 0.9), Percentile(row.latencies_ms, 0.99),
                  row.latencies_ms.empty()
                      ? 0.0
                      : *std::max_element(row.latencies_ms.begin(), row.latencies_ms.end()),
                  row.nulls);
      std::fflush(stdout);
      if (daemon) daemon->Stop();
    }
  }
  return 0;
}
