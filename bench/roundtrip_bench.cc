// Goal-request round trip through a real vorexd: the time from a robot sending its
// GoalRequest to it holding the Goal, over TCP, TCP with mutual TLS ("tls": keys made in the
// benchmark's temporary directory), DDS and DDS with DDS Security ("sdds"), for fleets of 2, 16
// and 64 simulated robots, each with its own connection (or participant) and thread. With
// --processes each robot is a process of its own (this program, run with --robot-process), with
// its own participant; a secure fleet of more than one robot always is, as Cyclone DDS 0.10
// allows one DDS Security identity per process. The robot processes meet at a barrier in a
// shared file mapping and print their samples as JSON, gathered into the same figures.
//
// Each round every robot scans its surroundings (ray-cast in the world, the other robots
// visible), sends the observation, then all ask for goals at once (a sync round: the server
// answers when the last request is in, so the figures include the round's decision for the
// whole fleet). A robot is then moved to its goal (teleported: the benchmark measures the
// server, not the driving) and reports it reached, so the merged map grows as in a real run.
//
//   vorex_roundtrip_bench [--transports tcp,tls,dds] [--robots 2,16,64] [--rounds 30]
//                         [--processes] [--strategy cost] [--world hall]
//                         [--server URL [--server-pid PID]]
//
// Prints one table row per transport and fleet size ("procs": the robots' processes): p50,
// p90, p99 and max [ms] over every robot's requests after the first round (which includes
// registration warm-up); the median time a robot takes to open its link ("connect": TCP
// connect, plus the handshake over TLS; over DDS its participant) [ms] and the median time from
// its Hello to the Welcome ("hello": over DDS also the discovery of the server, with DDS
// Security the participants' authentication) [ms]; with a daemon it started itself also the
// daemon's CPU time (user + system, all its threads) per round over the same rounds [ms], which
// the other processes on the machine do not inflate as they do the wall-clock figures, and its
// peak resident memory (VmHWM) at the end [MiB].

#include <fcntl.h>
#include <pthread.h>
#include <sys/mman.h>
#include <time.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <barrier>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <functional>
#include <mutex>
#include <nlohmann/json.hpp>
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
  std::vector<double> connect_ms;  // per robot: opening its link
  std::vector<double> hello_ms;    // per robot: its Hello until the Welcome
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

// What one robot measured.
struct RobotSamples {
  std::vector<double> latencies_ms;  // its requests after the first round
  int nulls = 0;                     // answers without a target
  double connect_ms = 0.0;           // opening its link
  double hello_ms = 0.0;             // its Hello until the Welcome (over DDS: with discovery)
};

// How a fleet's robots meet: at the two barriers of a round, and on where each robot is.
class FleetSync {
 public:
  virtual ~FleetSync() = default;
  virtual void Arrive() = 0;
  virtual Pose2 PoseOf(int robot) = 0;
  virtual void Moved(int robot, const Pose2& pose) = 0;
};

// The link options of robot "name" for "url": its enclave over DDS with a keystore (sdds), its
// certificate over tls://.
LinkOptions LinkFor(const std::string& url, const std::string& name,
                    const std::filesystem::path& keystore) {
  LinkOptions link;
  link.dds_config = VOREX_DEPLOY_DIR "/cyclonedds-loopback.xml";
  // Discovery among many secure participants (each pair's authentication handshake) takes far
  // longer than the default 10 s at 64 robot processes on a loaded machine.
  link.dds_discovery_timeout = std::chrono::minutes(10);
  if (url.rfind("dds://", 0) == 0 && !keystore.empty()) {
    link.dds_enclave = EnclaveDir(keystore, name).string();
  }
  if (url.rfind("tls://", 0) == 0) {
    link.tls = {(EnclaveDir(keystore, name) / "cert.pem").string(),
                (EnclaveDir(keystore, name) / "key.pem").string(),
                (keystore / "public" / "ca.cert.pem").string()};
  }
  return link;
}

