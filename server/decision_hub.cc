#include "server/decision_hub.h"

#include <fmt/format.h>
#include <malloc.h>
#include <spdlog/spdlog.h>
#include <sqlite3.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdint>
#include <stdexcept>

#include "core/coverage.h"
#include "proto/framing.h"

// Robot ids in log lines, as the wire writes them.
template <>
struct fmt::formatter<vorex::RobotId> : fmt::formatter<int> {
  auto format(vorex::RobotId id, fmt::format_context& context) const {
    return fmt::formatter<int>::format(id.value, context);
  }
};

namespace vorex {
namespace {

using wire::Error;

double Seconds(std::chrono::steady_clock::duration d) {
  return std::chrono::duration<double>(d).count();
}

EpisodeStatus StatusOfReport(wire::EpisodeReport::End end) {
  switch (end) {
    case wire::EpisodeReport::COVERAGE:
      return EpisodeStatus::kSuccess;
    case wire::EpisodeReport::STEP_CAP:
      return EpisodeStatus::kStepCap;
    case wire::EpisodeReport::TIME_CAP:
      return EpisodeStatus::kTimeCap;
    case wire::EpisodeReport::STALLED:
      return EpisodeStatus::kStalled;
    case wire::EpisodeReport::STOPPED:
      return EpisodeStatus::kStopped;
    case wire::EpisodeReport::RETURNED_HOME:
      return EpisodeStatus::kReturnedHome;
    case wire::EpisodeReport::DONE:  // the server's own target coverage: success
      return EpisodeStatus::kSuccess;
    default:  // NO_FRONTIER
      return EpisodeStatus::kNoFrontier;
  }
}

bool Finite(double v) { return std::isfinite(v); }

// [bytes] an observation holds in the sync queue: its ranges and the event around them.
constexpr size_t kQueuedObservationOverhead = 256;
size_t QueuedBytesOf(const wire::ObservationInfo& obs) {
  return obs.scan.ranges.size() * sizeof(float) + kQueuedObservationOverhead;
}

// The size of the largest Observation envelope a robot with "beams" beams can send [bytes]:
// every field set to a value that takes the most bytes on the wire.
size_t LargestObservationBytes(uint32_t beams) {
  wire::ClientMessage m;
  wire::Observation* o = m.mutable_observation();
  o->set_robot_id(UINT32_MAX);
  o->set_stamp_s(1.0);
  o->mutable_pose()->set_x(1.0);
  o->mutable_pose()->set_y(1.0);
  o->mutable_pose()->set_yaw(1.0);
  wire::LaserScan* scan = o->mutable_scan();
  scan->set_angle_min(1.0);
  scan->set_angle_increment(1.0);
  scan->set_range_min(1.0);
  scan->set_range_max(1.0);
  scan->mutable_ranges()->Resize(static_cast<int>(beams), 1.0f);
  return m.ByteSizeLong();
}

// A stamp in whole nanoseconds; the extremes for stamps beyond +-9e9 s (no robot clock).
int64_t StampKey(double stamp_s) {
  if (stamp_s >= 9e9) return INT64_MAX;
  if (stamp_s <= -9e9) return INT64_MIN;
  return std::llround(stamp_s * 1e9);
}

}  // namespace

bool ConstantTimeEquals(std::string_view a, std::string_view b) {
  // Every byte of the longer string is looked at, whatever the contents.
  const size_t n = std::max(a.size(), b.size());
  unsigned diff = a.size() == b.size() ? 0u : 1u;
  for (size_t i = 0; i < n; ++i) {
    const unsigned char x = i < a.size() ? static_cast<unsigned char>(a[i]) : 0;
    const unsigned char y = i < b.size() ? static_cast<unsigned char>(b[i]) : 0;
    diff |= static_cast<unsigned>(x ^ y);
  }
  return diff == 0;
}

DecisionHub::DecisionHub(HubConfig config, RunStore* store, std::optional<RunId> run, Clock clock)
    : config_(std::move(config)), store_(store), run_(run), clock_(std::move(clock)) {
  if (!clock_) clock_ = [] { return std::chrono::steady_clock::now(); };
  // Fail at start-up, not at the first robot, for a strategy that does not exist or a
  // checkpoint that does not load.
  MakeStrategy(config_.strategy, StrategyOptions{config_.policy});
  if (store_ && !run_) throw std::invalid_argument("DecisionHub: a store needs a run");
}

DecisionHub::~DecisionHub() = default;

int DecisionHub::robot_count() const {
  if (!episode_) return 0;
  return static_cast<int>(std::count_if(episode_->robots.begin(), episode_->robots.end(),
                                        [](const auto& r) { return r.second.active; }));
}

void DecisionHub::SetMapListener(MapListener listener) { map_listener_ = std::move(listener); }

SessionId DecisionHub::Open(std::shared_ptr<SessionSink> sink) {
  const SessionId id = next_session_++;
  const auto now = clock_();
  Session session{sink, now, now, std::nullopt, config_.goal_request_burst, now, false};
  sessions_.emplace(id, std::move(session));
  spdlog::debug("session {} opened: {}", id, sink->Describe());
  if (shut_down_) Fail(id, Error::SHUTTING_DOWN, "the server is stopping");
  return id;
}

void DecisionHub::Fail(SessionId id, Error::Code code, const std::string& message) {
  const auto it = sessions_.find(id);
  if (it == sessions_.end()) return;
  Session& session = it->second;
  if (session.closing) return;
  spdlog::warn("session {} ({}): {}: {}", id, session.sink->Describe(), Error::Code_Name(code),
               message);
  // Open after RATE_LIMITED and STORAGE_UNAVAILABLE: the robot is to ask again.
  const bool closes = wire::ClosesConnection(code);
  if (closes) session.closing = true;
  // Send may close the transport at once (a peer that does not read) and so erase "session".
  const std::shared_ptr<SessionSink> sink = session.sink;
  sink->Send(wire::MakeError(code, message));
  if (closes) sink->Close();
}

void DecisionHub::Reject(SessionId session, Error::Code code, const std::string& message) {
  Fail(session, code, message);
  const auto it = sessions_.find(session);
  if (it != sessions_.end() && !it->second.closing) {
    it->second.closing = true;
    it->second.sink->Close();
  }
}

void DecisionHub::RefuseAuthentication(SessionId id, const std::string& message, bool answer) {
  const auto it = sessions_.find(id);
  if (it == sessions_.end() || it->second.closing) return;
  Session& session = it->second;
  // One line per failure: the back-off closes a failing peer's connections before they get
  // here, so that a flood of them stays a few lines (limits.auth_failures_before_backoff).
  spdlog::warn("session {} ({}): authentication refused: {}", id, session.sink->Describe(),
               message);
  NoteAuthFailure(session);
  session.closing = true;
  const std::shared_ptr<SessionSink> sink = session.sink;
  if (answer) sink->Send(wire::MakeError(Error::BAD_TOKEN, message));
  sink->Close();
}

bool DecisionHub::InAuthBackoff(const std::string& peer_address) const {
  const auto it = auth_failures_.find(peer_address);
  return it != auth_failures_.end() && clock_() < it->second.refused_until;
}

void DecisionHub::Closed(SessionId id) {
  const auto it = sessions_.find(id);
  if (it == sessions_.end()) return;
  const std::optional<RobotId> robot = it->second.robot;
  spdlog::debug("session {} closed", id);
  sessions_.erase(it);
  if (robot && episode_) RobotDisconnected(*robot);
}

void DecisionHub::RobotDisconnected(RobotId id) {
  Episode& episode = *episode_;
  const auto it = episode.robots.find(id);
  if (it == episode.robots.end() || !it->second.active || !it->second.connected) return;
  // The last connected robot gone: the episode ends as before (every robot kept for a
  // reconnect leaves with it), since no robot is left to go on with it.
  const bool others_connected = std::any_of(
      episode.robots.begin(), episode.robots.end(),
      [&](const auto& r) { return r.first != id && r.second.active && r.second.connected; });
  if (!others_connected) {
    std::vector<RobotId> kept;
    for (const auto& [rid, r] : episode.robots) {
      if (rid != id && r.active) kept.push_back(rid);
    }
    for (RobotId rid : kept) {
      if (episode_) RobotLeaves(rid, "lost (disconnected, and the fleet's last robot left)", true);
    }
    if (episode_) RobotLeaves(id, "disconnected");
    return;
  }
  EpisodeRobot& robot = it->second;
  robot.connected = false;
  robot.session = 0;
  robot.disconnected_at = clock_();
  robot.pending_request.reset();  // its answer would reach nobody
  if (robot.in_service) episode.coordinator->SetInService(id, false);
  spdlog::info("robot {} \"{}\" disconnected; its place is kept for {} s", id, robot.name,
               config_.silence_timeout_s);
  if (HasWatchers()) {
    wire::FleetEvent event;
    event.set_kind(wire::FleetEvent::ROBOT_LEFT);
    event.set_robot_id(static_cast<uint32_t>(id.value));
    event.set_robot_name(robot.name);
    event.set_detail(
        fmt::format("disconnected; its place is kept for {:g} s", config_.silence_timeout_s));
    Emit(std::move(event));
  }
  // The others' round may have been waiting for this robot only.
  if (config_.schedule == HubSchedule::kSync) TryRound();
}

void DecisionHub::SendWelcome(Session& session, const Episode& episode, RobotId robot,
                              uint32_t protocol_version) {
  session.robot = robot;
  wire::WelcomeInfo welcome;
  welcome.robot = robot;
  welcome.run_id = run_ ? static_cast<uint64_t>(run_->value) : 0;
  welcome.episode_id = episode.stored ? static_cast<uint64_t>(episode.stored->value) : 0;
  welcome.map = episode.coordinator->merged_map().geometry();
  welcome.max_frame_bytes = config_.max_frame_bytes;
  welcome.silence_timeout_s = config_.silence_timeout_s;
  welcome.strategy = std::string(episode.coordinator->strategy_name());
  // A version-1 robot is answered in version 1: the robot's messages are the same in both.
  welcome.protocol_version = protocol_version;
  wire::ServerMessage reply;
  *reply.mutable_welcome() = wire::ToWire(welcome);
  session.sink->Send(reply);
}

void DecisionHub::Reconnect(SessionId id, Session& session, RobotId rid, const wire::HelloInfo& h) {
  Episode& episode = *episode_;
  EpisodeRobot& robot = episode.robots.at(rid);
  robot.session = id;
  robot.connected = true;
  robot.drop_at.reset();
  robot.beams = h.spec.lidar.beams;
  robot.last_heard = session.last_heard;
  if (robot.in_service) episode.coordinator->SetInService(rid, true);
  SendWelcome(session, episode, rid, h.protocol_version);
  spdlog::info("robot {} \"{}\" reconnected to episode {} ({})", rid, h.robot_name,
               EpisodeLabel(episode), session.sink->Describe());
  if (HasWatchers()) {
    wire::FleetEvent event;
    event.set_kind(wire::FleetEvent::ROBOT_JOINED);
    event.set_robot_id(static_cast<uint32_t>(rid.value));
    event.set_robot_name(h.robot_name);
    event.set_detail("reconnected (" + session.sink->Describe() + ")");
    Emit(std::move(event));
  }
  if (map_listener_) {
    map_listener_(episode.coordinator->merged_map().ToOccupancyGrid(), episode.last_stamp_s);
  }
}

DecisionHub::WriteResult DecisionHub::Write(const std::string& what,
                                            const std::function<void()>& write) {
  if (!store_) return WriteResult::kOk;
  // Within a batch, one refused write fails the rest at once: a locked database costs the
  // round one busy timeout, not one per robot.
  if (round_write_failed_) return WriteResult::kTransient;
  try {
    write();
  } catch (const std::exception& e) {
    // The database refusing a write must not take the fleet down; it is logged loudly, and
    // the caller decides what is not done without it.
    ++storage_failures_;
    storage_failing_ = true;
    if (in_round_) round_write_failed_ = true;
    spdlog::error("storage: {}: {}", what, e.what());
    // What may pass later: the file locked, full, read-only, or failing to read or write.
    const auto* storage = dynamic_cast<const StorageError*>(&e);
    switch (storage ? storage->sqlite_code() & 0xff : 0) {
      case SQLITE_BUSY:
      case SQLITE_LOCKED:
      case SQLITE_NOMEM:
      case SQLITE_READONLY:
      case SQLITE_IOERR:
      case SQLITE_FULL:
      case SQLITE_CANTOPEN:
      case SQLITE_PROTOCOL:
        return WriteResult::kTransient;
      default:
        return WriteResult::kPermanent;
    }
  }
  if (storage_failing_) {
    storage_failing_ = false;
    spdlog::warn("storage: writes succeed again ({}), after {} failed write(s) so far", what,
                 storage_failures_);
  }
  return WriteResult::kOk;
}

bool DecisionHub::StoreSafely(const std::string& what, const std::function<void()>& write) {
  return Write(what, write) == WriteResult::kOk;
}

void DecisionHub::StoreOrOwe(const std::string& what, std::function<void()> write) {
  if (!store_) return;
  // Behind earlier owed writes (CheckTimeouts retries them in order), or now.
  if (owed_.empty()) {
    const WriteResult result = Write(what, write);
    if (result == WriteResult::kOk) return;
    if (result == WriteResult::kPermanent) {
      spdlog::error("storage: {} is not retried: the database will never take it", what);
      return;
    }
  }
  constexpr size_t kMaxOwed = 100000;
  if (owed_.size() >= kMaxOwed) {
    spdlog::error("storage: {} writes owed; \"{}\" is given up", owed_.size(), owed_.front().what);
    owed_.erase(owed_.begin());
  }
  owed_.push_back({what, std::move(write)});
}

DecisionHub::WriteBatch::WriteBatch(DecisionHub& hub) : hub_(hub) {
  hub_.in_round_ = true;
  hub_.round_write_failed_ = false;
}

DecisionHub::WriteBatch::~WriteBatch() { hub_.in_round_ = hub_.round_write_failed_ = false; }

void DecisionHub::RetryOwedWrites() {
  size_t done = 0;
  while (done < owed_.size()) {
    const WriteResult result = Write(owed_[done].what + " (retried)", owed_[done].write);
    if (result == WriteResult::kTransient) break;
    if (result == WriteResult::kPermanent) {
      spdlog::error("storage: {} is given up: the database will never take it", owed_[done].what);
    }
    ++done;
  }
  owed_.erase(owed_.begin(), owed_.begin() + static_cast<long>(done));
}

std::vector<std::string> DecisionHub::unstored_writes() const {
  std::vector<std::string> out;
  for (const OwedWrite& w : owed_) out.push_back(w.what);
  return out;
}

size_t DecisionHub::queued_bytes() const {
  if (!episode_) return 0;
  size_t total = 0;
  for (const auto& [id, r] : episode_->robots) total += r.queued_bytes;
  return total;
}

std::string DecisionHub::EpisodeLabel(const Episode& episode) const {
  if (episode.stored) return std::to_string(episode.stored->value);
  return "(not stored, index " + std::to_string(episode.index) + ")";
}

bool DecisionHub::RefusedByAuthBackoff(Session& session) {
  const auto it = auth_failures_.find(session.sink->PeerAddress());
  if (it == auth_failures_.end()) return false;
  const auto now = clock_();
  if (now >= it->second.refused_until) return false;
  // Answered and closed without a warning line each: a guessing peer must not flood the log
  // (NoteAuthFailure logged when the back-off began).
  const std::string message =
      std::to_string(it->second.count) + " failed authentications from " +
      session.sink->PeerAddress() + ": refused unchecked for another " +
      std::to_string(static_cast<int>(std::ceil(Seconds(it->second.refused_until - now)))) + " s";
  spdlog::debug("{}: BAD_TOKEN: {}", session.sink->Describe(), message);
  session.sink->Send(wire::MakeError(Error::BAD_TOKEN, message));
  session.closing = true;
  session.sink->Close();
  return true;
}

void DecisionHub::NoteAuthFailure(const Session& session) {
  const auto now = clock_();
  // The table stays small: peers whose last failure is older than the longest back-off are
  // forgotten once it holds many.
  if (auth_failures_.size() > 4096) {
    std::erase_if(auth_failures_, [&](const auto& kv) {
      return Seconds(now - kv.second.last_failure) > config_.auth_backoff_max_s &&
             now >= kv.second.refused_until;
    });
  }
  AuthFailures& f = auth_failures_[session.sink->PeerAddress()];
  ++f.count;
  f.last_failure = now;
  if (f.count >= config_.auth_failures_before_backoff) {
    f.next_backoff_s = f.next_backoff_s == 0.0
                           ? config_.auth_backoff_s
                           : std::min(config_.auth_backoff_max_s, f.next_backoff_s * 2.0);
    f.refused_until = now + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                std::chrono::duration<double>(f.next_backoff_s));
    spdlog::warn("{}: {} failed authentications; its Hellos are refused for {} s",
                 session.sink->PeerAddress(), f.count, f.next_backoff_s);
  }
}

