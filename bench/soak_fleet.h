#pragma once
// The soak: a simulated fleet against one running vorexd for a set wall-clock time, episode
// after episode, sampling the daemon's resident memory and the goal-request round trip per
// interval. Used by bench/soak_bench.cc (64 robots, 30 minutes, the README's figures) and
// tests/soak_test.cc (a few robots, under a minute, loose bounds only). Header-only, so that
// the test does not depend on the benchmarks being built.
//
// Each robot has its own connection (RobotClient) and thread. A round: every robot scans its
// surroundings (ray-cast in the world, the other robots visible), sends the observation, then
// all ask for their goals at once (vorexd's sync schedule answers when the last request is in,
// so a round trip includes the round's decision for the whole fleet); a robot with a target in
// free space is moved there (teleported: the soak measures the server, not the driving) and
// reports it reached. After "rounds_per_episode" rounds the fleet reports the episode and says
// Bye, and a new episode starts with fresh connections: the daemon opens, stores and closes
// episodes for the whole run.

#include <algorithm>
#include <atomic>
#include <barrier>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <fstream>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "client/robot_client.h"
#include "client/robot_link.h"
#include "core/pose.h"
#include "sim/lidar.h"
#include "sim/world.h"

namespace vorex::soak {

// One interval of the soak.
struct SoakInterval {
  double end_s = 0.0;     // [s] since the soak began
  int64_t rss_kb = -1;    // the daemon's VmRSS at the interval's end [KiB]; -1: not sampled
  int64_t goals = 0;      // goals received in the interval
  int64_t no_target = 0;  // of which without a target
  int64_t episodes = 0;   // episodes begun in the interval
  double p50_ms = 0.0;    // goal-request round trip of the interval's requests [ms]
  double p99_ms = 0.0;
  double max_ms = 0.0;
};

struct SoakOptions {
  std::string url;  // the vorexd to soak: tcp://HOST:PORT or dds://DOMAIN
  LinkOptions link;
  int daemon_pid = 0;  // whose VmRSS is sampled; 0: not sampled
  int robots = 64;
  std::chrono::seconds duration{1800};  // wall-clock time of the soak
  std::chrono::seconds interval{60};    // one row per interval
  int rounds_per_episode = 40;
  std::chrono::milliseconds answer_timeout{60000};  // per answer from the server
  // Called with each interval as it closes (from the sampling thread); may be empty.
  std::function<void(const SoakInterval&)> on_interval;
};

struct SoakReport {
  std::vector<SoakInterval> intervals;
  int64_t goals = 0;
  int64_t episodes = 0;
  int64_t errors = 0;       // exceptions from the robots' sessions (ServerError, LinkError)
  std::string first_error;  // the first of them, for the log
};

// The daemon's resident set [KiB] from /proc/PID/status, or -1 when it cannot be read.
inline int64_t ResidentKiB(int pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stoll(line.substr(6));
  }
  return -1;
}

// The "p" quantile (0..1) of "v" by the nearest rank; 0 for no values.
inline double Quantile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(p * static_cast<double>(v.size())));
  return v[k];
}

// Start poses in free space, at least 0.6 m apart: the simulator's own cluster where the world
// has room for one, else spread over the world. Throws std::runtime_error without room.
inline std::vector<Pose2> FleetStarts(const World& world, int robots, double radius) {
  try {
    return world.SampleStarts(robots, radius, 11);
  } catch (const std::runtime_error&) {
  }
  std::mt19937_64 rng(11);
  const GridGeometry& g = world.geometry();
  std::uniform_real_distribution<double> ux(g.origin().x, g.max_corner().x);
  std::uniform_real_distribution<double> uy(g.origin().y, g.max_corner().y);
  std::vector<Pose2> starts;
  for (int attempt = 0; attempt < 1000000 && static_cast<int>(starts.size()) < robots; ++attempt) {
    const Point2 p{ux(rng), uy(rng)};
    if (!world.IsFreeDisc(p, 0.3)) continue;
    bool apart = true;
    for (const Pose2& o : starts) apart = apart && Distance(o.position(), p) >= 0.6;
    if (apart) starts.push_back({p.x, p.y, 0.0});
  }
  if (static_cast<int>(starts.size()) < robots) throw std::runtime_error("no room for the fleet");
  return starts;
}

