#include "server/dds_transport.h"

#include <algorithm>
#include <atomic>
#include <deque>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <thread>
#include <tuple>
#include <utility>
#include <variant>
#include <vector>

#include "proto/convert.h"
#include "proto/dds/convert.h"
#include "proto/dds/participant.h"

namespace vorex {
namespace {

using Clock = std::chrono::steady_clock;
using dds::Guid;

// A robot session's identity on DDS: the robot name and its participant.
using SessionKey = std::pair<std::string, Guid>;

// What the hub's thread hands the DDS thread.
struct CloseRequest {};
struct Outgoing {
  uint64_t session = 0;  // the transport's serial number of the session
  std::variant<wire::ServerMessage, CloseRequest> what;
};

// Shared between the DDS thread, the sinks and the map listener (which run on the hub's
// thread, possibly after the transport is gone).
// What the hub sends an operator's session: an event for rt/vorex/events, or the answer to a
// command for rt/vorex/command_answer (addressed to "to", with "request_id").
struct OperatorOutgoing {
  std::optional<Guid> to;  // unset: the events' session
  uint64_t request_id = 0;
  wire::ServerMessage message;
};

struct Mailbox {
  std::mutex mutex;
  bool stopped = false;
  dds_entity_t wakeup = 0;  // guard condition of the DDS thread's waitset
  std::deque<Outgoing> outgoing;
  std::deque<OperatorOutgoing> operator_outgoing;
  std::optional<dds::Sample<dds::OccupancyGridMsg>> map;  // the latest map not yet written

  void Wake() {  // with "mutex" held
    if (!stopped) dds_set_guardcondition(wakeup, true);
  }
};

// The session's hub-side state, touched only on the hub's thread (in posted functions).
struct HubSide {
  std::optional<SessionId> id;
};

class Sink : public SessionSink {
 public:
  Sink(std::weak_ptr<Mailbox> mailbox, uint64_t session, std::string robot, bool loopback,
       std::string peer_address)
      : mailbox_(std::move(mailbox)),
        session_(session),
        robot_(std::move(robot)),
        loopback_(loopback),
        peer_address_(std::move(peer_address)) {}

  void Send(const wire::ServerMessage& message) override { Push({session_, message}); }
  void Close() override { Push({session_, CloseRequest{}}); }
  bool IsLoopback() const override { return loopback_; }
  std::string Describe() const override { return "dds " + robot_; }
  // Where its participant runs (dds::AddressOfLocators): failed authentication is counted per
  // peer by this, not by robot name.
  std::string PeerAddress() const override { return "dds " + peer_address_; }

 private:
  void Push(Outgoing outgoing) {
    std::shared_ptr<Mailbox> mailbox = mailbox_.lock();
    if (!mailbox) return;
    std::lock_guard lock(mailbox->mutex);
    if (mailbox->stopped) return;
    mailbox->outgoing.push_back(std::move(outgoing));
    mailbox->Wake();
  }

  std::weak_ptr<Mailbox> mailbox_;
  uint64_t session_;
  std::string robot_;
  bool loopback_;
  std::string peer_address_;
};

// The hub-side session of an operator on DDS: the events' session (watching, to unset), or
// one command's (to: its sender), which lives for that command only.
class OperatorSink : public SessionSink {
 public:
  OperatorSink(std::weak_ptr<Mailbox> mailbox, std::optional<Guid> to, uint64_t request_id,
               bool loopback, std::string describe, std::string peer_address)
      : mailbox_(std::move(mailbox)),
        to_(to),
        request_id_(request_id),
        loopback_(loopback),
        describe_(std::move(describe)),
        peer_address_(std::move(peer_address)) {}

  void Send(const wire::ServerMessage& message) override {
    // The events' session forwards events; a command's session its answer (the welcome to its
    // hello is no answer; a refused hello's error is).
    const bool forward = to_ ? message.has_command_ack() || message.has_error()
                             : message.has_event() || message.has_error();
    if (!forward) return;
    std::shared_ptr<Mailbox> mailbox = mailbox_.lock();
    if (!mailbox) return;
    std::lock_guard lock(mailbox->mutex);
    if (mailbox->stopped) return;
    mailbox->operator_outgoing.push_back({to_, request_id_, message});
    mailbox->Wake();
  }
  void Close() override {}
  bool IsLoopback() const override { return loopback_; }
  std::string Describe() const override { return describe_; }
  std::string PeerAddress() const override { return "dds " + peer_address_; }

