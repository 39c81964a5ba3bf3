// Goal-request round trip through a real vorexd: the time from a robot sending its
// GoalRequest to it holding the Goal, over TCP, TCP with mutual TLS ("tls": keys made in the
// benchmark's temporary directory), DDS and DDS with DDS Security ("sdds", fleets of one robot:
// Cyclone DDS 0.10 allows one secure identity per process and domain), for fleets of 2, 16 and 64
// simulated robots, each with its own connection (or participant) and thread.
//
// Each round every robot scans its surroundings (ray-cast in the world, the other robots
// visible), sends the observation, then all ask for goals at once (a sync round: the server
// answers when the last request is in, so the figures include the round's decision for the
// whole fleet). A robot is then moved to its goal (teleported: the benchmark measures the
// server, not the driving) and reports it reached, so the merged map grows as in a real run.
//
//   vorex_roundtrip_bench [--transports tcp,tls,dds] [--robots 2,16,64] [--rounds 30]
//                         [--strategy cost] [--world hall] [--server URL [--server-pid PID]]
//
// Prints one table row per transport and fleet size: p50, p90, p99 and max [ms] over every
// robot's requests after the first round (which includes registration warm-up); the median time
// a robot takes to open its link ("connect": TCP connect, plus the handshake over TLS, plus
// discovery over DDS) [ms]; with a daemon
// it started itself also the daemon's CPU time (user + system, all its threads) per round over
// the same rounds [ms], which the other processes on the machine do not inflate as they do the
// wall-clock figures, and its peak resident memory (VmHWM) at the end [MiB].

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <barrier>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <random>
#include <sstream>
#include <string>
#include <thread>

#include "bench/soak_fleet.h"
#include "client/keystore.h"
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
  std::vector<double> connect_ms;  // per robot: opening its link and its Hello's answer
  int nulls = 0;
  double cpu_ms_per_round = -1.0;  // -1: not measured
};

// The CPU time [ms] process "pid" has used so far (user + system, all threads); -1 when it
// cannot be read.
double CpuMs(int pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  if (pid <= 0 || !std::getline(in, line)) return -1.0;
  // The fields after the command name (in parentheses, which may hold spaces): state is the
  // 3rd field of the whole line, utime the 14th and stime the 15th.
  std::istringstream fields(line.substr(line.rfind(')') + 2));
  std::string field;
  long long utime = 0, stime = 0;
  for (int k = 3; k <= 15 && fields >> field; ++k) {
    if (k == 14) utime = std::stoll(field);
    if (k == 15) stime = std::stoll(field);
  }
  return 1000.0 * static_cast<double>(utime + stime) / static_cast<double>(::sysconf(_SC_CLK_TCK));
}

// The peak resident memory [MiB] of process "pid" (VmHWM); -1 when it cannot be read.
double PeakRssMiB(int pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  }
  return -1.0;
}

// "daemon_pid" > 0: the daemon's CPU time is sampled after the first round and at the end.
// "keystore": for tls:// URLs, the keystore with an enclave per robot name.
Row RunFleet(const World& world, const std::string& url, int robots, int rounds, int daemon_pid,
             const std::filesystem::path& keystore) {
  const RobotSpec spec;
  const std::vector<Pose2> starts = soak::FleetStarts(world, robots, spec.radius);
  std::vector<Pose2> poses = starts;
  std::vector<std::unique_ptr<RobotClient>> clients;
  Row row;
  for (int i = 0; i < robots; ++i) {
    const std::string name = "robot" + std::to_string(i);
    LinkOptions link;
    link.dds_config = VOREX_DEPLOY_DIR "/cyclonedds-loopback.xml";
    if (url.rfind("dds://", 0) == 0 && !keystore.empty()) {
      link.dds_enclave = EnclaveDir(keystore, name).string();
    }
    if (url.rfind("tls://", 0) == 0) {
      link.tls = {(EnclaveDir(keystore, name) / "cert.pem").string(),
                  (EnclaveDir(keystore, name) / "key.pem").string(),
                  (keystore / "public" / "ca.cert.pem").string()};
    }
    const auto t0 = std::chrono::steady_clock::now();
    clients.push_back(std::make_unique<RobotClient>(OpenLink(url, link), std::chrono::seconds(60)));
    row.connect_ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    wire::HelloInfo hello;
    hello.robot_name = name;
    hello.spec = spec;
    hello.start_pose = starts[i];
    hello.fleet_size = static_cast<uint32_t>(robots);
    hello.map_hint = world.geometry();
    hello.episode_seed = 1;
    clients.back()->Hello(hello);
  }
  std::mutex mutex;
  // Two phases a round; the end of phase 1 is the end of round 0.
  int phase = 0;
  double cpu_at_start = -1.0;
  std::barrier sync(robots, [&]() noexcept {
    if (++phase == 2 && daemon_pid > 0) cpu_at_start = CpuMs(daemon_pid);
  });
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
  const double cpu_at_end = daemon_pid > 0 ? CpuMs(daemon_pid) : -1.0;
  if (cpu_at_start >= 0.0 && cpu_at_end >= 0.0) {
    row.cpu_ms_per_round = (cpu_at_end - cpu_at_start) / (rounds - 1);
  }
  for (auto& c : clients) c->Bye("benchmark done");
  return row;
}

}  // namespace
}  // namespace vorex