void DecisionHub::Receive(SessionId id, const wire::ClientMessage& message) {
  const auto it = sessions_.find(id);
  if (it == sessions_.end()) return;
  Session& session = it->second;
  if (session.closing) return;
  session.last_heard = clock_();
  if (session.robot && episode_) {
    const auto robot = episode_->robots.find(*session.robot);
    if (robot != episode_->robots.end()) robot->second.last_heard = session.last_heard;
  }
  try {
    switch (message.message_case()) {
      case wire::ClientMessage::kHello:
        OnHello(id, session, message.hello());
        break;
      case wire::ClientMessage::kObservation:
        OnObservation(id, session, message.observation());
        break;
      case wire::ClientMessage::kGoalRequest:
        OnGoalRequest(session, message.goal_request());
        break;
      case wire::ClientMessage::kGoalOutcome:
        OnOutcome(session, message.goal_outcome());
        break;
      case wire::ClientMessage::kReport:
        OnReport(session, message.report());
        break;
      case wire::ClientMessage::kOperatorHello:
        OnOperatorHello(session, message.operator_hello());
        break;
      case wire::ClientMessage::kCommand:
        OnCommand(session, message.command());
        break;
      case wire::ClientMessage::kStatusRequest:
        OnStatusRequest(session, message.status_request());
        break;
      case wire::ClientMessage::kBye: {
        spdlog::info("session {} says bye: {}", id, message.bye().reason());
        const std::optional<RobotId> robot = session.robot;
        session.robot.reset();
        session.closing = true;
        session.sink->Close();
        if (robot && episode_) RobotLeaves(*robot, "said bye");
        break;
      }
      default:
        Fail(id, Error::UNKNOWN_MESSAGE, "the message holds none of the known messages");
    }
  } catch (const HubError& e) {
    Fail(id, e.code, e.what());
  } catch (const std::exception& e) {
    Fail(id, Error::INTERNAL, e.what());
  }
}