 private:
  std::weak_ptr<Mailbox> mailbox_;
  std::optional<Guid> to_;
  uint64_t request_id_;
  bool loopback_;
  std::string describe_;
  std::string peer_address_;
};

// A message of the robot's waiting for its turn.
struct Held {
  wire::ClientMessage message;
  uint32_t observations_before = 0;
  Clock::time_point since;
};

struct Session {
  uint64_t serial = 0;
  SessionKey key;
  std::shared_ptr<HubSide> hub_side = std::make_shared<HubSide>();
  std::shared_ptr<Sink> sink;
  // Order of the robot's messages.
  uint32_t next_seq = 0;  // 0: not known yet (set by the first ordered message)
  std::map<uint32_t, Held> held;
  uint32_t observations_delivered = 0;
  // What the Hello said.
  std::optional<wire::LidarSpec> declared_lidar;
  uint32_t robot_id = 0;  // from the Welcome the hub sent
  bool welcomed = false;
  // Set by the session's first Hello: true when it was an OdomHello_ (protocol version 2, no
  // start pose): the robot reads OdomGoal_ and MapAlignment_ instead of Goal_.
  std::optional<bool> odom;
  // An odom robot's latest MapAlignment while it says aligned: each of the robot's later
  // observations republishes it on rt/tf stamped with the observation's stamp.
  std::optional<wire::MapAlignment> alignment;
  // Messages to the robot wait until the server has discovered the robot's endpoints.
  bool ready = true;
  Clock::time_point hello_time;
  std::set<dds_entity_t> matched;  // the server's endpoints known to have matched the robot
  bool writers_only = false;       // only the server's writers need to have matched
  std::deque<std::variant<wire::ServerMessage, CloseRequest>> pending;
  uint32_t out_seq = 0;
  bool owns_robot_topics = false;
  // DDS Security: the Hello, held until this participant's writers of rt/<robot>/scan and
  // rt/<robot>/pose have matched (only an identity whose permissions allow those topics can
  // have them), so that the name a robot registers is one its certificate may use.
  std::optional<std::pair<wire::ClientMessage, dds::Order>> held_hello;
};

// The per-robot topics of one robot name, owned by the first session that said Hello with it.
struct RobotTopics {
  uint64_t owner = 0;  // session serial
  dds_entity_t scan_reader = 0;
  dds_entity_t pose_reader = 0;
  dds_entity_t goal_pose_writer = 0;
  dds_entity_t scan_condition = 0;
  dds_entity_t pose_condition = 0;
  // Scans (their float32 fields as doubles, restored when paired) and poses by header stamp.
  std::deque<std::pair<dds::TimeMsg, wire::LaserScan>> scans;
  std::deque<std::pair<dds::TimeMsg, wire::Pose2>> poses;
};

bool Earlier(const dds::TimeMsg& a, const dds::TimeMsg& b) {
  return std::tie(a.sec, a.nanosec) < std::tie(b.sec, b.nanosec);
}

// At most this many scans (or poses) wait for their partner [samples].
constexpr size_t kMaxUnpaired = 64;

}  // namespace

struct DdsTransport::Impl {
  Impl(FleetHub& hub, uint32_t domain, DdsTransportOptions options, Post post)
      : hub(hub),
        options(std::move(options)),
        post(std::move(post)),
        participant(domain, this->options.cyclone_config, this->options.security_enclave) {
    const dds_entity_t p = participant.handle();
    const dds::QosPtr session_qos = dds::SessionQos();
    auto reader = [&](const dds_topic_descriptor_t& d, const char* name) {
      return dds::Check(
          dds_create_reader(p, dds::MakeTopic(p, d, name), session_qos.get(), nullptr), name);
    };
    auto writer = [&](const dds_topic_descriptor_t& d, const char* name, const dds_qos_t* qos) {
      return dds::Check(dds_create_writer(p, dds::MakeTopic(p, d, name), qos, nullptr), name);
    };
    hello_reader = reader(vorex_msgs_msg_dds__Hello__desc, dds::kHelloTopic);
    odom_hello_reader = reader(vorex_msgs_msg_dds__OdomHello__desc, dds::kOdomHelloTopic);
    request_reader = reader(vorex_msgs_msg_dds__GoalRequest__desc, dds::kGoalRequestTopic);
    outcome_reader = reader(vorex_msgs_msg_dds__GoalOutcome__desc, dds::kGoalOutcomeTopic);
    report_reader = reader(vorex_msgs_msg_dds__EpisodeReport__desc, dds::kEpisodeReportTopic);
    bye_reader = reader(vorex_msgs_msg_dds__Bye__desc, dds::kByeTopic);
    welcome_writer =
        writer(vorex_msgs_msg_dds__Welcome__desc, dds::kWelcomeTopic, session_qos.get());
    goal_writer = writer(vorex_msgs_msg_dds__Goal__desc, dds::kGoalTopic, session_qos.get());
    odom_goal_writer =
        writer(vorex_msgs_msg_dds__OdomGoal__desc, dds::kOdomGoalTopic, session_qos.get());
    alignment_writer =
        writer(vorex_msgs_msg_dds__MapAlignment__desc, dds::kAlignmentTopic, session_qos.get());
    tf_writer = writer(tf2_msgs_msg_dds__TFMessage__desc, dds::kTfTopic, dds::TfQos().get());
    error_writer = writer(vorex_msgs_msg_dds__Error__desc, dds::kErrorTopic, session_qos.get());
    server_bye_writer =
        writer(vorex_msgs_msg_dds__ServerBye__desc, dds::kServerByeTopic, session_qos.get());
    map_writer = writer(nav_msgs_msg_dds__OccupancyGrid__desc, dds::kMapTopic, dds::MapQos().get());
    command_reader = reader(vorex_msgs_msg_dds__OperatorCommand__desc, dds::kCommandTopic);
    // Transient local, as the events: an answer written before this writer has matched the
    // operator's reader (discovery is not symmetric in time) still reaches it.
    answer_writer = writer(vorex_msgs_msg_dds__CommandAnswer__desc, dds::kCommandAnswerTopic,
                           dds::EventsQos().get());
    events_writer =
        writer(vorex_msgs_msg_dds__FleetEvent__desc, dds::kEventsTopic, dds::EventsQos().get());
    participants_reader =
        dds::Check(dds_create_reader(p, DDS_BUILTIN_TOPIC_DCPSPARTICIPANT, nullptr, nullptr),
                   "DCPSParticipant reader");

    waitset = dds::Check(dds_create_waitset(p), "dds_create_waitset");
    mailbox->wakeup = dds::Check(dds_create_guardcondition(p), "dds_create_guardcondition");
    dds::Check(dds_waitset_attach(waitset, mailbox->wakeup, 0), "dds_waitset_attach");
    for (dds_entity_t r : {hello_reader, odom_hello_reader, request_reader, outcome_reader,
                           report_reader, bye_reader, participants_reader, command_reader}) {
      Watch(r);
    }

    std::weak_ptr<Mailbox> weak = mailbox;
    this->post([&hub = this->hub, weak] {
      hub.SetMapListener([weak](const OccupancyGrid& map, double stamp_s) {
        std::shared_ptr<Mailbox> m = weak.lock();
        if (!m) return;
        dds::Sample<dds::OccupancyGridMsg> sample = dds::ToDds(map, stamp_s);
        std::lock_guard lock(m->mutex);
        if (m->stopped) return;
        m->map.reset();
        m->map.emplace(std::move(sample));
        m->Wake();
      });
    });
    // The events' session: one watching operator of the hub's own, whose events go out on
    // rt/vorex/events (with the daemon's operator token, or from "loopback" without one).
    this->post([&hub = this->hub, events = events_session,
                sink = std::make_shared<OperatorSink>(weak, std::nullopt, 0, true,
                                                      "dds rt/vorex/events", "rt/vorex/events"),
                token = this->options.operator_token] {
      events->id = hub.Open(sink);
      wire::ClientMessage hello;
      hello.mutable_operator_hello()->set_protocol_version(wire::kProtocolVersion);
      hello.mutable_operator_hello()->set_operator_token(token);
      hello.mutable_operator_hello()->set_client_name("dds rt/vorex/events");
      hello.mutable_operator_hello()->set_watch(true);
      hub.Receive(*events->id, hello);
    });
    thread = std::thread([this] { Run(); });
  }