// Opens robot "i"'s link and says its Hello; the time to open the link goes to "connect_ms",
// that of the Hello to "hello_ms".
std::unique_ptr<RobotClient> Connect(const World& world, const std::string& url,
                                     const std::filesystem::path& keystore, int i, int robots,
                                     const Pose2& start, double& connect_ms, double& hello_ms) {
  const RobotSpec spec;
  const std::string name = "robot" + std::to_string(i);
  const auto t0 = std::chrono::steady_clock::now();
  auto client = std::make_unique<RobotClient>(OpenLink(url, LinkFor(url, name, keystore)),
                                              std::chrono::seconds(60));
  connect_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  wire::HelloInfo hello;
  hello.robot_name = name;
  hello.spec = spec;
  hello.start_pose = start;
  hello.fleet_size = static_cast<uint32_t>(robots);
  hello.map_hint = world.geometry();
  hello.episode_seed = 1;
  const auto t1 = std::chrono::steady_clock::now();
  client->Hello(hello);
  hello_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t1).count();
  return client;
}

// Robot "i"'s rounds: scan (the others visible), observe "scans" times 0.2 s apart (a robot
// sends scans all the way to its goal; these are taken where it stands), meet, ask for a goal
// (timed), move there, report it reached, meet.
void RunRobot(const World& world, RobotClient& client, FleetSync& sync, int i, int robots,
              int rounds, int scans, RobotSamples& out) {
  const RobotSpec spec;
  std::mt19937_64 rng(static_cast<uint64_t>(i) + 1);
  for (int round = 0; round < rounds; ++round) {
    const double stamp = round * 10.0;
    std::vector<Disc> others;
    for (int j = 0; j < robots; ++j) {
      if (j != i) others.push_back({sync.PoseOf(j).position(), spec.radius});
    }
    const Pose2 pose = sync.PoseOf(i);
    const LaserScan scan = SimulateScan(world, pose, spec.lidar, others, rng);
    for (int k = 0; k < scans; ++k) client.Observe(stamp + 0.2 * k, pose, scan);
    sync.Arrive();
    const auto t0 = std::chrono::steady_clock::now();
    const wire::GoalInfo goal = client.RequestGoal(stamp + 0.2 * (scans - 1) + 0.1);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (round > 0) out.latencies_ms.push_back(ms);
    if (!goal.target) ++out.nulls;
    if (goal.target && world.IsFreeDisc(goal.target->position(), spec.radius)) {
      sync.Moved(i, *goal.target);
    }
    client.ReportOutcome(GoalStatus::kReached, stamp + 5.0);
    sync.Arrive();
  }
}

void Append(Row& row, const RobotSamples& robot) {
  row.latencies_ms.insert(row.latencies_ms.end(), robot.latencies_ms.begin(),
                          robot.latencies_ms.end());
  row.connect_ms.push_back(robot.connect_ms);
  row.hello_ms.push_back(robot.hello_ms);
  row.nulls += robot.nulls;
}

// The robots as threads of this process: a std::barrier, the poses under a mutex. The daemon's
// CPU time ("daemon_pid" > 0) is sampled at the end of round 0 and at the end.
class ThreadSync : public FleetSync {
 public:
  ThreadSync(std::vector<Pose2> poses, int daemon_pid)
      : poses_(std::move(poses)),
        barrier_(static_cast<std::ptrdiff_t>(poses_.size()), Completion{this, daemon_pid}) {}
  void Arrive() override { barrier_.arrive_and_wait(); }
  Pose2 PoseOf(int robot) override {
    std::lock_guard lock(mutex_);
    return poses_[robot];
  }
  void Moved(int robot, const Pose2& pose) override {
    std::lock_guard lock(mutex_);
    poses_[robot] = pose;
  }
  double cpu_at_start() const { return cpu_at_start_; }

 private:
  // Two phases a round; the end of phase 2 is the end of round 0.
  struct Completion {
    ThreadSync* self;
    int daemon_pid;
    void operator()() noexcept {
      if (++self->phase_ == 2 && daemon_pid > 0) self->cpu_at_start_ = CpuMs(daemon_pid);
    }
  };
  std::mutex mutex_;
  std::vector<Pose2> poses_;
  int phase_ = 0;
  double cpu_at_start_ = -1.0;
  std::barrier<Completion> barrier_;
};

