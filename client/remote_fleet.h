#pragma once
// The simulated fleet's side of the wire: a DecisionService whose robots each have their own
// RobotClient (their own TCP connection or DDS participant), as a real fleet would. The
// episode runner (sim/episode_runner.h) drives it exactly as it drives the in-process
// coordinator, so `vorex fleet` and `vorex sim` run the same episode.

#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "client/decision_service.h"
#include "client/robot_client.h"
#include "core/grid_geometry.h"

namespace vorex {

struct RemoteFleetOptions {
  std::string url;  // "tcp://HOST:PORT", "tls://HOST:PORT" or "dds://DOMAIN" (see OpenLink)
  // link.tls and link.dds_enclave: "{robot}" in their paths stands for each robot's name (its
  // certificate's CN).
  LinkOptions link;
  std::string fleet_token;               // vorexd --token; empty for a loopback server without one
  uint32_t fleet_size = 0;               // the robots that will register (Hello.fleet_size)
  std::optional<GridGeometry> map_hint;  // the world's extent (Hello.map_hint)
  uint64_t episode_seed = 0;             // Hello.episode_seed
  std::string name_prefix;               // before each robot's name (RobotHello::name)
  std::chrono::milliseconds timeout{60000};  // per answer
  // While an operator has the episode paused (Goal without target, reason PAUSED), the robots
  // ask again after this pause, all together, until they are given something else.
  std::chrono::milliseconds paused_poll{200};
  // Each robot's session log (RobotClient::SetLog); default: nowhere.
  std::function<void(const std::string&)> log;
  // When a robot's link fails (the server died, the network dropped; not the server's Bye),
  // every robot reconnects with its name and the call goes on, for this long at most: a
  // restarted vorexd that resumes the episode (vorexd --resume-grace) takes each robot back
  // at its place, and a goal request in flight is asked again (the server sends the Goal it
  // had decided, if it had). Zero: no reconnecting, the LinkError is thrown.
  std::chrono::milliseconds reconnect_timeout{0};
};

class RemoteFleet final : public DecisionService {
 public:
  explicit RemoteFleet(RemoteFleetOptions options);
  ~RemoteFleet() override;

  // Opens the robot's link and registers it. Throws LinkError or ServerError.
  RobotId Register(const RobotHello& hello) override;
  void Observe(RobotId robot, double stamp_s, const Pose2& pose, const LaserScan& scan) override;
  // Sends every robot's request first, then collects the goals: the server's sync round
  // needs all of them before it answers any. Goals without target for PAUSED are not
  // returned: those robots ask again (RemoteFleetOptions::paused_poll) until resumed.
  std::vector<GoalReply> RequestGoals(std::span<const RobotId> robots, double stamp_s) override;
  void ReportOutcome(RobotId robot, GoalStatus status, double stamp_s) override;
  void Leave(RobotId robot) override;
  // An odom robot's latest MapAlignment from the server (none: aligned false).
  OdomAlignment alignment(RobotId robot) const override;

  // Sends the episode's summary (from the first robot still connected), then says Bye for
  // every robot.
  void Finish(const wire::EpisodeReport& report);

  // The run and episode the server stored the fleet's episode under (from the Welcome).
  uint64_t run_id() const { return run_id_; }
  uint64_t episode_id() const { return episode_id_; }
  // The strategy the server decides with (from the Welcome).
  const std::string& strategy() const { return strategy_; }
  // How often the fleet reconnected after a link failure.
  int reconnects() const { return reconnects_; }

 private:
  struct Robot {
    RobotId id;
    wire::HelloInfo hello;
    std::unique_ptr<RobotClient> client;  // null once it left
    // Its latest observation, sent again after it reconnects (a restarted server's map may be
    // older than what the robot saw last).
    std::optional<wire::ObservationInfo> last_observation;
  };
  RobotClient& Client(RobotId robot);
  // Opens a link for "hello" and registers, returning the client and its Welcome.
  std::pair<std::unique_ptr<RobotClient>, wire::WelcomeInfo> Connect(const wire::HelloInfo& hello);
  // Called in the handler of "failure": rethrows it when there is no reconnecting
  // (RemoteFleetOptions::reconnect_timeout zero) or it is not a link failure (SessionEnded);
  // else reconnects every robot whose link the server lost to the same episode, retrying
  // until "give_up", and throws LinkError when the server does not take a robot back into the
  // same episode with the same id.
  void Reconnect(const LinkError& failure, std::chrono::steady_clock::time_point give_up);
  // Runs "call", reconnecting (Reconnect) and running it again after a link failure.
  template <typename F>
  auto Retrying(F&& call);

  RemoteFleetOptions options_;
  std::vector<Robot> robots_;
  int reconnects_ = 0;
  uint64_t run_id_ = 0;
  uint64_t episode_id_ = 0;
  std::string strategy_;
};

}  // namespace vorex