void DecisionHub::OnHello(SessionId id, Session& session, const wire::Hello& hello) {
  if (session.robot) throw HubError(Error::ALREADY_REGISTERED, "this session already said hello");
  if (session.is_operator) {
    throw HubError(Error::ALREADY_REGISTERED, "this session is an operator's (operator_hello)");
  }
  if (RefusedByAuthBackoff(session)) return;
  const wire::Decoded<wire::HelloInfo> info = wire::FromWire(hello);
  if (!info.ok()) throw HubError(Error::BAD_VALUE, info.error().ToString());
  const wire::HelloInfo& h = info.value();
  if (const auto certificate = session.sink->PeerCertificate()) {
    // The certificate is the credential, and it names the one robot this peer may be.
    if (certificate->role != "robot" || certificate->name != h.robot_name) {
      NoteAuthFailure(session);
      throw HubError(Error::BAD_TOKEN,
                     certificate->role != "robot"
                         ? "this connection's certificate (CN=" + certificate->name +
                               ", OU=" + certificate->role + ") is not a robot's"
                         : "hello.robot_name: \"" + h.robot_name +
                               "\": this connection's certificate is robot \"" + certificate->name +
                               "\"'s (CN=" + certificate->name +
                               "); a robot may register only the name its certificate carries");
    }
  } else if (config_.fleet_token.empty()) {
    if (!session.sink->IsLoopback()) {
      NoteAuthFailure(session);
      throw HubError(Error::BAD_TOKEN,
                     "this server has no fleet token and admits only loopback clients");
    }
  } else if (!ConstantTimeEquals(h.fleet_token, config_.fleet_token)) {
    NoteAuthFailure(session);
    throw HubError(Error::BAD_TOKEN, h.fleet_token.empty() ? "hello.fleet_token: missing"
                                                           : "hello.fleet_token: wrong token");
  }
  auth_failures_.erase(session.sink->PeerAddress());
  if (h.fleet_size > static_cast<uint32_t>(config_.max_robots)) {
    throw HubError(Error::BAD_VALUE, "hello.fleet_size: " + std::to_string(h.fleet_size) +
                                         " robots, over the server's limits.max_robots of " +
                                         std::to_string(config_.max_robots));
  }
  if (h.map_hint) {
    const double res = h.map_hint->resolution();
    if (!(res >= config_.min_map_resolution && res <= config_.max_map_resolution)) {
      throw HubError(Error::BAD_VALUE,
                     fmt::format("hello.map_hint.resolution: {:g} m/cell, the server accepts "
                                 "{:g} to {:g} m/cell (map.min_resolution, map.max_resolution)",
                                 res, config_.min_map_resolution, config_.max_map_resolution));
    }
  }
  const uint32_t beams = static_cast<uint32_t>(h.spec.lidar.beams);
  if (LargestObservationBytes(beams) > config_.max_frame_bytes) {
    uint32_t fit = 0;  // the most beams that fit, by bisection
    for (uint32_t lo = 1, hi = beams; lo <= hi;) {
      const uint32_t mid = lo + (hi - lo) / 2;
      if (LargestObservationBytes(mid) <= config_.max_frame_bytes) {
        fit = mid;
        lo = mid + 1;
      } else {
        hi = mid - 1;
      }
    }
    throw HubError(Error::BAD_VALUE,
                   "hello.spec.lidar.beams: an Observation of " + std::to_string(beams) +
                       " beams takes up to " + std::to_string(LargestObservationBytes(beams)) +
                       " bytes, over the server's frame limit (max_frame_bytes) of " +
                       std::to_string(config_.max_frame_bytes) + " bytes; at most " +
                       std::to_string(fit) + " beams fit");
  }
  if (episode_) {
    for (const auto& [rid, r] : episode_->robots) {
      if (r.active && r.name == h.robot_name && !r.connected) {
        Reconnect(id, session, rid, h);  // back within the silence timeout: its own place
        return;
      }
      if (r.active && r.name == h.robot_name) {
        throw HubError(Error::ALREADY_REGISTERED,
                       "hello.robot_name: \"" + h.robot_name + "\" is in the fleet already");
      }
    }
    if (robot_count() >= config_.max_robots) {
      throw HubError(Error::FLEET_FULL, "the episode has the maximum of " +
                                            std::to_string(config_.max_robots) + " robots");
    }
  }
  if (!episode_) StartEpisode(h);
  Episode& episode = *episode_;
  const RobotId robot =
      episode.coordinator->Register(RobotHello{h.robot_name, h.spec, h.start_pose});
  EpisodeRobot er;
  er.session = id;
  er.name = h.robot_name;
  er.beams = h.spec.lidar.beams;
  er.spec = h.spec;
  er.start_pose = h.start_pose.value_or(Pose2{});
  er.odom = !h.start_pose;
  er.last_heard = session.last_heard;
  // Stored now if the database takes it, else before its first decision (Deliver).
  er.stored =
      StoreSafely("add robot " + ToString(robot) + " to episode " + EpisodeLabel(episode), [&] {
        store_->AddRobot(*episode.stored, robot.value, h.robot_name, h.spec,
                         er.odom ? GoalFrame::kOdom : GoalFrame::kMap);
      });
  episode.robots[robot] = er;
  SendWelcome(session, episode, robot, h.protocol_version);
  spdlog::info("robot {} \"{}\" joined episode {} ({})", robot, h.robot_name, EpisodeLabel(episode),
               session.sink->Describe());
  CheckpointSafely("after a robot joined");
  if (live_view_) live_view_->OnRobotJoined(robot, h.robot_name);
  if (HasWatchers()) {
    wire::FleetEvent event;
    event.set_kind(wire::FleetEvent::ROBOT_JOINED);
    event.set_robot_id(static_cast<uint32_t>(robot.value));
    event.set_robot_name(h.robot_name);
    event.set_detail(session.sink->Describe());
    Emit(std::move(event));
  }
  if (map_listener_) {
    map_listener_(episode.coordinator->merged_map().ToOccupancyGrid(), episode.last_stamp_s);
  }
}