// "daemon_pid" > 0: the daemon's CPU time is sampled after the first round and at the end.
// "keystore": for tls:// URLs, and dds:// ones with DDS Security, the keystore with an enclave
// per robot name.
Row RunFleet(const World& world, const std::string& url, int robots, int rounds, int scans,
             int daemon_pid, const std::filesystem::path& keystore) {
  const RobotSpec spec;
  const std::vector<Pose2> starts = soak::FleetStarts(world, robots, spec.radius);
  std::vector<std::unique_ptr<RobotClient>> clients;
  std::vector<RobotSamples> samples(robots);
  for (int i = 0; i < robots; ++i) {
    clients.push_back(Connect(world, url, keystore, i, robots, starts[i], samples[i].connect_ms,
                              samples[i].hello_ms));
  }
  ThreadSync sync(starts, daemon_pid);
  std::vector<std::thread> threads;
  for (int i = 0; i < robots; ++i) {
    threads.emplace_back(
        [&, i] { RunRobot(world, *clients[i], sync, i, robots, rounds, scans, samples[i]); });
  }
  for (std::thread& t : threads) t.join();
  const double cpu_at_end = daemon_pid > 0 ? CpuMs(daemon_pid) : -1.0;
  Row row;
  if (sync.cpu_at_start() >= 0.0 && cpu_at_end >= 0.0) {
    row.cpu_ms_per_round = (cpu_at_end - sync.cpu_at_start()) / (rounds - 1);
  }
  for (const RobotSamples& robot : samples) Append(row, robot);
  for (auto& c : clients) c->Bye("benchmark done");
  return row;
}

// The robots as processes of their own (each its own DDS participant and, with DDS Security,
// its own identity: Cyclone 0.10 allows one per process): a barrier and the poses in a shared
// file mapping. The benchmark's process takes part in the barrier too, to sample the daemon's
// CPU time at the end of round 0, and watches its children: one that exits fails the barrier
// for all.
class SharedSync : public FleetSync {
 public:
  // Creates "file" for "poses.size()" robots and the benchmark's process.
  static std::unique_ptr<SharedSync> Create(const std::filesystem::path& file,
                                            const std::vector<Pose2>& poses) {
    const int fd = ::open(file.c_str(), O_RDWR | O_CREAT | O_TRUNC, 0600);
    if (fd < 0 || ::ftruncate(fd, static_cast<off_t>(Bytes(poses.size()))) != 0) {
      throw std::runtime_error("cannot create " + file.string());
    }
    auto sync = std::unique_ptr<SharedSync>(new SharedSync(fd, poses.size()));
    pthread_mutexattr_t mutex_attr;
    pthread_mutexattr_init(&mutex_attr);
    pthread_mutexattr_setpshared(&mutex_attr, PTHREAD_PROCESS_SHARED);
    pthread_mutex_init(&sync->header_->mutex, &mutex_attr);
    pthread_mutexattr_destroy(&mutex_attr);
    pthread_condattr_t cond_attr;
    pthread_condattr_init(&cond_attr);
    pthread_condattr_setpshared(&cond_attr, PTHREAD_PROCESS_SHARED);
    pthread_condattr_setclock(&cond_attr, CLOCK_MONOTONIC);
    pthread_cond_init(&sync->header_->cond, &cond_attr);
    pthread_condattr_destroy(&cond_attr);
    sync->header_->robots = static_cast<int>(poses.size());
    sync->header_->parties = static_cast<int>(poses.size()) + 1;
    std::copy(poses.begin(), poses.end(), sync->poses_);
    return sync;
  }
  // Maps the "file" that Create made.
  static std::unique_ptr<SharedSync> Open(const std::filesystem::path& file, size_t robots) {
    const int fd = ::open(file.c_str(), O_RDWR);
    if (fd < 0) throw std::runtime_error("cannot open " + file.string());
    auto sync = std::unique_ptr<SharedSync>(new SharedSync(fd, robots));
    if (sync->header_->robots != static_cast<int>(robots)) {
      throw std::runtime_error(file.string() + ": another fleet size");
    }
    return sync;
  }
  ~SharedSync() override { ::munmap(base_, Bytes(robots_)); }
  SharedSync(const SharedSync&) = delete;
  SharedSync& operator=(const SharedSync&) = delete;