  ~Impl() {
    stop = true;
    {
      std::lock_guard lock(mailbox->mutex);
      mailbox->Wake();
    }
    thread.join();
    {
      std::lock_guard lock(mailbox->mutex);
      mailbox->stopped = true;
    }
    for (auto& [serial, session] : sessions) PostClosed(*session);
    post([&hub = hub, events = events_session] {
      if (events->id) hub.Closed(*events->id);
    });
    post([&hub = hub] { hub.SetMapListener({}); });
    // participant's destructor deletes every entity, then the domain if it is the last.
  }

  dds_entity_t Watch(dds_entity_t reader) {
    const dds_entity_t condition =
        dds::Check(dds_create_readcondition(reader, DDS_ANY_STATE), "dds_create_readcondition");
    dds::Check(dds_waitset_attach(waitset, condition, 0), "dds_waitset_attach");
    return condition;
  }

  // ---------------------------------------------------------------------------------------
  // The DDS thread.

  void Run() {
    std::vector<dds_attach_t> triggered(16);
    while (!stop) {
      const bool gating = std::any_of(sessions.begin(), sessions.end(),
                                      [](const auto& s) { return !s.second->ready; });
      const bool holding = std::any_of(sessions.begin(), sessions.end(),
                                       [](const auto& s) { return !s.second->held.empty(); });
      const dds_duration_t wait = gating ? DDS_MSECS(5) : holding ? DDS_MSECS(50) : DDS_MSECS(200);
      dds_waitset_wait(waitset, triggered.data(), triggered.size(), wait);
      bool woken = false;
      dds_take_guardcondition(mailbox->wakeup, &woken);
      if (stop) break;
      // Writers are learnt before their samples are taken (a robot's last message, a Bye,
      // may be taken after its writer is gone), and participants that left are handled after
      // the messages they sent before leaving.
      LearnWriters();
      TakeHellos();
      TakeSessionMessages();
      TakeObservations();
      TakeCommands();
      TakeParticipants();
      CheckIncompatibleQos();
      DrainMailbox();
      CheckGates();
      ReleaseOverdue();
    }
  }

  void TakeParticipants() {
    dds::TakeAll<dds_builtintopic_participant_t>(
        participants_reader,
        [&](const dds_builtintopic_participant_t& p, const dds_sample_info_t& info) {
          if (info.valid_data) {
            known_participants[info.instance_handle] = dds::ToGuid(p.key);
          }
          if (info.instance_state != DDS_IST_ALIVE) {
            auto it = known_participants.find(info.instance_handle);
            if (it == known_participants.end()) return;
            ParticipantLost(it->second);
            known_participants.erase(it);
          }
        });
  }

