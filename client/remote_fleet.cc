#include "client/remote_fleet.h"

#include <stdexcept>
#include <thread>

namespace vorex {

RemoteFleet::RemoteFleet(RemoteFleetOptions options) : options_(std::move(options)) {}

RemoteFleet::~RemoteFleet() {
  for (Robot& robot : robots_) {
    if (robot.client) robot.client->Bye("fleet done");
  }
}

RobotClient& RemoteFleet::Client(RobotId id) {
  for (Robot& robot : robots_) {
    if (robot.id == id && robot.client) return *robot.client;
  }
  throw std::out_of_range("no connected robot with id " + ToString(id));
}

namespace {

std::string WithRobot(std::string path, const std::string& robot) {
  for (size_t at = path.find("{robot}"); at != std::string::npos; at = path.find("{robot}", at)) {
    path.replace(at, 7, robot);
    at += robot.size();
  }
  return path;
}

}  // namespace

std::pair<std::unique_ptr<RobotClient>, wire::WelcomeInfo> RemoteFleet::Connect(
    const wire::HelloInfo& hello) {
  // Each robot's own identity: "{robot}" in the TLS and DDS Security paths is its name.
  LinkOptions link = options_.link;
  link.tls.cert = WithRobot(link.tls.cert, hello.robot_name);
  link.tls.key = WithRobot(link.tls.key, hello.robot_name);
  link.dds_enclave = WithRobot(link.dds_enclave, hello.robot_name);
  auto client = std::make_unique<RobotClient>(OpenLink(options_.url, link), options_.timeout);
  if (options_.log) client->SetLog(options_.log);
  wire::WelcomeInfo welcome = client->Hello(hello);
  return {std::move(client), std::move(welcome)};
}

namespace {

// The server took a robot back, but not at its place: reconnecting cannot mend that.
class NotResumed : public LinkError {
 public:
  using LinkError::LinkError;
};

}  // namespace

void RemoteFleet::Reconnect(const LinkError& failure,
                            std::chrono::steady_clock::time_point give_up) {
  if (options_.reconnect_timeout <= std::chrono::milliseconds::zero() ||
      dynamic_cast<const SessionEnded*>(&failure) != nullptr ||
      dynamic_cast<const NotResumed*>(&failure) != nullptr) {
    throw;
  }
  if (options_.log) {
    options_.log(std::string("link lost (") + failure.what() + "); reconnecting for up to " +
                 std::to_string(options_.reconnect_timeout.count()) + " ms");
  }
  // Each robot says Hello on a new link while its old one is still open: a server that still
  // has the old one (only another robot's link failed) refuses the name (ALREADY_REGISTERED)
  // and the old link stays; a server that lost it (it died and was restarted, and resumed the
  // episode) takes the robot back at its place, and the old link is dropped.
  int back = 0;
  for (Robot& robot : robots_) {
    if (!robot.client) continue;
    std::chrono::milliseconds pause(100);
    for (;;) {
      try {
        auto [client, welcome] = Connect(robot.hello);
        if (welcome.robot != robot.id || welcome.episode_id != episode_id_) {
          throw NotResumed(options_.url + ": the server did not take robot \"" +
                           robot.hello.robot_name + "\" back into episode " +
                           std::to_string(episode_id_) + " as robot " + ToString(robot.id) +
                           " (it answered robot " + ToString(welcome.robot) + " of episode " +
                           std::to_string(welcome.episode_id) + ")");
        }
        robot.client = std::move(client);
        if (robot.last_observation) {
          const wire::ObservationInfo& o = *robot.last_observation;
          robot.client->Observe(o.stamp_s, o.pose, o.scan);
        }
        ++back;
        break;
      } catch (const ServerError& e) {
        if (e.code == wire::Error::ALREADY_REGISTERED) break;  // its link is alive
        if (std::chrono::steady_clock::now() + pause >= give_up) throw;
      } catch (const SessionEnded&) {
        throw;
      } catch (const NotResumed&) {
        throw;
      } catch (const LinkError&) {
        if (std::chrono::steady_clock::now() + pause >= give_up) throw;
      }
      std::this_thread::sleep_for(pause);
      pause = std::min<std::chrono::milliseconds>(pause * 2, std::chrono::seconds(1));
    }
  }
  ++reconnects_;
  if (options_.log) options_.log("reconnected " + std::to_string(back) + " robot(s)");
}

template <typename F>
auto RemoteFleet::Retrying(F&& call) {
  std::optional<std::chrono::steady_clock::time_point> give_up;
  for (;;) {
    try {
      return call();
    } catch (const LinkError& e) {
      const auto now = std::chrono::steady_clock::now();
      if (!give_up) give_up = now + options_.reconnect_timeout;
      if (now >= *give_up) throw;
      Reconnect(e, *give_up);
    }
  }
}

RobotId RemoteFleet::Register(const RobotHello& hello) {
  wire::HelloInfo info;
  info.fleet_token = options_.fleet_token;
  info.robot_name = options_.name_prefix + hello.name;
  info.spec = hello.spec;
  info.start_pose = hello.start_pose;
  info.fleet_size = options_.fleet_size;
  info.map_hint = options_.map_hint;
  info.episode_seed = options_.episode_seed;
  auto [client, welcome] = Connect(info);
  run_id_ = welcome.run_id;
  episode_id_ = welcome.episode_id;
  strategy_ = welcome.strategy;
  robots_.push_back({welcome.robot, std::move(info), std::move(client), std::nullopt});
  return welcome.robot;
}

void RemoteFleet::Observe(RobotId id, double stamp_s, const Pose2& pose, const LaserScan& scan) {
  if (options_.reconnect_timeout > std::chrono::milliseconds::zero()) {
    for (Robot& robot : robots_) {
      if (robot.id == id) robot.last_observation = wire::ObservationInfo{id, stamp_s, pose, scan};
    }
  }
  Retrying([&] { Client(id).Observe(stamp_s, pose, scan); });
}

std::vector<GoalReply> RemoteFleet::RequestGoals(std::span<const RobotId> robots, double stamp_s) {
  std::vector<wire::GoalInfo> goals(robots.size());
  std::vector<size_t> waiting(robots.size());
  for (size_t k = 0; k < waiting.size(); ++k) waiting[k] = k;
  // Sends the requests of the robots still waiting, then collects their goals one by one; a
  // link failure reconnects and asks again for those not answered yet.
  const auto collect = [&] {
    Retrying([&] {
      for (size_t k : waiting) Client(robots[k]).SendGoalRequest(stamp_s);
      while (!waiting.empty()) {
        goals[waiting.front()] = Client(robots[waiting.front()]).AwaitGoal();
        waiting.erase(waiting.begin());
      }
    });
  };
  collect();
  for (;;) {
    // An operator paused the episode: the robots wait (the simulated clock stands still) and
    // ask again together, so that a sync round can form once it is resumed.
    for (size_t k = 0; k < robots.size(); ++k) {
      if (!goals[k].target && goals[k].no_target == NoTargetReason::kPaused) waiting.push_back(k);
    }
    if (waiting.empty()) break;
    std::this_thread::sleep_for(options_.paused_poll);
    collect();
  }
  std::vector<GoalReply> replies;
  for (size_t k = 0; k < robots.size(); ++k) {
    const wire::GoalInfo& goal = goals[k];
    GoalReply reply;
    reply.robot = robots[k];
    reply.step = goal.step;
    if (goal.target) reply.target = goal.target->position();
    reply.no_target = goal.no_target;
    reply.frame = goal.frame;
    if (goal.odom_target) reply.odom_target = goal.odom_target->position();
    replies.push_back(reply);
  }
  return replies;
}

OdomAlignment RemoteFleet::alignment(RobotId id) const {
  for (const Robot& robot : robots_) {
    if (robot.id == id && robot.client && robot.client->alignment()) {
      return robot.client->alignment()->alignment;
    }
  }
  return {};
}

void RemoteFleet::ReportOutcome(RobotId robot, GoalStatus status, double stamp_s) {
  Retrying([&] { Client(robot).ReportOutcome(status, stamp_s); });
}

void RemoteFleet::Leave(RobotId id) {
  for (auto it = robots_.begin(); it != robots_.end(); ++it) {
    if (it->id == id) {
      if (it->client) it->client->Bye("leaving");
      robots_.erase(it);  // not reconnected after a link failure
      return;
    }
  }
}

void RemoteFleet::Finish(const wire::EpisodeReport& report) {
  Retrying([&] {
    for (Robot& robot : robots_) {
      if (robot.client) {
        robot.client->Report(report);
        break;
      }
    }
  });
  for (Robot& robot : robots_) {
    if (robot.client) robot.client->Bye("episode done");
    robot.client.reset();
  }
}

}  // namespace vorex