  // Waits for every party, up to "limit"; "healthy" is asked about once a second. False (and
  // the barrier failed for all) on a timeout, when "healthy" says no, or when another party
  // failed it.
  bool Arrive(std::chrono::seconds limit, const std::function<bool()>& healthy) {
    Header& h = *header_;
    pthread_mutex_lock(&h.mutex);
    const uint64_t generation = h.generation;
    bool ok = h.failed == 0;
    if (ok && ++h.arrived == h.parties) {
      h.arrived = 0;
      ++h.generation;
      pthread_cond_broadcast(&h.cond);
    }
    const auto deadline = std::chrono::steady_clock::now() + limit;
    while (ok && h.generation == generation) {
      timespec until{};
      clock_gettime(CLOCK_MONOTONIC, &until);
      until.tv_sec += 1;
      pthread_cond_timedwait(&h.cond, &h.mutex, &until);
      ok = h.failed == 0 && (h.generation != generation ||
                             (std::chrono::steady_clock::now() < deadline && healthy()));
    }
    if (!ok) {
      h.failed = 1;
      pthread_cond_broadcast(&h.cond);
    }
    pthread_mutex_unlock(&h.mutex);
    return ok;
  }
  void Arrive() override {
    // The first round waits for the last robot process to be welcomed.
    if (!Arrive(std::chrono::seconds(3600), [] { return true; })) {
      throw std::runtime_error("the fleet's barrier failed (another robot process ended?)");
    }
  }
  Pose2 PoseOf(int robot) override {
    pthread_mutex_lock(&header_->mutex);
    const Pose2 pose = poses_[robot];
    pthread_mutex_unlock(&header_->mutex);
    return pose;
  }
  void Moved(int robot, const Pose2& pose) override {
    pthread_mutex_lock(&header_->mutex);
    poses_[robot] = pose;
    pthread_mutex_unlock(&header_->mutex);
  }