  // A writer whose QoS a reader cannot match is never matched, and its samples never arrive:
  // say so, naming the topic and the policy. A robot whose scans (or poses) therefore cannot
  // reach the server at all is refused (BAD_VALUE): every goal it got would be without a
  // target.
  void CheckIncompatibleQos() {
    for (auto& [robot, topics] : robot_topics) {
      const std::string scan_qos =
          options.reliable_scans ? "reliable, keep all" : "best effort, keep last 10";
      const std::string scan_hint =
          options.reliable_scans ? "; a best-effort (SensorDataQoS) scan publisher needs vorexd "
                                   "--dds-best-effort-scans (dds.reliable_scans: false)"
                                 : "";
      for (auto [reader, topic, qos, hint] :
           {std::tuple{topics.scan_reader, dds::ScanTopic(robot), scan_qos, scan_hint},
            std::tuple{topics.pose_reader, dds::PoseTopic(robot), std::string("reliable, keep all"),
                       std::string("; publish it reliable")}}) {
        const std::optional<dds::IncompatibleQos> bad = dds::TakeIncompatibleQos(reader);
        if (!bad) continue;
        const std::string text = topic +
                                 ": a writer's QoS is incompatible with the server's reader (" +
                                 bad->policy + "; the server reads it " + qos + hint + ")";
        Log("robot \"" + robot + "\": " + text);
        auto owner = sessions.find(topics.owner);
        if (owner != sessions.end() && dds::MatchedCount(reader, false) == 0) {
          PostReject(*owner->second, wire::Error::BAD_VALUE, text);
        }
      }
    }
    for (auto [reader, topic] : {std::pair{hello_reader, dds::kHelloTopic},
                                 {odom_hello_reader, dds::kOdomHelloTopic},
                                 {request_reader, dds::kGoalRequestTopic},
                                 {outcome_reader, dds::kGoalOutcomeTopic},
                                 {report_reader, dds::kEpisodeReportTopic},
                                 {bye_reader, dds::kByeTopic},
                                 {command_reader, dds::kCommandTopic}}) {
      if (const std::optional<dds::IncompatibleQos> bad = dds::TakeIncompatibleQos(reader)) {
        Log(std::string(topic) + ": a writer's QoS is incompatible with the server's reader (" +
            bad->policy + "; the server reads it reliable, volatile, keep all)");
      }
    }
  }

  void Log(const std::string& line) const {
    if (options.log) options.log("dds: " + line);
  }

  void ParticipantLost(const Guid& guid) {
    std::vector<uint64_t> lost;
    for (auto& [serial, session] : sessions) {
      if (session->key.second == guid) {
        lost.push_back(serial);
        Log("robot \"" + session->key.first + "\": its participant left the domain");
      }
    }
    for (uint64_t serial : lost) EndSession(serial);
    for (auto it = closed_keys.begin(); it != closed_keys.end();) {
      it = it->second == guid ? closed_keys.erase(it) : std::next(it);
    }
    for (auto it = writers.begin(); it != writers.end();) {
      it = it->second == guid ? writers.erase(it) : std::next(it);
    }
  }

  // Remembers the participant of every writer matched with the session readers.
  void LearnWriters() {
    std::vector<dds_instance_handle_t> handles(256);
    for (dds_entity_t reader : {hello_reader, odom_hello_reader, request_reader, outcome_reader,
                                report_reader, bye_reader}) {
      dds_return_t n = dds_get_matched_publications(reader, handles.data(), handles.size());
      if (n > static_cast<dds_return_t>(handles.size())) {
        handles.resize(static_cast<size_t>(n));
        n = dds_get_matched_publications(reader, handles.data(), handles.size());
      }
      for (dds_return_t i = 0; i < n && i < static_cast<dds_return_t>(handles.size()); ++i) {
        if (writers.contains(handles[i])) continue;
        if (std::optional<Guid> guid = dds::WriterParticipant(reader, handles[i])) {
          writers[handles[i]] = *guid;
        }
      }
    }
  }

  // The participant of the writer of a sample: known from LearnWriters, or looked up now.
  std::optional<Guid> Sender(dds_entity_t reader, const dds_sample_info_t& info) {
    auto it = writers.find(info.publication_handle);
    if (it != writers.end()) return it->second;
    std::optional<Guid> guid = dds::WriterParticipant(reader, info.publication_handle);
    if (guid) writers[info.publication_handle] = *guid;
    return guid;
  }

  void TakeHellos() {
    TakeHellos<dds::HelloMsg>(hello_reader, false);
    TakeHellos<dds::OdomHelloMsg>(odom_hello_reader, true);
  }

  // Hello_ from "reader", or OdomHello_ (an odom robot's Hello, "odom") from it.
  template <class Msg>
  void TakeHellos(dds_entity_t reader, bool odom) {
    dds::TakeAll<Msg>(reader, [&](const Msg& m, const dds_sample_info_t& info) {
      if (!info.valid_data) return;
      const std::optional<Guid> guid = Sender(reader, info);
      if (!guid) return;  // the robot is gone already
      SessionKey key{m.robot_name == nullptr ? "" : m.robot_name, *guid};
      closed_keys.erase(key);
      Session* session = Find(key);
      const wire::ClientMessage hello = dds::FromDds(m);
      if (session == nullptr) {
        session = &OpenSession(key, m.seq);
        session->declared_lidar = hello.hello().spec().lidar();
        session->ready = !m.await_discovery;
        session->hello_time = Clock::now();
        session->odom = odom;
        if (!robot_topics.contains(key.first)) MakeRobotTopics(*session);
        if (!options.security_enclave.empty()) {
          session->held_hello.emplace(hello, dds::Order{m.seq, 0});
          return;
        }
      }
      // The first Hello of a session says which kind of robot it is (a second one is refused).
      if (!session->odom) session->odom = odom;
      if (session->held_hello) return;  // a repeated Hello while the first is held
      Deliver(*session, hello, {m.seq, 0});
    });
  }