CoordinatorConfig DecisionHub::CoordinatorConfigFor(const GridGeometry& map, uint64_t seed) const {
  CoordinatorConfig cc;
  cc.map_geometry = map;
  cc.strategy = config_.strategy;
  cc.policy = config_.policy;
  cc.seed = seed;
  cc.decision_budget = config_.decision_budget;
  cc.done_known_share = config_.target_coverage;
  cc.alignment.confirmations = config_.alignment_confirmations;
  cc.alignment.witness_scans = config_.alignment_witnesses;
  return cc;
}

void DecisionHub::StartEpisode(const wire::HelloInfo& hello) {
  if (hello.map_hint && hello.map_hint->cell_count() > config_.max_map_cells) {
    throw HubError(Error::BAD_VALUE,
                   "hello.map_hint: " + std::to_string(hello.map_hint->cell_count()) +
                       " cells, the server allows at most " +
                       std::to_string(config_.max_map_cells));
  }
  const CoordinatorConfig cc =
      CoordinatorConfigFor(hello.map_hint.value_or(config_.default_map),
                           hello.episode_seed != 0 ? hello.episode_seed : config_.seed);
  Episode episode;
  episode.seed = cc.seed;
  episode.fleet_size = hello.fleet_size;
  episode.started_at = clock_();
  episode.index = episodes_started_;
  episode.observations = ObservationRecorder(config_.recording);
  if (store_) {
    // An episode the database cannot record is not started: its decisions could not be
    // stored either. The robot may say Hello again.
    std::string why;
    const bool stored = StoreSafely("begin episode", [&] {
      try {
        episode.stored = store_->BeginEpisode(*run_, episode.index, cc.seed);
      } catch (const std::exception& e) {
        why = e.what();
        throw;
      }
    });
    if (!stored) {
      throw HubError(Error::STORAGE_UNAVAILABLE,
                     "the server cannot store a new episode (" + why +
                         "); nothing was started: say hello again later");
    }
  }
  episode.coordinator = std::make_unique<Coordinator>(cc);
  episode_ = std::move(episode);
  ++episodes_started_;
  spdlog::info("episode {} started: strategy {}, seed {}, map {}x{} cells at {} m",
               EpisodeLabel(*episode_), config_.strategy, cc.seed, cc.map_geometry.size().width,
               cc.map_geometry.size().height, cc.map_geometry.resolution());
  if (HasWatchers()) {
    wire::FleetEvent event;
    event.set_kind(wire::FleetEvent::EPISODE_STARTED);
    event.set_detail("strategy " + config_.strategy + ", seed " + std::to_string(cc.seed));
    Emit(std::move(event));
  }
}

DecisionHub::EpisodeRobot* DecisionHub::RobotOf(Session& session, uint32_t quoted_id,
                                                const char* field) {
  if (!session.robot || !episode_) {
    throw HubError(Error::NOT_REGISTERED, "say hello first");
  }
  if (quoted_id != static_cast<uint32_t>(session.robot->value)) {
    throw HubError(Error::WRONG_ROBOT, std::string(field) + ": " + std::to_string(quoted_id) +
                                           " is not this session's robot (" +
                                           ToString(*session.robot) + ")");
  }
  return &episode_->robots.at(*session.robot);
}

void DecisionHub::OnObservation(SessionId id, Session& session,
                                const wire::Observation& observation) {
  EpisodeRobot* robot = RobotOf(session, observation.robot_id(), "observation.robot_id");
  wire::Decoded<wire::ObservationInfo> info = wire::FromWire(observation, robot->beams);
  if (!info.ok()) throw HubError(Error::BAD_VALUE, info.error().ToString());
  if (live_view_) {
    const wire::ObservationInfo& seen = info.value();
    live_view_->OnPose(seen.robot, seen.stamp_s, seen.pose, seen.scan);
  }
  Episode& episode = *episode_;
  wire::ObservationInfo obs = std::move(info).value();
  // Recorded as it arrives (nothing of it reaches the coordinator here); not while the
  // database refuses writes, so that the buffer stays bounded.
  if (episode.stored && robot->stored && !storage_failing_) {
    episode.observations.Observe(obs.robot.value, obs.stamp_s, obs.pose, obs.scan);
  }
  if (config_.schedule == HubSchedule::kAsync) {
    episode.coordinator->Observe(obs.robot, obs.stamp_s, obs.pose, obs.scan);
    episode.last_stamp_s = std::max(episode.last_stamp_s, obs.stamp_s);
    return;
  }
  const size_t bytes = QueuedBytesOf(obs);
  if (robot->queued_bytes + bytes > config_.max_queued_bytes_per_robot) {
    // A robot that floods observations without asking for goals: dropped now, its queue
    // released, not when the transport gets round to closing.
    const RobotId who = *session.robot;
    const std::string message =
        "observation: " + std::to_string(robot->queued_bytes + bytes) +
        " bytes of observations queued for the next decision round, over the server's "
        "limits.max_queued_bytes_per_robot of " +
        std::to_string(config_.max_queued_bytes_per_robot) +
        "; ask for goals (the round waits for every robot) or send fewer scans";
    session.robot.reset();
    RobotLeaves(who, "too many queued observations", /*dropped=*/true);
    Fail(id, Error::QUEUE_FULL, message);
    ::malloc_trim(0);
    return;
  }
  robot->queued_bytes += bytes;
  PendingEvent event;
  event.stamp_s = obs.stamp_s;
  event.kind = 0;
  event.robot = obs.robot;
  event.seq = episode.next_seq++;
  event.observation = std::move(obs);
  robot->last_event_stamp_s = std::max(robot->last_event_stamp_s, event.stamp_s);
  Queue(std::move(event));
  ApplyReady();
}