namespace internal {

// What the robot threads and the sampler share.
class Tally {
 public:
  void Goal(double ms, bool has_target) {
    std::lock_guard lock(mutex_);
    latencies_ms_.push_back(ms);
    ++goals_;
    if (!has_target) ++no_target_;
  }
  void Episode() {
    std::lock_guard lock(mutex_);
    ++episodes_;
    ++report_.episodes;
  }
  void Error(const std::string& what) {
    std::lock_guard lock(mutex_);
    if (report_.errors++ == 0) report_.first_error = what;
  }
  // Closes the current interval; returns it.
  SoakInterval Sample(double end_s, int daemon_pid) {
    std::lock_guard lock(mutex_);
    SoakInterval row;
    row.end_s = end_s;
    row.rss_kb = daemon_pid > 0 ? ResidentKiB(daemon_pid) : -1;
    row.goals = goals_;
    row.no_target = no_target_;
    row.episodes = episodes_;
    row.p50_ms = Quantile(latencies_ms_, 0.5);
    row.p99_ms = Quantile(latencies_ms_, 0.99);
    row.max_ms =
        latencies_ms_.empty() ? 0.0 : *std::max_element(latencies_ms_.begin(), latencies_ms_.end());
    report_.intervals.push_back(row);
    report_.goals += goals_;
    latencies_ms_.clear();
    goals_ = no_target_ = episodes_ = 0;
    return row;
  }
  SoakReport Take() {
    std::lock_guard lock(mutex_);
    return report_;
  }

 private:
  std::mutex mutex_;
  std::vector<double> latencies_ms_;
  int64_t goals_ = 0, no_target_ = 0, episodes_ = 0;
  SoakReport report_;
};

// One episode: registers the fleet, runs rounds until "rounds" or "deadline", says Bye. Returns
// false when it could not register the fleet (the error is tallied).
inline bool RunEpisode(const World& world, const SoakOptions& o, uint64_t episode_seed,
                       std::chrono::steady_clock::time_point deadline, Tally& tally) {
  const RobotSpec spec;
  std::vector<Pose2> poses = FleetStarts(world, o.robots, spec.radius);
  std::vector<std::unique_ptr<RobotClient>> clients;
  try {
    for (int i = 0; i < o.robots; ++i) {
      clients.push_back(std::make_unique<RobotClient>(OpenLink(o.url, o.link), o.answer_timeout));
      wire::HelloInfo hello;
      hello.robot_name = "robot" + std::to_string(i);
      hello.spec = spec;
      hello.start_pose = poses[i];
      hello.fleet_size = static_cast<uint32_t>(o.robots);
      hello.map_hint = world.geometry();
      hello.episode_seed = episode_seed;
      clients.back()->Hello(hello);
    }
  } catch (const std::exception& e) {
    tally.Error(std::string("registering: ") + e.what());
    for (auto& c : clients) c->Bye("soak: registration failed");
    return false;
  }
  tally.Episode();

  std::mutex poses_mutex;
  // Whether the fleet stops before the next round: decided once per barrier phase, so every
  // robot takes the same decision (a robot that left alone would hold the sync round up).
  std::atomic<bool> stop{false};
  const auto decide = [&]() noexcept { stop = std::chrono::steady_clock::now() >= deadline; };
  std::barrier sync(o.robots, decide);
  std::vector<std::thread> threads;
  for (int i = 0; i < o.robots; ++i) {
    threads.emplace_back([&, i] {
      std::mt19937_64 rng(episode_seed * 1000 + static_cast<uint64_t>(i));
      RobotClient& client = *clients[i];
      try {
        for (int round = 0; round < o.rounds_per_episode; ++round) {
          sync.arrive_and_wait();
          if (stop) break;
          const double stamp = round * 10.0;
          std::vector<Disc> others;
          Pose2 pose;
          {
            std::lock_guard lock(poses_mutex);
            for (int j = 0; j < o.robots; ++j) {
              if (j != i) others.push_back({poses[j].position(), spec.radius});
            }
            pose = poses[i];
          }
          client.Observe(stamp, pose, SimulateScan(world, pose, spec.lidar, others, rng));
          sync.arrive_and_wait();  // every observation is out before any request
          const auto t0 = std::chrono::steady_clock::now();
          const wire::GoalInfo goal = client.RequestGoal(stamp + 0.1);
          const auto t1 = std::chrono::steady_clock::now();
          tally.Goal(std::chrono::duration<double, std::milli>(t1 - t0).count(),
                     goal.target.has_value());
          if (goal.target && world.IsFreeDisc(goal.target->position(), spec.radius)) {
            std::lock_guard lock(poses_mutex);
            poses[i] = *goal.target;
          }
          client.ReportOutcome(GoalStatus::kReached, stamp + 5.0);
        }
      } catch (const std::exception& e) {
        tally.Error("robot" + std::to_string(i) + ": " + e.what());
      }
      sync.arrive_and_drop();  // the others go on without it, as the server does
    });
  }
  for (std::thread& t : threads) t.join();
  wire::EpisodeReport report;
  report.set_end(wire::EpisodeReport::STEP_CAP);
  report.set_steps(static_cast<uint32_t>(o.rounds_per_episode));
  try {
    clients.front()->Report(report);
  } catch (const std::exception& e) {
    tally.Error(std::string("reporting: ") + e.what());
  }
  for (auto& c : clients) c->Bye("soak: episode done");
  return true;
}

}  // namespace internal