  // Each command is a session of its own on the hub: opened, said hello with the command's
  // token, commanded, closed, in one posted function (so nothing else runs in between). Its
  // answer goes to the sender's participant.
  void TakeCommands() {
    dds::TakeAll<dds::OperatorCommandMsg>(
        command_reader, [&](const dds::OperatorCommandMsg& m, const dds_sample_info_t& info) {
          if (!info.valid_data) return;
          const std::optional<Guid> guid = Sender(command_reader, info);
          if (!guid) return;
          dds::OperatorCommandInfo command = dds::FromDds(m);
          const bool loopback = options.peers_are_loopback || participant.builtin_loopback() ||
                                OnThisHost(participant.PeerHostOf(*guid));
          auto sink = std::make_shared<OperatorSink>(
              mailbox, *guid, command.command.request_id(), loopback,
              "dds operator \"" + command.client_name + "\"", participant.PeerAddressOf(*guid));
          post([&hub = hub, sink, command = std::move(command)] {
            const SessionId id = hub.Open(sink);
            wire::ClientMessage hello;
            hello.mutable_operator_hello()->set_protocol_version(wire::kProtocolVersion);
            hello.mutable_operator_hello()->set_operator_token(command.token);
            hello.mutable_operator_hello()->set_client_name(command.client_name);
            hub.Receive(id, hello);
            wire::ClientMessage message;
            *message.mutable_command() = command.command;
            hub.Receive(id, message);  // ignored when the hello was refused
            hub.Closed(id);
          });
        });
  }

  void TakeSessionMessages() {
    auto take = [&](dds_entity_t reader, auto tag) {
      using Msg = decltype(tag);
      dds::TakeAll<Msg>(reader, [&](const Msg& m, const dds_sample_info_t& info) {
        if (!info.valid_data) return;
        const std::optional<Guid> guid = Sender(reader, info);
        if (!guid) return;
        SessionKey key{m.robot_name == nullptr ? "" : m.robot_name, *guid};
        if (closed_keys.contains(key)) return;  // after Close, as bytes after a TCP close
        Session* session = Find(key);
        if (session == nullptr) {  // a message before any Hello: the hub will answer it
          session = &OpenSession(key, m.seq);
          session->ready = false;  // until the robot's readers of our answers are discovered
          session->writers_only = true;
          session->hello_time = Clock::now();
        }
        if (m.seq == 0) {
          // Unnumbered (a plain ROS 2 robot): the observations the robot sent before this
          // message are in the scan and pose readers by now (one participant's samples arrive
          // in the order sent); hand them on first, as on TCP.
          auto topics = robot_topics.find(key.first);
          if (topics != robot_topics.end()) TakeObservations(topics->second);
        }
        Deliver(*session, dds::FromDds(m), {m.seq, m.observations_before});
      });
    };
    take(request_reader, dds::GoalRequestMsg{});
    take(outcome_reader, dds::GoalOutcomeMsg{});
    take(report_reader, dds::EpisodeReportMsg{});
    take(bye_reader, dds::ByeMsg{});
  }

  void TakeObservations() {
    for (auto& [robot, topics] : robot_topics) TakeObservations(topics);
  }

  // Takes the scans and poses "topics" holds and hands on those that pair up.
  void TakeObservations(RobotTopics& topics) {
    dds::TakeAll<dds::LaserScanMsg>(topics.scan_reader, [&](const dds::LaserScanMsg& m,
                                                            const dds_sample_info_t& info) {
      if (!info.valid_data) return;
      if (topics.scans.size() == kMaxUnpaired) topics.scans.pop_front();
      dds::PoseStampedMsg no_pose{};
      topics.scans.emplace_back(m.header.stamp, dds::FromDds(m, no_pose, 0, std::nullopt).scan());
    });
    dds::TakeAll<dds::PoseStampedMsg>(topics.pose_reader, [&](const dds::PoseStampedMsg& m,
                                                              const dds_sample_info_t& info) {
      if (!info.valid_data) return;
      if (topics.poses.size() == kMaxUnpaired) topics.poses.pop_front();
      dds::LaserScanMsg no_scan{};
      topics.poses.emplace_back(m.header.stamp, dds::FromDds(no_scan, m, 0, std::nullopt).pose());
    });
    Pair(topics);
  }

  void Pair(RobotTopics& topics) {
    while (!topics.scans.empty() && !topics.poses.empty()) {
      auto& [scan_stamp, scan] = topics.scans.front();
      auto& [pose_stamp, pose] = topics.poses.front();
      if (Earlier(scan_stamp, pose_stamp)) {
        topics.scans.pop_front();  // its pose will not come: poses arrive in order
        continue;
      }
      if (Earlier(pose_stamp, scan_stamp)) {
        topics.poses.pop_front();
        continue;
      }
      auto owner = sessions.find(topics.owner);
      // A robot's scan and pose topics are its ROS 2 topics, not session messages: what they
      // carry before the robot is welcomed (a ROS 2 robot streams regardless) is not handed on.
      if (owner != sessions.end() && owner->second->welcomed) {
        Session& session = *owner->second;
        wire::ClientMessage message;
        wire::Observation* o = message.mutable_observation();
        o->set_robot_id(session.robot_id);
        o->set_stamp_s(dds::FromTime(scan_stamp));
        *o->mutable_pose() = pose;
        *o->mutable_scan() = RestoreDeclared(std::move(scan), session.declared_lidar);
        PostReceive(session, std::move(message));
        ++session.observations_delivered;
        if (session.alignment) {
          // tf lookups need map -> odom at the robot's own stamps (its odom -> base_link's):
          // the estimate again, at this observation's, as a localizer republishes it.
          WriteSample(tf_writer,
                      dds::MapToOdomTf(*session.alignment, session.key.first, scan_stamp),
                      "tf of " + session.key.first);
        }
        Release(session);
      }
      topics.scans.pop_front();
      topics.poses.pop_front();
    }
  }