void DecisionHub::OnOutcome(Session& session, const wire::GoalOutcome& outcome) {
  EpisodeRobot* robot = RobotOf(session, outcome.robot_id(), "goal_outcome.robot_id");
  const wire::Decoded<wire::OutcomeInfo> info = wire::FromWire(outcome);
  if (!info.ok()) throw HubError(Error::BAD_VALUE, info.error().ToString());
  const wire::OutcomeInfo& o = info.value();
  robot->resend.reset();  // it had its goal
  if (robot->open_decision) {
    const DecisionId decision = *robot->open_decision;
    const GoalStatus status = o.status;
    const double stamp = o.stamp_s;
    StoreOrOwe(
        "the outcome of decision " + std::to_string(decision.value),
        [this, decision, status, stamp] { store_->SetDecisionOutcome(decision, status, stamp); });
    robot->open_decision.reset();
  }
  robot->current_goal.reset();
  if (robot->home == EpisodeRobot::Home::kDriving && o.status == GoalStatus::kReached) {
    robot->home = EpisodeRobot::Home::kHome;
  }
  if (HasWatchers()) {
    wire::FleetEvent event;
    event.set_kind(wire::FleetEvent::GOAL_ENDED);
    event.set_stamp_s(o.stamp_s);
    event.set_robot_id(static_cast<uint32_t>(o.robot.value));
    event.set_robot_name(robot->name);
    event.set_outcome(wire::ToWire(o.status));
    Emit(std::move(event));
  }
  Episode& episode = *episode_;
  if (config_.schedule == HubSchedule::kAsync) {
    episode.coordinator->ReportOutcome(o.robot, o.status, o.stamp_s);
    return;
  }
  PendingEvent event;
  event.stamp_s = o.stamp_s;
  event.kind = 1;
  event.robot = o.robot;
  event.seq = episode.next_seq++;
  event.outcome = o.status;
  robot->last_event_stamp_s = std::max(robot->last_event_stamp_s, event.stamp_s);
  Queue(std::move(event));
  ApplyReady();
}

void DecisionHub::OnReport(Session& session, const wire::EpisodeReport& report) {
  RobotOf(session, report.robot_id(), "report.robot_id");
  if (report.end() == wire::EpisodeReport::END_UNSPECIFIED ||
      !wire::EpisodeReport::End_IsValid(report.end())) {
    throw HubError(Error::BAD_VALUE, "report.end: must be set");
  }
  const std::pair<const char*, double> checks[] = {{"report.time_s", report.time_s()},
                                                   {"report.true_coverage", report.true_coverage()},
                                                   {"report.overlap", report.overlap()},
                                                   {"report.path_m", report.path_m()}};
  for (const auto& [field, v] : checks) {
    if (!Finite(v) || v < 0.0) {
      throw HubError(Error::BAD_VALUE, std::string(field) + ": must be finite and >= 0");
    }
  }
  if (report.true_coverage() > 1.0 || report.overlap() > 1.0) {
    throw HubError(Error::BAD_VALUE, "report: coverage and overlap are fractions in [0, 1]");
  }
  episode_->report = report;
}

void DecisionHub::OnGoalRequest(Session& session, const wire::GoalRequest& request) {
  EpisodeRobot* robot = RobotOf(session, request.robot_id(), "goal_request.robot_id");
  const wire::Decoded<wire::GoalRequestInfo> info = wire::FromWire(request);
  if (!info.ok()) throw HubError(Error::BAD_VALUE, info.error().ToString());
  // Token bucket: refills at the limit's rate, holds at most the burst.
  const auto now = clock_();
  session.request_tokens = std::min(
      config_.goal_request_burst,
      session.request_tokens + Seconds(now - session.tokens_at) * config_.max_goal_requests_per_s);
  session.tokens_at = now;
  if (session.request_tokens < 1.0) {
    throw HubError(Error::RATE_LIMITED, "more than " +
                                            std::to_string(config_.max_goal_requests_per_s) +
                                            " goal requests per second; this one was dropped");
  }
  session.request_tokens -= 1.0;
  if (robot->unsent) {
    // The robot asks again after STORAGE_UNAVAILABLE: the goal decided for it, once stored.
    EpisodeRobot::Unsent goal = std::move(*robot->unsent);
    robot->unsent.reset();
    const WriteBatch batch(*this);
    Deliver({{*session.robot, std::move(goal)}}, {info.value().stamp_s});
    return;
  }
  if (robot->resend) {
    // Resumed after a restart: the robot asks again for the Goal the daemon that died sent
    // (or was about to send) it. It gets that Goal, stored once already, not a new decision.
    EpisodeRobot::SentGoal resend = std::move(*robot->resend);
    robot->resend.reset();
    if (!robot->pending_request && info.value().stamp_s == resend.request_stamp_s) {
      spdlog::info("robot {} \"{}\": goal step {} sent again (decided before the restart)",
                   *session.robot, robot->name, resend.goal.step);
      wire::ServerMessage message;
      *message.mutable_goal() = wire::ToWire(resend.goal);
      session.sink->Send(message);
      return;
    }
  }
  if (robot->pending_request) {
    throw HubError(Error::BAD_VALUE, "goal_request: the robot's previous request is unanswered");
  }
  // Paused, stopped, returning home or out of service: answered here, not by the strategy.
  if (AnswerForOperator(*session.robot, *robot, info.value().stamp_s)) return;
  robot->pending_request = info.value().stamp_s;
  robot->last_event_stamp_s = std::max(robot->last_event_stamp_s, info.value().stamp_s);
  if (config_.schedule == HubSchedule::kAsync) {
    Decide({*session.robot}, info.value().stamp_s);
    return;
  }
  ApplyReady();
  TryRound();
}

bool DecisionHub::EventBefore(const PendingEvent& a, const PendingEvent& b) {
  // Stamps compare at nanosecond resolution: DDS carries a scan's stamp as a ROS Time (whole
  // nanoseconds), the other messages' as exact doubles.
  const int64_t ta = StampKey(a.stamp_s);
  const int64_t tb = StampKey(b.stamp_s);
  if (ta != tb) return ta < tb;
  if (ta == INT64_MAX || ta == INT64_MIN) {
    if (a.stamp_s != b.stamp_s) return a.stamp_s < b.stamp_s;
  }
  if (a.kind != b.kind) return a.kind < b.kind;
  if (a.robot != b.robot) return a.robot < b.robot;
  return a.seq < b.seq;
}

bool DecisionHub::EventAfter(const PendingEvent& a, const PendingEvent& b) {
  return EventBefore(b, a);
}

void DecisionHub::Queue(PendingEvent event) {
  Episode& episode = *episode_;
  episode.pending.push_back(std::move(event));
  std::push_heap(episode.pending.begin(), episode.pending.end(), EventAfter);
}

void DecisionHub::ApplyFirstPending() {
  Episode& episode = *episode_;
  std::pop_heap(episode.pending.begin(), episode.pending.end(), EventAfter);
  PendingEvent e = std::move(episode.pending.back());
  episode.pending.pop_back();
  EpisodeRobot& robot = episode.robots.at(e.robot);
  if (!robot.active) return;
  if (e.kind == 0) {
    const wire::ObservationInfo& obs = e.observation;
    robot.queued_bytes -= std::min(robot.queued_bytes, QueuedBytesOf(obs));
    episode.coordinator->Observe(obs.robot, obs.stamp_s, obs.pose, obs.scan);
  } else {
    episode.coordinator->ReportOutcome(e.robot, e.outcome, e.stamp_s);
  }
  episode.last_stamp_s = std::max(episode.last_stamp_s, e.stamp_s);
}

void DecisionHub::ApplyPending() {
  Episode& episode = *episode_;
  while (!episode.pending.empty()) ApplyFirstPending();
  episode.pending.shrink_to_fit();
  for (auto& [id, r] : episode.robots) r.queued_bytes = 0;
}

void DecisionHub::ApplyReady() {
  Episode& episode = *episode_;
  // Before the first round robots may still be joining, with older stamps than those here.
  if (episode.rounds == 0 || episode.pending.empty()) return;
  // Every robot of the episode hands on its events with stamps that never decrease, so none
  // will come with a stamp below the least of the robots' latest: the events below it go now,
  // in the order the round would apply them.
  int64_t ready_below = INT64_MAX;
  for (const auto& [id, r] : episode.robots) {
    if (r.active) ready_below = std::min(ready_below, StampKey(r.last_event_stamp_s));
  }
  while (!episode.pending.empty() && StampKey(episode.pending.front().stamp_s) < ready_below) {
    ApplyFirstPending();
  }
}

