#pragma once
// vorexd's live view: a WebSocket server speaking the Foxglove WebSocket protocol (subprotocol
// "foxglove.websocket.v1"), so that Foxglove Studio, Lichtblick and PlotJuggler show a running
// daemon's episode with no ROS installed. It is the hub's LiveView (server/decision_hub.h):
// what the hub receives and decides is published on the topics of the MCAP export
// (proto/ros2_messages.h), with the same CDR payloads (encoding "cdr", schemaEncoding
// "ros2msg"):
//
//   /map               nav_msgs/msg/OccupancyGrid          after a round, at most every
//                                                           "map_interval_s"; at the episode's end
//   /vorex/metrics     vorex_msgs/msg/ExplorationMetrics   after every round, at the end
//   /tf                tf2_msgs/msg/TFMessage              map -> <robot>/base_link, per scan
//   /<robot>/pose      geometry_msgs/msg/PoseStamped       per observation
//   /<robot>/scan      sensor_msgs/msg/LaserScan           per observation
//   /<robot>/path      nav_msgs/msg/Path                   at each of the robot's decisions
//   /<robot>/goal_pose geometry_msgs/msg/PoseStamped       at each decision with a target
//   /<robot>/cell      geometry_msgs/msg/PolygonStamped    at each decision: its Euclidean
//                                                          cell, else an empty polygon
//   /<robot>/cell_grid nav_msgs/msg/OccupancyGrid          at each decision with a geodesic cell
//                                                          of at least one map cell: as the MCAP
//                                                          export's (core/cell_grid.h)
//
// /map, /vorex/metrics and /tf are advertised from the start; a robot's channels when it joins
// and unadvertised when it leaves. Header stamps are the robots' stamps [s] (as they sent them);
// the message-data receive timestamp is the daemon's wall clock [ns since 1970]. Overlap is not
// known to the server while an episode runs: /vorex/metrics carries NaN then, and the fleet's
// reported overlap at the episode's end.
//
// A new subscriber gets the latest message of a topic at once where the server holds one (the
// last map it encoded, a robot's last pose, path, goal and cell); scans and /tf only as they
// come. Nothing is encoded for a channel nobody subscribes to, and the merged map is asked
// of the hub only when /map or /vorex/metrics has a subscriber.
//
// Access: without a "token", the server binds loopback addresses only (the constructor refuses
// any other) and admits loopback peers only. With one, every viewer presents it: in the URL's
// query ("ws://host:port/?token=SECRET", what Foxglove Studio's connection dialog can carry) or
// as "Authorization: Bearer SECRET"; a missing or wrong token is answered HTTP 401.
//
// Limits: "max_viewers" connections (one more is answered HTTP 503), and 32 in their HTTP
// upgrade at once (one more closes the one that has waited longest); per viewer at most
// "max_queued_per_subscription" unsent messages per subscription and "max_queued_bytes" in
// all: a viewer that reads slower than the fleet runs loses its oldest unsent messages of that
// topic first, then the oldest of any topic, so it never holds the hub up and its memory stays
// bounded (control messages are never dropped; a viewer whose unsent control messages alone
// exceed the bound is disconnected). A client message over "max_client_message_bytes" closes
// the connection (1009); one that is not a JSON object with a string "op", nests deeper than 32
// levels, or is binary (client publishing is not offered) too (1008, after a status message
// saying why); an op other than subscribe and unsubscribe gets a status warning. The HTTP
// request must arrive within "handshake_timeout_s"; a viewer is pinged after half of
// "idle_timeout_s" without a word from it, and dropped after all of it.
//
// Threading: everything, the LiveView calls included, runs on the io_context's thread (the
// daemon's one thread). Not copyable.

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>

#include "server/decision_hub.h"

namespace vorex {

inline constexpr std::string_view kFoxgloveSubprotocol = "foxglove.websocket.v1";

struct FoxgloveWsConfig {
  std::string host = "127.0.0.1";  // an IP address to bind
  uint16_t port = 8765;            // 0: any free port (see FoxgloveWsServer::endpoint)
  // The viewers' shared secret (not the fleet token: a viewer can then not pose as a robot).
  // Empty: loopback only.
  std::string token;
  int max_viewers = 16;
  size_t max_queued_bytes = 32 * 1024 * 1024;  // [bytes] per viewer
  int max_queued_per_subscription = 16;        // unsent messages
  double map_interval_s = 1.0;                 // [s] wall clock, the least time between maps
  size_t max_client_message_bytes = 256 * 1024;
  double handshake_timeout_s = 10.0;  // [s]
  double idle_timeout_s = 60.0;       // [s]
};

// A configuration the server cannot run with (a non-loopback address without a token, a bad
// address, a limit out of range); the message names the setting.
class FoxgloveWsConfigError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

class FoxgloveWsServer final : public LiveView {
 public:
  using Clock = std::function<std::chrono::steady_clock::time_point()>;

  // Throws FoxgloveWsConfigError for a configuration the server refuses (what the constructor
  // checks first), so that a daemon can refuse it before it starts anything.
  static void Check(const FoxgloveWsConfig& config);
  // Binds and listens at once. Throws FoxgloveWsConfigError for a configuration it refuses,
  // std::runtime_error naming the address when it cannot listen. "clock" paces the map.
  FoxgloveWsServer(boost::asio::io_context& io, FoxgloveWsConfig config, Clock clock = {});
  ~FoxgloveWsServer() override;
  FoxgloveWsServer(const FoxgloveWsServer&) = delete;
  FoxgloveWsServer& operator=(const FoxgloveWsServer&) = delete;

  // The address actually bound (with the port chosen when the config said 0).
  boost::asio::ip::tcp::endpoint endpoint() const;
  // Stops accepting and closes every viewer (close code 1001, going away) once its queued
  // control messages are out; viewer_count() reaches 0 when they are closed.
  void Stop();
  // Viewers connected (handshake done or under way).
  int viewer_count() const;
  // Channels advertised now.
  int channel_count() const;
  // Messages encoded since the start, and unsent messages dropped for slow viewers.
  int64_t encoded_messages() const;
  int64_t dropped_messages() const;
  // [bytes] waiting to be sent, over all viewers (each at most "max_queued_bytes", or one
  // message when a single one is larger).
  size_t queued_bytes() const;

  // LiveView.
  void OnRobotJoined(RobotId robot, const std::string& name) override;
  void OnRobotLeft(RobotId robot) override;
  void OnPose(RobotId robot, double stamp_s, const Pose2& pose, const LaserScan& scan) override;
  void OnDecision(RobotId robot, double stamp_s, const std::optional<Pose2>& target,
                  const DecisionCell& cell, const GridGeometry& cell_geometry) override;
  void OnRound(double stamp_s, int step, const MapSource& map) override;
  void OnEpisodeEnded(double stamp_s, int step, const MapSource& map,
                      std::optional<double> overlap) override;

  struct State;
  class Viewer;

 private:
  std::shared_ptr<State> state_;
};

}  // namespace vorex