  // The scan with its float32 fields replaced by the robot's declared doubles where they match.
  static wire::LaserScan RestoreDeclared(wire::LaserScan scan,
                                         const std::optional<wire::LidarSpec>& declared) {
    if (!declared) return scan;
    dds::LaserScanMsg floats{};
    floats.angle_min = static_cast<float>(scan.angle_min());
    floats.angle_increment = static_cast<float>(scan.angle_increment());
    floats.range_min = static_cast<float>(scan.range_min());
    floats.range_max = static_cast<float>(scan.range_max());
    dds::PoseStampedMsg no_pose{};
    const wire::LaserScan restored = dds::FromDds(floats, no_pose, 0, declared).scan();
    scan.set_angle_min(restored.angle_min());
    scan.set_angle_increment(restored.angle_increment());
    scan.set_range_min(restored.range_min());
    scan.set_range_max(restored.range_max());
    return scan;
  }

  // ---------------------------------------------------------------------------------------
  // Sessions.

  Session* Find(const SessionKey& key) {
    auto it = by_key.find(key);
    return it == by_key.end() ? nullptr : sessions.at(it->second).get();
  }

  static bool OnThisHost(dds::PeerHost host) {
    return host == dds::PeerHost::kLoopback || host == dds::PeerHost::kThisProcess;
  }

  Session& OpenSession(const SessionKey& key, uint32_t first_seq) {
    auto session = std::make_unique<Session>();
    session->serial = ++last_serial;
    session->key = key;
    session->next_seq = first_seq;
    session->sink =
        std::make_shared<Sink>(mailbox, session->serial, key.first,
                               options.peers_are_loopback || participant.builtin_loopback() ||
                                   OnThisHost(participant.PeerHostOf(key.second)),
                               participant.PeerAddressOf(key.second));
    post([&hub = hub, hub_side = session->hub_side, sink = session->sink] {
      hub_side->id = hub.Open(sink);
    });
    Session& ref = *session;
    by_key[key] = session->serial;
    sessions[session->serial] = std::move(session);
    return ref;
  }

  void MakeRobotTopics(Session& session) {
    const dds_entity_t p = participant.handle();
    const std::string& robot = session.key.first;
    RobotTopics topics;
    topics.owner = session.serial;
    try {
      topics.scan_reader = dds::Check(
          dds_create_reader(
              p, dds::MakeTopic(p, sensor_msgs_msg_dds__LaserScan__desc, dds::ScanTopic(robot)),
              dds::ScanReaderQos(options.reliable_scans).get(), nullptr),
          "scan reader");
      topics.pose_reader = dds::Check(
          dds_create_reader(
              p, dds::MakeTopic(p, geometry_msgs_msg_dds__PoseStamped__desc, dds::PoseTopic(robot)),
              dds::SessionQos().get(), nullptr),
          "pose reader");
      topics.goal_pose_writer =
          dds::Check(dds_create_writer(p,
                                       dds::MakeTopic(p, geometry_msgs_msg_dds__PoseStamped__desc,
                                                      dds::GoalPoseTopic(robot)),
                                       dds::GoalPoseQos().get(), nullptr),
                     "goal_pose writer");
      topics.scan_condition = Watch(topics.scan_reader);
      topics.pose_condition = Watch(topics.pose_reader);
    } catch (const dds::DdsError& e) {
      // A robot name that is not a valid topic name: the hub rejects the Hello anyway.
      Log("robot \"" + robot + "\": no topics for it: " + e.what());
      DeleteRobotTopics(topics);
      return;
    }
    session.owns_robot_topics = true;
    robot_topics.emplace(robot, std::move(topics));
  }

  void DeleteRobotTopics(RobotTopics& topics) {
    for (dds_entity_t condition : {topics.scan_condition, topics.pose_condition}) {
      if (condition > 0) dds_waitset_detach(waitset, condition);
    }
    for (dds_entity_t e : {topics.scan_reader, topics.pose_reader, topics.goal_pose_writer}) {
      if (e > 0) dds_delete(e);  // deleting a reader deletes its conditions
    }
  }

  // Hands a message on in the robot's order (see vorex_msgs.idl).
  void Deliver(Session& session, wire::ClientMessage message, dds::Order order) {
    if (order.seq == 0) {
      PostReceive(session, std::move(message));
      return;
    }
    if (session.next_seq == 0) session.next_seq = order.seq;
    if (order.seq < session.next_seq) {
      PostReceive(session, std::move(message));  // a robot that restarted its numbering
      return;
    }
    session.held[order.seq] = Held{std::move(message), order.observations_before, Clock::now()};
    Release(session);
  }

  void Release(Session& session) {
    for (;;) {
      auto it = session.held.find(session.next_seq);
      if (it == session.held.end()) return;
      if (it->second.observations_before > session.observations_delivered) return;
      PostReceive(session, std::move(it->second.message));
      session.held.erase(it);
      ++session.next_seq;
    }
  }

  // Messages held past the hold timeout go on: a lost scan, or a gap in the numbering.
  void ReleaseOverdue() {
    const Clock::time_point now = Clock::now();
    for (auto& [serial, session] : sessions) {
      while (!session->held.empty()) {
        auto first = session->held.begin();
        if (now - first->second.since < options.hold_timeout) break;
        Log("robot \"" + session->key.first + "\": message " + std::to_string(first->first) +
            " handed on after waiting " + std::to_string(options.hold_timeout.count()) +
            " ms for the observations sent before it (" +
            std::to_string(first->second.observations_before) + " sent, " +
            std::to_string(session->observations_delivered) + " received)");
        session->next_seq = first->first;
        session->observations_delivered =
            std::max(session->observations_delivered, first->second.observations_before);
        Release(*session);
      }
    }
  }

  void PostReceive(Session& session, wire::ClientMessage message) {
    post([&hub = hub, hub_side = session.hub_side, message = std::move(message)] {
      if (hub_side->id) hub.Receive(*hub_side->id, message);
    });
  }

