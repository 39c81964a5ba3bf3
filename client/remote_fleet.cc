#include "client/remote_fleet.h"

#include <stdexcept>
#include <thread>

namespace vorex {

RemoteFleet::RemoteFleet(RemoteFleetOptions options) : options_(std::move(options)) {}

RemoteFleet::~RemoteFleet() {
  for (auto& [id, client] : clients_) {
    if (client) client->Bye("fleet done");
  }
}

RobotClient& RemoteFleet::Client(RobotId robot) {
  for (auto& [id, client] : clients_) {
    if (id == robot && client) return *client;
  }
  throw std::out_of_range("no connected robot with id " + ToString(robot));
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

RobotId RemoteFleet::Register(const RobotHello& hello) {
  const std::string name = options_.name_prefix + hello.name;
  LinkOptions link = options_.link;
  link.tls.cert = WithRobot(link.tls.cert, name);
  link.tls.key = WithRobot(link.tls.key, name);
  link.dds_enclave = WithRobot(link.dds_enclave, name);
  auto client = std::make_unique<RobotClient>(OpenLink(options_.url, link), options_.timeout);
  if (options_.log) client->SetLog(options_.log);
  wire::HelloInfo info;
  info.fleet_token = options_.fleet_token;
  info.robot_name = name;
  info.spec = hello.spec;
  info.start_pose = hello.start_pose;
  info.fleet_size = options_.fleet_size;
  info.map_hint = options_.map_hint;
  info.episode_seed = options_.episode_seed;
  const wire::WelcomeInfo welcome = client->Hello(info);
  run_id_ = welcome.run_id;
  episode_id_ = welcome.episode_id;
  strategy_ = welcome.strategy;
  clients_.emplace_back(welcome.robot, std::move(client));
  return welcome.robot;
}

void RemoteFleet::Observe(RobotId robot, double stamp_s, const Pose2& pose, const LaserScan& scan) {
  Client(robot).Observe(stamp_s, pose, scan);
}

std::vector<GoalReply> RemoteFleet::RequestGoals(std::span<const RobotId> robots, double stamp_s) {
  for (RobotId id : robots) Client(id).SendGoalRequest(stamp_s);
  std::vector<wire::GoalInfo> goals(robots.size());
  std::vector<size_t> waiting(robots.size());
  for (size_t k = 0; k < waiting.size(); ++k) waiting[k] = k;
  for (;;) {
    for (size_t k : waiting) goals[k] = Client(robots[k]).AwaitGoal();
    // An operator paused the episode: the robots wait (the simulated clock stands still) and
    // ask again together, so that a sync round can form once it is resumed.
    std::vector<size_t> paused;
    for (size_t k : waiting) {
      if (!goals[k].target && goals[k].no_target == NoTargetReason::kPaused) paused.push_back(k);
    }
    if (paused.empty()) break;
    std::this_thread::sleep_for(options_.paused_poll);
    for (size_t k : paused) Client(robots[k]).SendGoalRequest(stamp_s);
    waiting = std::move(paused);
  }
  std::vector<GoalReply> replies;
  for (size_t k = 0; k < robots.size(); ++k) {
    const wire::GoalInfo& goal = goals[k];
    GoalReply reply;
    reply.robot = robots[k];
    reply.step = goal.step;
    if (goal.target) reply.target = goal.target->position();
    reply.no_target = goal.no_target;
    replies.push_back(reply);
  }
  return replies;
}

void RemoteFleet::ReportOutcome(RobotId robot, GoalStatus status, double stamp_s) {
  Client(robot).ReportOutcome(status, stamp_s);
}

void RemoteFleet::Leave(RobotId robot) {
  for (auto& [id, client] : clients_) {
    if (id == robot && client) {
      client->Bye("leaving");
      client.reset();
    }
  }
}

void RemoteFleet::Finish(const wire::EpisodeReport& report) {
  for (auto& [id, client] : clients_) {
    if (client) {
      client->Report(report);
      break;
    }
  }
  for (auto& [id, client] : clients_) {
    if (client) client->Bye("episode done");
    client.reset();
  }
}

}  // namespace vorex