void DecisionHub::TryRound() {
  if (!episode_) return;
  Episode& episode = *episode_;
  // No strategy round while an operator holds the episode (AnswerForOperator answers).
  if (episode.paused || episode.stopped || episode.homing) return;
  if (episode.resume_until) {
    // Resumed: the round waits for the robots to come back, for the grace period at most.
    const bool missing =
        std::any_of(episode.robots.begin(), episode.robots.end(), [](const auto& r) {
          return r.second.active && r.second.in_service && !r.second.connected;
        });
    if (missing && clock_() < *episode.resume_until) return;
    episode.resume_until.reset();
  }
  std::vector<RobotId> asking;
  double stamp = -INFINITY;
  for (const auto& [id, r] : episode.robots) {
    if (!r.active || !r.in_service || !r.connected) continue;
    if (!r.pending_request) return;  // the round waits for everyone
    asking.push_back(id);
    stamp = std::max(stamp, *r.pending_request);
  }
  if (asking.empty()) return;
  // The first round waits for the whole fleet to have joined; robots lost since (even before
  // that round) no longer hold it up.
  // ... but for "first_round_timeout_s" at most: a fleet_size that does not arrive (a robot
  // that lied, or one that never came) must not stall the episode.
  if (episode.rounds == 0 && episode.robots.size() < episode.fleet_size) {
    const double waited = Seconds(clock_() - episode.started_at);
    if (waited < config_.first_round_timeout_s) return;
    spdlog::warn(
        "episode {}: the first round waited {:.1f} s for {} robots (hello.fleet_size); "
        "starting it with the {} present",
        EpisodeLabel(episode), waited, episode.fleet_size, asking.size());
    episode.fleet_size = 0;
  }
  ApplyPending();
  Decide(asking, stamp);
}

void DecisionHub::Decide(const std::vector<RobotId>& robots, double stamp_s) {
  Episode& episode = *episode_;
  Coordinator& coordinator = *episode.coordinator;
  const std::vector<GoalReply> replies = coordinator.RequestGoals(robots, stamp_s);
  SendAlignments();  // before the Goals that may depend on them
  ++episode.rounds;
  episode.last_stamp_s = std::max(episode.last_stamp_s, stamp_s);
  if (config_.return_home && !episode.homing) {
    // --return-home: a round that leaves the whole fleet without a target (done, or no
    // reachable frontier for anyone) ends exploration; the robots are answered their home
    // goals instead (these answers without target are neither sent nor stored).
    const auto ends = [](const GoalReply& r) {
      return !r.target &&
             (r.no_target == NoTargetReason::kDone || r.no_target == NoTargetReason::kNoFrontier);
    };
    bool over = std::all_of(replies.begin(), replies.end(), ends);
    for (const auto& [id, r] : episode.robots) {  // (async: the robots not in this round)
      const bool in_round = std::find(robots.begin(), robots.end(), id) != robots.end();
      if (r.active && r.in_service && !in_round && !r.last_goal_empty) over = false;
    }
    if (over) {
      const bool done = std::all_of(replies.begin(), replies.end(), [](const GoalReply& r) {
        return r.no_target == NoTargetReason::kDone;
      });
      const EpisodeStatus cause = done ? EpisodeStatus::kSuccess : EpisodeStatus::kNoFrontier;
      spdlog::info("episode {}: exploration ended in round {} ({}); the robots return home",
                   EpisodeLabel(episode), episode.rounds, ToString(cause));
      BeginReturnHome(cause);
      return;
    }
  }
  const WriteBatch batch(*this);

  if (coordinator.out_of_time_rounds() > episode.out_of_time_rounds) {
    episode.out_of_time_rounds = coordinator.out_of_time_rounds();
    ++out_of_time_decisions_;
    spdlog::warn(
        "episode {}: decision round {} ran out of its {} ms budget ({} so far)",
        EpisodeLabel(episode), episode.rounds,
        std::chrono::duration_cast<std::chrono::milliseconds>(config_.decision_budget).count(),
        out_of_time_decisions_);
  }

  // The coordinator's records of this round, one per reply, as they are sent and stored.
  const GridGeometry& geometry = coordinator.merged_map().geometry();
  const size_t first = coordinator.decisions().size() - replies.size();
  std::vector<std::pair<RobotId, EpisodeRobot::Unsent>> goals;
  std::vector<double> request_stamps;
  for (size_t k = 0; k < replies.size(); ++k) {
    const GoalReply& reply = replies[k];
    EpisodeRobot& robot = episode.robots.at(reply.robot);
    const AnsweredDecision& record = coordinator.decisions()[first + k];
    request_stamps.push_back(robot.pending_request.value_or(stamp_s));
    robot.pending_request.reset();
    robot.last_goal_empty = !reply.target.has_value();
    wire::GoalInfo goal;
    goal.robot = reply.robot;
    // The robot's n-th goal has step n, with or without a target.
    goal.step = ++robot.goals_answered;
    if (reply.target) {
      const Point2 d = *reply.target - record.pose.position();
      const double yaw = (d.x == 0.0 && d.y == 0.0) ? record.pose.yaw : std::atan2(d.y, d.x);
      goal.target = Pose2{reply.target->x, reply.target->y, yaw};
    }
    goal.no_target = record.no_target;
    goal.cell_kind = record.cell.kind;
    goal.cell = record.cell.polygon;
    goal.frame = reply.frame;
    if (reply.odom_target && goal.target) {
      // The same goal in the robot's odom frame: its heading turned by the estimate's.
      const double turn = reply.frame == GoalFrame::kOdom
                              ? 0.0
                              : coordinator.alignment(reply.robot).map_from_odom.yaw;
      goal.odom_target = Pose2{reply.odom_target->x, reply.odom_target->y,
                               NormalizeAngle(goal.target->yaw - turn)};
    }
    robot.open_decision.reset();
    NewDecision decision =
        ToNewDecision(episode.stored.value_or(EpisodeId{}), goal.step, stamp_s, record, geometry);
    if (live_view_ && reply.frame == GoalFrame::kMap) {  // (an odom frame is not the view's)
      live_view_->OnDecision(reply.robot, stamp_s, goal.target, record.cell, geometry);
    }
    robot.current_goal = goal.target;
    robot.last_no_target = goal.no_target;
    if (HasWatchers()) {
      wire::FleetEvent event;
      event.set_kind(wire::FleetEvent::GOAL_GIVEN);
      event.set_robot_id(static_cast<uint32_t>(reply.robot.value));
      event.set_robot_name(robot.name);
      event.set_step(static_cast<uint32_t>(goal.step));
      if (goal.target) *event.mutable_goal() = wire::ToWire(*goal.target);
      event.set_no_target_reason(wire::ToWire(goal.no_target));
      Emit(std::move(event));
    }
    goals.emplace_back(reply.robot, EpisodeRobot::Unsent{std::move(decision), std::move(goal)});
  }
  Deliver(std::move(goals), request_stamps);

  const bool snapshot =
      config_.snapshot_every_steps > 0 && episode.rounds % config_.snapshot_every_steps == 0;
  if (episode.stored || map_listener_) {
    // The grid is copied only for a stored snapshot or a map listener; the metrics read the
    // map's counts.
    std::optional<OccupancyGrid> map;
    if ((episode.stored && snapshot) || map_listener_) {
      map = coordinator.merged_map().ToOccupancyGrid();
    }
    if (episode.stored) {
      StoreSafely("step metrics", [&] {
        StepMetrics m;
        m.step = coordinator.step();
        m.stamp_s = stamp_s;
        m.coverage = KnownShare(coordinator.merged_map());
        m.explored_m2 = ExploredFreeArea(coordinator.merged_map());
        store_->RecordStepMetrics(*episode.stored, m);
        if (snapshot) store_->SaveMapSnapshot(*episode.stored, coordinator.step(), *map);
      });
    }
    if (map_listener_) map_listener_(*map, stamp_s);
  }
  if (live_view_) {
    // The map only if the view asks for it (a viewer subscribes).
    std::optional<OccupancyGrid> grid;
    live_view_->OnRound(stamp_s, coordinator.step(), [&]() -> const OccupancyGrid& {
      if (!grid) grid = coordinator.merged_map().ToOccupancyGrid();
      return *grid;
    });
  }
  if (HasWatchers()) {
    wire::FleetEvent event;
    event.set_kind(wire::FleetEvent::COVERAGE);
    event.set_step(static_cast<uint32_t>(coordinator.step()));
    event.set_known_share(KnownShare(coordinator.merged_map()));
    Emit(std::move(event));
  }
  FlushObservations(episode);  // last: a refused write fails nothing else of the round
}