  void PostReject(Session& session, wire::Error::Code code, std::string message) {
    post([&hub = hub, hub_side = session.hub_side, code, message = std::move(message)] {
      if (hub_side->id) hub.Reject(*hub_side->id, code, message);
    });
  }

  void PostClosed(Session& session) {
    post([&hub = hub, hub_side = session.hub_side] {
      if (hub_side->id) hub.Closed(*hub_side->id);
    });
  }

  // The session is over (closed by the hub, or the robot gone): the hub hears Closed.
  void EndSession(uint64_t serial) {
    auto it = sessions.find(serial);
    if (it == sessions.end()) return;
    Session& session = *it->second;
    PostClosed(session);
    if (session.owns_robot_topics) {
      auto topics = robot_topics.find(session.key.first);
      if (topics != robot_topics.end()) {
        DeleteRobotTopics(topics->second);
        robot_topics.erase(topics);
      }
    }
    by_key.erase(session.key);
    sessions.erase(it);
  }

  // ---------------------------------------------------------------------------------------
  // To the robots.

  void DrainMailbox() {
    std::deque<Outgoing> outgoing;
    std::optional<dds::Sample<dds::OccupancyGridMsg>> map;
    {
      std::lock_guard lock(mailbox->mutex);
      outgoing.swap(mailbox->outgoing);
      if (mailbox->map) {
        map.emplace(std::move(*mailbox->map));
        mailbox->map.reset();
      }
    }
    if (map) WriteSample(map_writer, *map, "map");
    std::deque<OperatorOutgoing> operator_outgoing;
    {
      std::lock_guard lock(mailbox->mutex);
      operator_outgoing.swap(mailbox->operator_outgoing);
    }
    for (const OperatorOutgoing& o : operator_outgoing) {
      if (!o.to) {
        if (o.message.has_event()) {
          WriteSample(events_writer, dds::ToDds(o.message.event()), "an event");
        } else {  // the events' session was refused (the daemon's own operator token?)
          Log("rt/vorex/events: the hub refused the events' session: " +
              o.message.error().message());
        }
        continue;
      }
      WriteSample(answer_writer, dds::ToDds(o.message, o.request_id, *o.to), "a command's answer");
    }
    std::set<uint64_t> touched;
    for (Outgoing& o : outgoing) {
      auto it = sessions.find(o.session);
      if (it == sessions.end()) continue;  // gone already
      it->second->pending.push_back(std::move(o.what));
      touched.insert(o.session);
    }
    for (uint64_t serial : touched) Flush(serial);
  }

  void CheckGates() {
    std::vector<uint64_t> opened;
    for (auto& [serial, session] : sessions) {
      if (session->ready) continue;
      if (Clock::now() - session->hello_time >= options.discovery_timeout || Discovered(*session)) {
        session->ready = true;
        opened.push_back(serial);
      }
    }
    // Their writers are all matched now: learn them before the robots can use them.
    if (!opened.empty()) LearnWriters();
    for (uint64_t serial : opened) Flush(serial);
    ReleaseHeldHellos();
  }

  // DDS Security: a held Hello goes to the hub once the robot's own scan and pose writers
  // have matched; when they have not by the discovery timeout, the robot is refused.
  void ReleaseHeldHellos() {
    for (auto& [serial, session] : sessions) {
      if (!session->held_hello) continue;
      const auto topics = robot_topics.find(session->key.first);
      const Guid& guid = session->key.second;
      const bool own = topics != robot_topics.end() &&
                       dds::MatchedWith(topics->second.scan_reader, false, guid) &&
                       dds::MatchedWith(topics->second.pose_reader, false, guid);
      if (own) {
        auto [message, order] = std::move(*session->held_hello);
        session->held_hello.reset();
        Deliver(*session, std::move(message), order);
      } else if (Clock::now() - session->hello_time >= options.discovery_timeout) {
        session->held_hello.reset();
        const std::string robot = session->key.first;
        post([&hub = hub, hub_side = session->hub_side, robot] {
          if (hub_side->id) {
            hub.RefuseAuthentication(
                *hub_side->id,
                "hello.robot_name: \"" + robot + "\": no writer of rt/" + robot + "/scan and rt/" +
                    robot +
                    "/pose from this participant matched; with DDS Security a robot may "
                    "register only the name its permissions give it",
                true);
          }
        });
      }
    }
  }

  // Whether the server has discovered every endpoint of the session's robot. Endpoints found
  // matched are remembered, so each is looked up only until it matches.
  bool Discovered(Session& session) const {
    const Guid& guid = session.key.second;
    auto matched = [&](dds_entity_t endpoint, bool is_writer) {
      if (session.matched.contains(endpoint)) return true;
      if (!dds::MatchedWith(endpoint, is_writer, guid)) return false;
      session.matched.insert(endpoint);
      return true;
    };
    const bool odom = session.odom.value_or(false);
    for (dds_entity_t w :
         {welcome_writer, odom ? odom_goal_writer : goal_writer, error_writer, server_bye_writer}) {
      if (!matched(w, true)) return false;
    }
    if (odom && !matched(alignment_writer, true)) return false;
    if (session.writers_only) return true;
    // Not report_reader: rt/vorex/episode_report is for simulators, and a real robot has no
    // writer on it (a simulator sends its one report long after discovery is over).
    for (dds_entity_t r : {request_reader, outcome_reader, bye_reader}) {
      if (!matched(r, false)) return false;
    }
    if (session.owns_robot_topics) {
      const RobotTopics& topics = robot_topics.at(session.key.first);
      if (!matched(topics.scan_reader, false) || !matched(topics.pose_reader, false)) return false;
    }
    return true;
  }