 private:
  struct Header {
    pthread_mutex_t mutex;
    pthread_cond_t cond;
    int robots;
    int parties;
    int arrived;
    int failed;
    uint64_t generation;
  };
  static size_t Bytes(size_t robots) { return sizeof(Header) + robots * sizeof(Pose2); }
  SharedSync(int fd, size_t robots) : robots_(robots) {
    base_ = ::mmap(nullptr, Bytes(robots), PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
    ::close(fd);
    if (base_ == MAP_FAILED) throw std::runtime_error("mmap failed");
    header_ = static_cast<Header*>(base_);
    poses_ = reinterpret_cast<Pose2*>(static_cast<char*>(base_) + sizeof(Header));
  }
  size_t robots_;
  void* base_ = nullptr;
  Header* header_ = nullptr;
  Pose2* poses_ = nullptr;
};

// The arguments of a robot process, and the options that read them (--robot-process).
struct RobotProcessArgs {
  int index = -1;
  int robots = 0;
  std::string url;
  std::string keystore;
  std::string shared;
};

// A robot process (the benchmark run with --robot-process): connects, says its Hello, prints
// "welcomed", runs its rounds with the others at the shared barrier, then prints its samples as
// one JSON line.
int RobotProcess(const World& world, const RobotProcessArgs& args, int rounds, int scans) {
  try {
    auto sync = SharedSync::Open(args.shared, static_cast<size_t>(args.robots));
    RobotSamples samples;
    auto client = Connect(world, args.url, args.keystore, args.index, args.robots,
                          sync->PoseOf(args.index), samples.connect_ms, samples.hello_ms);
    std::printf("welcomed\n");
    std::fflush(stdout);
    RunRobot(world, *client, *sync, args.index, args.robots, rounds, scans, samples);
    client->Bye("benchmark done");
    const nlohmann::json out = {{"robot", args.index},
                                {"connect_ms", samples.connect_ms},
                                {"hello_ms", samples.hello_ms},
                                {"nulls", samples.nulls},
                                {"latencies_ms", samples.latencies_ms}};
    std::printf("%s\n", out.dump().c_str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "robot%d: %s\n", args.index, e.what());
    return 1;
  }
}

// The fleet as one process per robot: this program run with --robot-process; each prints its
// samples, gathered into the row. Their logs (stderr) go to "dir".
Row RunFleetOfProcesses(const World& world, const std::string& url, int robots, int rounds,
                        int scans, int daemon_pid, const std::filesystem::path& keystore,
                        const std::filesystem::path& dir, const std::string& world_name) {
  const RobotSpec spec;
  const std::filesystem::path shared = dir / ("fleet-" + std::to_string(robots) + ".shm");
  auto sync = SharedSync::Create(shared, soak::FleetStarts(world, robots, spec.radius));
  const std::string self = std::filesystem::read_symlink("/proc/self/exe").string();
  std::vector<std::unique_ptr<testing::ChildProcess>> children;
  const auto started = std::chrono::steady_clock::now();
  for (int i = 0; i < robots; ++i) {
    children.push_back(std::make_unique<testing::ChildProcess>(
        self,
        std::vector<std::string>{
            "--robot-process", std::to_string(i), "--fleet-size", std::to_string(robots), "--url",
            url, "--keystore", keystore.string(), "--shared", shared.string(), "--rounds",
            std::to_string(rounds), "--scans", std::to_string(scans), "--world", world_name},
        dir / ("robot" + std::to_string(i) + ".log")));
    // One robot after the other, each once the one before is welcomed (as the threads of
    // RunFleet connect): 64 participants discovering each other at once, each pair with its
    // authentication handshake under DDS Security, took longer than vorexd's 10 s discovery
    // timeout for some robot on the 2-core development machine, which then refused its Hello.
    const std::optional<std::string> welcomed = children.back()->ReadLine(std::chrono::minutes(10));
    if (welcomed != "welcomed") {
      children.back()->Wait();
      throw std::runtime_error("robot" + std::to_string(i) + " was not welcomed\n" +
                               children.back()->Log());
    }
    std::fprintf(stderr, "robot%d of %d welcomed, %.1f s after the first started\n", i, robots,
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count());
  }
  const auto healthy = [&] {
    return std::all_of(children.begin(), children.end(), [](auto& c) { return c->Running(); });
  };
  const auto fail = [&](const std::string& why) {
    std::string logs;
    for (auto& c : children) {
      if (!c->Running()) logs += c->Log();
    }
    throw std::runtime_error(why + "\n" + logs);
  };
  // Registration (and, over DDS, discovery and the security handshakes) may take a while.
  double cpu_at_start = -1.0;
  for (int phase = 1; phase <= 2 * rounds; ++phase) {
    if (!sync->Arrive(std::chrono::seconds(3600), healthy)) fail("a robot process failed");
    if (phase == 2 && daemon_pid > 0) cpu_at_start = CpuMs(daemon_pid);
  }
  const double cpu_at_end = daemon_pid > 0 ? CpuMs(daemon_pid) : -1.0;
  Row row;
  if (cpu_at_start >= 0.0 && cpu_at_end >= 0.0) {
    row.cpu_ms_per_round = (cpu_at_end - cpu_at_start) / (rounds - 1);
  }
  for (auto& child : children) {
    const std::optional<std::string> line = child->ReadLine(std::chrono::seconds(60));
    if (!line || child->Wait() != 0) fail("a robot process did not report");
    const nlohmann::json in = nlohmann::json::parse(*line);
    RobotSamples robot;
    robot.connect_ms = in.at("connect_ms").get<double>();
    robot.hello_ms = in.at("hello_ms").get<double>();
    robot.nulls = in.at("nulls").get<int>();
    robot.latencies_ms = in.at("latencies_ms").get<std::vector<double>>();
    Append(row, robot);
  }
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
                 "tcp, tls (TCP with mutual TLS), dds, sdds (DDS Security; more than one robot: "
                 "one process per robot)")
      ->capture_default_str();
  app.add_option("--robots", robots, "Fleet sizes")->capture_default_str();
  app.add_option("--rounds", rounds, "Decision rounds per fleet")
      ->check(CLI::Range(2, 10000))
      ->capture_default_str();
  int scans = 1;
  app.add_option("--scans", scans,
                 "Scans each robot sends per round before it asks, 0.2 s apart (a robot sends "
                 "scans as it drives; 1: only the one it takes at its goal)")
      ->check(CLI::Range(1, 24))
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
  bool processes = false;
  app.add_flag("--processes", processes,
               "Run each robot in a process of its own (sdds fleets of more than one always do)");
  // A robot process of a --processes fleet (this program runs itself with these).
  RobotProcessArgs robot;
  app.add_option("--robot-process", robot.index)->group("");
  app.add_option("--fleet-size", robot.robots)->group("");
  app.add_option("--url", robot.url)->group("");
  app.add_option("--keystore", robot.keystore)->group("");
  app.add_option("--shared", robot.shared)->group("");
  CLI11_PARSE(app, argc, argv);
  if (robot.index >= 0) return RobotProcess(MakeWorld(world_name), robot, rounds, scans);
  if (server_pid > 0 && server.empty()) {
    std::fprintf(stderr, "--server-pid: needs --server\n");
    return 2;
  }