// Runs the soak; returns one row per interval (the last one possibly shorter). Throws
// std::runtime_error when the world has no room for the fleet.
inline SoakReport RunSoak(const World& world, const SoakOptions& o) {
  internal::Tally tally;
  const auto start = std::chrono::steady_clock::now();
  const auto deadline = start + o.duration;
  const auto seconds_since_start = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };

  bool done = false;
  std::mutex done_mutex;
  std::condition_variable done_changed;
  std::thread sampler([&] {
    std::unique_lock lock(done_mutex);
    auto next = start + o.interval;
    while (!done_changed.wait_until(lock, next, [&] { return done; })) {
      lock.unlock();
      const SoakInterval row = tally.Sample(seconds_since_start(), o.daemon_pid);
      if (o.on_interval) o.on_interval(row);
      lock.lock();
      next += o.interval;
    }
  });

  int failed_in_a_row = 0;
  for (uint64_t seed = 1; std::chrono::steady_clock::now() < deadline; ++seed) {
    if (internal::RunEpisode(world, o, seed, deadline, tally)) {
      failed_in_a_row = 0;
    } else if (++failed_in_a_row == 3) {
      break;  // the daemon refuses the fleet: nothing more to measure
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(500));
    }
    // The daemon closes an episode when its last robot has left; the next fleet's Hellos come
    // on new connections and must not overtake the last Bye into the old episode.
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  {
    std::lock_guard lock(done_mutex);
    done = true;
  }
  done_changed.notify_all();
  sampler.join();
  const SoakInterval last = tally.Sample(seconds_since_start(), o.daemon_pid);
  if (o.on_interval && last.goals > 0) o.on_interval(last);
  SoakReport report = tally.Take();
  // A last interval shorter than a second holds only the final Byes: fold it away if empty.
  if (report.intervals.size() > 1 && report.intervals.back().goals == 0 &&
      report.intervals.back().end_s - report.intervals[report.intervals.size() - 2].end_s < 1.0) {
    report.intervals.pop_back();
  }
  return report;
}

}  // namespace vorex::soak