void DecisionHub::SendAlignments() {
  Episode& episode = *episode_;
  for (auto& [id, robot] : episode.robots) {
    if (!robot.odom || !robot.active) continue;
    const OdomAlignment alignment = episode.coordinator->alignment(id);
    if (alignment.revision == robot.alignment_revision) continue;
    robot.alignment_revision = alignment.revision;
    const std::string reason = episode.coordinator->alignment_reason(id);
    spdlog::info(
        "episode {}: robot {} ({}) {}: map -> odom ({:.3f} m, {:.3f} m, {:.3f} rad), "
        "score {:.3f}, agreement {:.3f}, revision {}",
        EpisodeLabel(episode), ToString(id), robot.name,
        alignment.aligned ? "aligned" : "not aligned", alignment.map_from_odom.x,
        alignment.map_from_odom.y, alignment.map_from_odom.yaw, alignment.score,
        alignment.agreement, alignment.revision);
    if (!robot.connected) continue;
    const auto session = sessions_.find(robot.session);
    if (session == sessions_.end()) continue;
    wire::ServerMessage message;
    *message.mutable_alignment() = wire::ToWire(wire::MapAlignmentInfo{id, alignment, reason});
    session->second.sink->Send(message);
  }
  // Every estimate, into the alignments table, in the order made; those of a robot not stored
  // yet wait for it (it is stored before its first decision).
  const auto& log = episode.coordinator->alignment_log();
  if (!store_ || !episode.stored || episode.alignments_stored >= log.size()) return;
  StoreSafely("record the alignments of episode " + EpisodeLabel(episode), [&] {
    Transaction transaction(store_->database());
    size_t next = episode.alignments_stored;
    for (; next < log.size(); ++next) {
      const auto robot = episode.robots.find(log[next].first);
      if (robot == episode.robots.end() || !robot->second.stored) break;
      store_->RecordAlignment(*episode.stored, {log[next].first.value, log[next].second});
    }
    transaction.Commit();
    episode.alignments_stored = next;
  });
}

void DecisionHub::FlushObservations(Episode& episode) {
  if (!episode.stored || episode.observations.poses().empty()) return;
  StoreSafely("record the poses of episode " + EpisodeLabel(episode),
              [&] { episode.observations.Flush(*store_, *episode.stored); });
}

void DecisionHub::Deliver(std::vector<std::pair<RobotId, EpisodeRobot::Unsent>> goals,
                          const std::vector<double>& request_stamps) {
  Episode& episode = *episode_;
  const auto send = [this](const EpisodeRobot& robot, const wire::GoalInfo& goal) {
    const auto session = sessions_.find(robot.session);
    if (session == sessions_.end()) return;
    wire::ServerMessage message;
    *message.mutable_goal() = wire::ToWire(goal);
    session->second.sink->Send(message);
  };
  for (size_t k = 0; k < goals.size(); ++k) {
    EpisodeRobot& robot = episode.robots.at(goals[k].first);
    robot.last_goal = EpisodeRobot::SentGoal{goals[k].second.goal, request_stamps.at(k)};
  }
  if (!store_) {
    for (const auto& [id, goal] : goals) send(episode.robots.at(id), goal.goal);
    return;
  }
  // Stored before they are sent, with the checkpoint that knows them: an answered goal is never
  // lost, and a resumed daemon knows every decision it finds stored.
  std::string why = "the database refused an earlier write of this round";
  struct Before {
    bool stored;
    std::optional<DecisionId> open_decision;
  };
  std::vector<Before> before;
  for (const auto& [id, goal] : goals) {
    const EpisodeRobot& robot = episode.robots.at(id);
    before.push_back({robot.stored, robot.open_decision});
  }
  const std::string label =
      goals.size() == 1
          ? "decision step " + std::to_string(goals[0].second.decision.step) + " of robot " +
                std::to_string(goals[0].second.decision.robot_index) + " of episode " +
                EpisodeLabel(episode)
          : "the " + std::to_string(goals.size()) + " decisions of round " +
                std::to_string(episode.rounds) + " of episode " + EpisodeLabel(episode);
  const bool stored = StoreSafely("record " + label, [&] {
    try {
      Transaction transaction(store_->database());
      for (const auto& [id, goal] : goals) {
        EpisodeRobot& robot = episode.robots.at(id);
        const NewDecision& d = goal.decision;
        if (!robot.stored) {
          store_->AddRobot(d.episode, d.robot_index, robot.name, robot.spec,
                           robot.odom ? GoalFrame::kOdom : GoalFrame::kMap);
          robot.stored = true;
        }
        const DecisionId decision = store_->RecordDecision(d);
        if (d.target) robot.open_decision = decision;
      }
      if (config_.checkpoint && episode.stored) {
        const int every = config_.checkpoint_map_every_rounds;
        WriteCheckpoint(episode.rounds <= 1 || (every > 0 && episode.rounds % every == 0));
      }
      transaction.Commit();
    } catch (const std::exception& e) {
      why = e.what();
      throw;
    }
  });
  if (!stored) {
    for (size_t k = 0; k < goals.size(); ++k) {
      auto& [id, goal] = goals[k];
      EpisodeRobot& robot = episode.robots.at(id);
      robot.stored = before[k].stored;  // rolled back with the rest
      robot.open_decision = before[k].open_decision;
      if (sessions_.count(robot.session)) {
        Fail(robot.session, Error::STORAGE_UNAVAILABLE,
             "goal step " + std::to_string(goal.decision.step) +
                 " was decided but cannot be stored (" + why +
                 "); it is kept for you: send the GoalRequest again");
      }
      robot.unsent = std::move(goal);
    }
    return;
  }
  for (const auto& [id, goal] : goals) send(episode.robots.at(id), goal.goal);
}

void DecisionHub::RobotLeaves(RobotId robot, const char* why, bool dropped) {
  Episode& episode = *episode_;
  const auto it = episode.robots.find(robot);
  if (it == episode.robots.end() || !it->second.active) return;
  it->second.active = false;
  it->second.unsent.reset();
  it->second.queued_bytes = 0;
  std::erase_if(episode.pending, [robot](const PendingEvent& e) { return e.robot == robot; });
  std::make_heap(episode.pending.begin(), episode.pending.end(), EventAfter);
  episode.coordinator->Leave(robot);
  if (live_view_) live_view_->OnRobotLeft(robot);
  spdlog::info("robot {} \"{}\" left the fleet: {}", robot, it->second.name, why);
  if (HasWatchers()) {
    wire::FleetEvent event;
    event.set_kind(dropped ? wire::FleetEvent::ROBOT_DROPPED : wire::FleetEvent::ROBOT_LEFT);
    event.set_robot_id(static_cast<uint32_t>(robot.value));
    event.set_robot_name(it->second.name);
    event.set_detail(why);
    Emit(std::move(event));
  }
  if (robot_count() == 0) {
    EndEpisode(/*interrupted=*/false);
    return;
  }
  CheckpointSafely("after a robot left");
  // The others' round may have been waiting for this robot only.
  if (config_.schedule == HubSchedule::kSync) TryRound();
}