  void Flush(uint64_t serial) {
    auto it = sessions.find(serial);
    if (it == sessions.end()) return;
    Session& session = *it->second;
    if (!session.ready) return;
    while (!session.pending.empty()) {
      auto what = std::move(session.pending.front());
      session.pending.pop_front();
      if (std::holds_alternative<CloseRequest>(what)) {
        closed_keys.insert(session.key);
        EndSession(serial);
        return;
      }
      Write(session, std::get<wire::ServerMessage>(what));
    }
  }

  // A failed write (the robot's reader gone, or blocked past max_blocking) loses the sample;
  // the robot's disappearance, if that is the cause, closes its session.
  template <class Msg>
  void WriteSample(dds_entity_t writer, const dds::Sample<Msg>& sample, const std::string& what) {
    const dds_return_t rc = dds_write(writer, &sample.msg);
    if (rc != DDS_RETCODE_OK) Log("writing " + what + " failed: " + dds_strretcode(rc));
  }

  void Write(Session& session, const wire::ServerMessage& message) {
    const dds::Address to{session.key.first, session.key.second, ++session.out_seq};
    switch (message.message_case()) {
      case wire::ServerMessage::kWelcome:
        session.robot_id = message.welcome().robot_id();
        session.welcomed = true;
        WriteSample(welcome_writer, dds::ToDds(message.welcome(), to), "welcome to " + to.robot);
        break;
      case wire::ServerMessage::kGoal: {
        const wire::Goal& goal = message.goal();
        if (session.odom.value_or(false)) {
          WriteSample(odom_goal_writer, dds::OdomGoal(goal, to), "goal to " + to.robot);
        } else {
          // A robot with a start pose: its goals are in "map" and have no odom target, which
          // is all Goal_ (version 1's type) can say.
          WriteSample(goal_writer, dds::ToDds(goal, to), "goal to " + to.robot);
        }
        auto topics = robot_topics.find(session.key.first);
        if (goal.has_target() && session.owns_robot_topics && topics != robot_topics.end()) {
          WriteSample(topics->second.goal_pose_writer, dds::GoalPose(goal, to.robot),
                      "goal_pose of " + to.robot);
        }
        break;
      }
      case wire::ServerMessage::kAlignment: {
        if (!session.odom.value_or(false)) {
          // Only odom robots read rt/vorex/alignment; the hub sends none to another.
          Log("robot \"" + to.robot + "\": a MapAlignment for a robot with a start pose not sent");
          --session.out_seq;
          break;
        }
        const wire::MapAlignment& alignment = message.alignment();
        WriteSample(alignment_writer, dds::ToDds(alignment, to), "alignment to " + to.robot);
        if (alignment.aligned() && alignment.has_map_from_odom()) {
          WriteSample(tf_writer, dds::MapToOdomTf(alignment, to.robot), "tf of " + to.robot);
          session.alignment = alignment;
        } else {
          session.alignment.reset();
        }
        break;
      }
      case wire::ServerMessage::kError:
        WriteSample(error_writer, dds::ToDds(message.error(), to), "error to " + to.robot);
        break;
      case wire::ServerMessage::kBye:
        WriteSample(server_bye_writer, dds::ToDds(message.bye(), to), "bye to " + to.robot);
        break;
      case wire::ServerMessage::kOperatorWelcome:
      case wire::ServerMessage::kCommandAck:
      case wire::ServerMessage::kStatus:
      case wire::ServerMessage::kEvent:
        // Operator messages: a DDS robot session never says OperatorHello, so the hub sends
        // it none of these.
      case wire::ServerMessage::MESSAGE_NOT_SET:
        --session.out_seq;  // nothing to send
        break;
    }
  }

  FleetHub& hub;
  DdsTransportOptions options;
  Post post;
  dds::Participant participant;
  std::shared_ptr<Mailbox> mailbox = std::make_shared<Mailbox>();
  std::atomic<bool> stop = false;
  std::thread thread;

  dds_entity_t hello_reader = 0, odom_hello_reader = 0, request_reader = 0, outcome_reader = 0,
               report_reader = 0, bye_reader = 0, participants_reader = 0;
  dds_entity_t welcome_writer = 0, goal_writer = 0, error_writer = 0, server_bye_writer = 0,
               map_writer = 0, odom_goal_writer = 0, alignment_writer = 0, tf_writer = 0;
  dds_entity_t command_reader = 0, answer_writer = 0, events_writer = 0;
  std::shared_ptr<HubSide> events_session = std::make_shared<HubSide>();
  dds_entity_t waitset = 0;

  // DDS thread only.
  uint64_t last_serial = 0;
  std::map<uint64_t, std::unique_ptr<Session>> sessions;
  std::map<SessionKey, uint64_t> by_key;
  std::set<SessionKey> closed_keys;
  std::map<std::string, RobotTopics> robot_topics;
  std::map<dds_instance_handle_t, Guid> known_participants;
  std::map<dds_instance_handle_t, Guid> writers;  // publication handle -> its participant
};

DdsTransport::DdsTransport(FleetHub& hub, uint32_t domain, DdsTransportOptions options, Post post)
    : impl_(std::make_unique<Impl>(hub, domain, std::move(options), std::move(post))) {}

DdsTransport::~DdsTransport() = default;

uint32_t DdsTransport::domain() const { return impl_->participant.domain(); }

}  // namespace vorex