  const World world = MakeWorld(world_name);
  testing::TempDir dir("roundtrip");
  std::printf("%-9s %-6s %-6s %-10s %6s %9s %9s %9s %9s %7s %12s %9s %11s %9s\n", "transport",
              "robots", "procs", "strategy", "rounds", "p50 ms", "p90 ms", "p99 ms", "max ms",
              "no-goal", "cpu ms/round", "peak MiB", "connect ms", "hello ms");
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
      std::vector<std::string> flags = {"--strategy", strategy, "--log-level", "warn",
                                        "--max-robots", std::to_string(std::max(count, 64)),
                                        // Robot processes start one after the other (minutes at
                                        // 64 secure ones), the first waiting for the last.
                                        "--silence-timeout", "1800"};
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
      // Cyclone DDS 0.10: one DDS Security identity per process, so a secure fleet of more than
      // one robot is one process per robot.
      const bool own_processes = processes || (transport == "sdds" && count > 1);
      const std::filesystem::path robot_keys =
          transport == "dds" ? std::filesystem::path() : keystore;
      Row row;
      try {
        row = own_processes ? RunFleetOfProcesses(world, url, count, rounds, scans, pid, robot_keys,
                                                  dir.path(), world_name)
                            : RunFleet(world, url, count, rounds, scans, pid, robot_keys);
      } catch (const std::exception& e) {
        std::printf("%-9s %-6d failed: %s\n", transport.c_str(), count, e.what());
        std::fflush(stdout);
        if (daemon) daemon->Stop();
        continue;
      }
      const double peak = pid > 0 ? PeakRssMiB(pid) : -1.0;
      std::printf(
          "%-9s %-6d %-6d %-10s %6d %9.3f %9.3f %9.3f %9.3f %7d %12.1f %9.1f %11.3f %9.1f\n",
          transport.c_str(), count, own_processes ? count : 1, strategy.c_str(), rounds,
          Percentile(row.latencies_ms, 0.5), Percentile(row.latencies_ms, 0.9),
          Percentile(row.latencies_ms, 0.99),
          row.latencies_ms.empty()
              ? 0.0
              : *std::max_element(row.latencies_ms.begin(), row.latencies_ms.end()),
          row.nulls, row.cpu_ms_per_round, peak, Percentile(row.connect_ms, 0.5),
          Percentile(row.hello_ms, 0.5));
      std::fflush(stdout);
      if (daemon) daemon->Stop();
    }
  }
  return 0;
}