int main(int argc, char** argv) {
  using namespace vorex;
  CLI::App app{"Goal-request round trip through a real vorexd, over TCP and DDS"};
  std::string transports = "tcp,tls,dds";
  std::string robots = "2,16,64";
  std::string strategy = "cost";
  std::string world_name = "hall";
  int rounds = 30;
  std::string server;
  app.add_option("--transports", transports,
                 "tcp, tls (TCP with mutual TLS), dds, sdds (DDS Security; fleets of 1)")
      ->capture_default_str();
  app.add_option("--robots", robots, "Fleet sizes")->capture_default_str();
  app.add_option("--rounds", rounds, "Decision rounds per fleet")
      ->check(CLI::Range(2, 10000))
      ->capture_default_str();
  app.add_option("--strategy", strategy, "vorexd --strategy")->capture_default_str();
  app.add_option("--world", world_name, "The world the fleet explores")->capture_default_str();
  app.add_option("--server", server,
                 "Use this running vorexd (tcp://HOST:PORT or dds://DOMAIN) instead of starting "
                 "one per row");
  int server_pid = 0;
  app.add_option("--server-pid", server_pid,
                 "With --server: the process id of that vorexd, whose CPU time and peak memory "
                 "are then reported as for a daemon the benchmark starts")
      ->check(CLI::PositiveNumber);
  CLI11_PARSE(app, argc, argv);
  if (server_pid > 0 && server.empty()) {
    std::fprintf(stderr, "--server-pid: needs --server\n");
    return 2;
  }

  const World world = MakeWorld(world_name);
  testing::TempDir dir("roundtrip");
  std::printf("%-9s %-6s %-10s %6s %9s %9s %9s %9s %7s %12s %9s %11s\n", "transport", "robots",
              "strategy", "rounds", "p50 ms", "p90 ms", "p99 ms", "max ms", "no-goal",
              "cpu ms/round", "peak MiB", "connect ms");
  uint32_t domain = testing::LeaseDdsDomain();
  // The keys of the tls rows: a CA, the server, as many robots as the largest fleet.
  const std::filesystem::path keystore = dir.path() / "keystore";
  if (transports.find("tls") != std::string::npos || transports.find("sdds") != std::string::npos) {
    InitKeystore(keystore, Validity{});
    EnclaveOptions server_enclave;
    server_enclave.role = EnclaveRole::kServer;
    AddEnclave(keystore, "vorexd", server_enclave);
    int most = 0;
    for (const std::string& n : Split(robots)) most = std::max(most, std::stoi(n));
    for (int i = 0; i < most; ++i) AddEnclave(keystore, "robot" + std::to_string(i), {});
  }
  for (const std::string& transport : Split(transports)) {
    for (const std::string& n : Split(robots)) {
      const int count = std::stoi(n);
      // A fleet beyond the default limits.max_robots (64) is admitted.
      std::vector<std::string> flags = {"--strategy",   strategy,
                                        "--log-level",  "warn",
                                        "--max-robots", std::to_string(std::max(count, 64))};
      std::string url;
      if (transport == "tls") {
        const std::filesystem::path server_dir = EnclaveDir(keystore, "vorexd");
        flags.insert(flags.end(), {"--tls-cert", (server_dir / "cert.pem").string(), "--tls-key",
                                   (server_dir / "key.pem").string(), "--tls-ca",
                                   (keystore / "public" / "ca.cert.pem").string()});
      }
      if (transport == "sdds") {
        flags.insert(flags.end(), {"--dds-enclave", EnclaveDir(keystore, "vorexd").string()});
      }
      if (transport == "dds" || transport == "sdds") {
        flags.insert(flags.end(), {"--dds-domain", std::to_string(domain), "--dds-config",
                                   VOREX_DEPLOY_DIR "/cyclonedds-loopback.xml", "--dds-loopback"});
      }
      std::optional<testing::Daemon> daemon;
      if (server.empty()) {
        daemon.emplace(dir.path(), flags, transport + n + ".db");
        url = transport == "dds" || transport == "sdds" ? "dds://" + std::to_string(domain)
                                                        : daemon->url();
        if (transport == "tls") url = "tls://" + url.substr(6);
      } else {
        url = server;
      }
      const int pid = daemon ? static_cast<int>(daemon->process().pid()) : server_pid;
      if (transport == "sdds" && count > 1) {
        // Cyclone DDS 0.10: one DDS Security identity per process and domain.
        std::printf("%-9s %-6d (one secure participant per process: fleets of 1 only)\n",
                    transport.c_str(), count);
        if (daemon) daemon->Stop();
        continue;
      }
      const Row row = RunFleet(world, url, count, rounds, pid,
                               transport == "dds" ? std::filesystem::path() : keystore);
      const double peak = pid > 0 ? PeakRssMiB(pid) : -1.0;
      std::printf("%-9s %-6d %-10s %6d %9.3f %9.3f %9.3f %9.3f %7d %12.1f %9.1f %11.3f\n",
                  transport.c_str(), count, strategy.c_str(), rounds,
                  Percentile(row.latencies_ms, 0.5), Percentile(row.latencies_ms, 0.9),
                  Percentile(row.latencies_ms, 0.99),
                  row.latencies_ms.empty()
                      ? 0.0
                      : *std::max_element(row.latencies_ms.begin(), row.latencies_ms.end()),
                  row.nulls, row.cpu_ms_per_round, peak, Percentile(row.connect_ms, 0.5));
      std::fflush(stdout);
      if (daemon) daemon->Stop();
    }
  }
  return 0;
}