EpisodeTotals DecisionHub::TotalsOf(const Episode& episode) const {
  const Coordinator& coordinator = *episode.coordinator;
  EpisodeTotals totals;
  totals.steps = coordinator.step();
  totals.time_s = episode.last_stamp_s;
  totals.coverage = KnownShare(coordinator.merged_map());
  // What the server itself answered last: the reason every robot's last Goal had no target
  // for, where they agree on one that ends an episode.
  const auto all = [&](auto pred) {
    return std::all_of(episode.robots.begin(), episode.robots.end(),
                       [&](const auto& r) { return pred(r.second); });
  };
  const auto any_reason = [&](NoTargetReason reason) {
    return std::any_of(episode.robots.begin(), episode.robots.end(),
                       [&](const auto& r) { return r.second.last_no_target == reason; });
  };
  // A return home ends the episode as what began it: an operator's "home" (returned_home), or
  // the end of exploration that --return-home followed (success, no_frontier).
  const EpisodeStatus home_status = episode.home_cause.value_or(EpisodeStatus::kReturnedHome);
  if (episode.report) {
    const wire::EpisodeReport& r = *episode.report;
    totals.status = StatusOfReport(r.end());
    if (r.end() == wire::EpisodeReport::RETURNED_HOME) totals.status = home_status;
    totals.steps = static_cast<int>(r.steps());
    totals.time_s = r.time_s();
    totals.overlap = r.overlap();
    totals.path_m = r.path_m();
    totals.true_coverage = r.true_coverage();
  } else if (episode.homing && any_reason(NoTargetReason::kReturnedHome) &&
             all([](const EpisodeRobot& r) {
               return r.last_no_target == NoTargetReason::kReturnedHome ||
                      r.last_no_target == NoTargetReason::kNoFrontier;
             })) {
    totals.status = home_status;
  } else if (all([](const EpisodeRobot& r) { return r.last_no_target == NoTargetReason::kDone; })) {
    totals.status = EpisodeStatus::kSuccess;
  } else {
    const bool nothing_left = all([](const EpisodeRobot& r) { return r.last_goal_empty; });
    totals.status = nothing_left ? EpisodeStatus::kNoFrontier : EpisodeStatus::kInterrupted;
  }
  return totals;
}

void DecisionHub::EndEpisode(bool interrupted) {
  Episode& episode = *episode_;
  FlushObservations(episode);
  const EpisodeTotals totals = TotalsOf(episode);
  if (episode.stored && episode.stopped) {
    // Its end was stored at the stop (StoreEnd); the final map is left to store, and the
    // fleet's own totals if it reported them (still stopped: that is why it ended).
    EpisodeTotals reported = totals;
    reported.status = EpisodeStatus::kStopped;
    StoreOrOwe("the final map of episode " + EpisodeLabel(episode),
               [this, id = *episode.stored, step = episode.coordinator->step(),
                map = episode.coordinator->merged_map().ToOccupancyGrid(), reported,
                has_report = episode.report.has_value()] {
                 Transaction transaction(store_->database());
                 store_->SaveMapSnapshot(id, step, map);
                 if (has_report) store_->AmendStoppedEpisode(id, reported);
                 transaction.Commit();
               });
  } else if (episode.stored) {
    const Coordinator& coordinator = *episode.coordinator;
    OccupancyGrid map = coordinator.merged_map().ToOccupancyGrid();
    const int step = coordinator.step();
    // Kept to retry when the database refuses it now (see StoreOrOwe).
    StoreOrOwe("the end of episode " + EpisodeLabel(episode),
               [this, id = *episode.stored, step, map = std::move(map), totals, interrupted] {
                 Transaction transaction(store_->database());
                 store_->SaveMapSnapshot(id, step, map);
                 if (!interrupted) {  // else FinishRun marks it interrupted
                   if (totals.status == EpisodeStatus::kInterrupted) {
                     // An episode its fleet abandoned: stored as interrupted, with its last
                     // metrics.
                     store_->InterruptEpisode(id);
                   } else {
                     store_->EndEpisode(id, totals);
                   }
                 }
                 transaction.Commit();
               });
  }
  spdlog::info("episode {} ended after {} rounds", EpisodeLabel(episode), episode.rounds);
  if (!episode.stopped && HasWatchers()) {  // (a stopped one's end was told at the stop)
    wire::FleetEvent event;
    event.set_kind(wire::FleetEvent::EPISODE_ENDED);
    event.set_step(static_cast<uint32_t>(episode.coordinator->step()));
    event.set_known_share(KnownShare(episode.coordinator->merged_map()));
    event.set_end_reason(
        std::string(ToString(interrupted ? EpisodeStatus::kInterrupted : totals.status)));
    Emit(std::move(event));
  }
  if (live_view_) {
    const Coordinator& coordinator = *episode.coordinator;
    std::optional<OccupancyGrid> grid;
    live_view_->OnEpisodeEnded(
        episode.last_stamp_s, coordinator.step(),
        [&]() -> const OccupancyGrid& {
          if (!grid) grid = coordinator.merged_map().ToOccupancyGrid();
          return *grid;
        },
        episode.report ? std::optional<double>(episode.report->overlap()) : std::nullopt);
  }
  episode_.reset();
  // The episode's map, strategy and queues are freed; give the pages back to the system.
  ::malloc_trim(0);
}

void DecisionHub::CheckTimeouts() {
  const auto now = clock_();
  // Owed writes are retried once a second at most (each try may wait a busy timeout).
  if (!owed_.empty() && Seconds(now - last_owed_retry_) >= 1.0) {
    last_owed_retry_ = now;
    RetryOwedWrites();
  }
  // A first round waiting for a fleet_size that did not arrive starts when its wait is over.
  if (episode_ && config_.schedule == HubSchedule::kSync && episode_->rounds == 0 &&
      episode_->fleet_size > 0 &&
      Seconds(now - episode_->started_at) >= config_.first_round_timeout_s) {
    TryRound();
  }
  // A resumed episode's round waits for its robots until the grace period is over.
  if (episode_ && episode_->resume_until && now >= *episode_->resume_until) TryRound();
  // Disconnected robots not back within the silence timeout are dropped.
  if (episode_) {
    std::vector<RobotId> gone;
    for (const auto& [id, r] : episode_->robots) {
      if (r.active && !r.connected &&
          (r.drop_at ? now > *r.drop_at
                     : Seconds(now - r.disconnected_at) > config_.silence_timeout_s)) {
        gone.push_back(id);
      }
    }
    for (RobotId id : gone) {
      if (episode_)
        RobotLeaves(id, "lost (disconnected, not back within the silence timeout)",
                    /*dropped=*/true);
    }
  }
  std::vector<std::pair<SessionId, std::string>> expired;
  for (const auto& [id, s] : sessions_) {
    if (s.closing) continue;
    if (!s.robot && !s.is_operator && Seconds(now - s.opened) > config_.hello_timeout_s) {
      expired.emplace_back(id, "no hello within " + std::to_string(config_.hello_timeout_s) + " s");
    } else if (s.robot && Seconds(now - s.last_heard) > config_.silence_timeout_s &&
               !(episode_ && episode_->robots.count(*s.robot) &&
                 episode_->robots.at(*s.robot).pending_request)) {
      // (A robot waiting for its goal is waiting for us, not silent.)
      expired.emplace_back(id, "silent for more than " + std::to_string(config_.silence_timeout_s) +
                                   " s; the robot is dropped from the fleet");
    }
  }
  for (const auto& [id, why] : expired) {
    // (An earlier one's leaving may have closed this session already.)
    auto it = sessions_.find(id);
    if (it == sessions_.end()) continue;
    const std::optional<RobotId> robot = it->second.robot;
    Fail(id, Error::TIMEOUT, why);
    // Lost now, not when the transport gets round to closing: the others' cells and rounds
    // go on without it.
    it = sessions_.find(id);
    if (it != sessions_.end()) it->second.robot.reset();
    if (robot && episode_) RobotLeaves(*robot, "lost (silent)", /*dropped=*/true);
  }
}

void DecisionHub::Shutdown(const std::string& reason) {
  shut_down_ = true;
  for (auto& [id, s] : sessions_) {
    if (s.closing) continue;
    wire::ServerMessage bye;
    bye.mutable_bye()->set_reason(reason);
    s.sink->Send(bye);
    s.closing = true;
    s.sink->Close();
    s.robot.reset();
  }
  if (episode_) EndEpisode(/*interrupted=*/true);
  RetryOwedWrites();
}

}  // namespace vorex
