#include "client/dds_link.h"

#include <algorithm>
#include <map>
#include <optional>
#include <thread>
#include <utility>
#include <vector>

#include "proto/dds/convert.h"
#include "proto/dds/participant.h"
#include "proto/framing.h"

namespace vorex {
namespace {

using Clock = std::chrono::steady_clock;

class DdsLink : public RobotLink {
 public:
  DdsLink(uint32_t domain, DdsLinkOptions options)
      : options_(std::move(options)), describe_("dds://" + std::to_string(domain)) {
    try {
      participant_.emplace(domain, options_.cyclone_config, options_.security_enclave);
      const dds_entity_t p = participant_->handle();
      const dds::QosPtr qos = dds::SessionQos();
      auto writer = [&](const dds_topic_descriptor_t& d, const char* name) {
        return dds::Check(dds_create_writer(p, dds::MakeTopic(p, d, name), qos.get(), nullptr),
                          name);
      };
      auto reader = [&](const dds_topic_descriptor_t& d, const char* name) {
        return dds::Check(dds_create_reader(p, dds::MakeTopic(p, d, name), qos.get(), nullptr),
                          name);
      };
      hello_writer_ = writer(vorex_msgs_msg_dds__Hello__desc, dds::kHelloTopic);
      request_writer_ = writer(vorex_msgs_msg_dds__GoalRequest__desc, dds::kGoalRequestTopic);
      outcome_writer_ = writer(vorex_msgs_msg_dds__GoalOutcome__desc, dds::kGoalOutcomeTopic);
      report_writer_ = writer(vorex_msgs_msg_dds__EpisodeReport__desc, dds::kEpisodeReportTopic);
      bye_writer_ = writer(vorex_msgs_msg_dds__Bye__desc, dds::kByeTopic);
      welcome_reader_ = reader(vorex_msgs_msg_dds__Welcome__desc, dds::kWelcomeTopic);
      goal_reader_ = reader(vorex_msgs_msg_dds__Goal__desc, dds::kGoalTopic);
      error_reader_ = reader(vorex_msgs_msg_dds__Error__desc, dds::kErrorTopic);
      server_bye_reader_ = reader(vorex_msgs_msg_dds__ServerBye__desc, dds::kServerByeTopic);
      waitset_ = dds::Check(dds_create_waitset(p), "dds_create_waitset");
      for (dds_entity_t r : {welcome_reader_, goal_reader_, error_reader_, server_bye_reader_}) {
        Watch(r);
      }
    } catch (const dds::DdsError& e) {
      participant_.reset();
      throw LinkError(describe_ + ": " + e.what());
    }
  }

  void Send(const wire::ClientMessage& message) override {
    CheckUsable();
    switch (message.message_case()) {
      case wire::ClientMessage::kHello:
        SendHello(message.hello());
        break;
      case wire::ClientMessage::kObservation:
        SendObservation(message.observation());
        break;
      case wire::ClientMessage::kGoalRequest:
        Write(request_writer_, dds::ToDds(message.goal_request(), robot_, NextOrder()).msg);
        break;
      case wire::ClientMessage::kGoalOutcome:
        Write(outcome_writer_, dds::ToDds(message.goal_outcome(), robot_, NextOrder()).msg);
        break;
      case wire::ClientMessage::kReport:
        Write(report_writer_, dds::ToDds(message.report(), robot_, NextOrder()).msg);
        break;
      case wire::ClientMessage::kBye:
        Write(bye_writer_, dds::ToDds(message.bye(), robot_, NextOrder()).msg);
        break;
      case wire::ClientMessage::kOperatorHello:
      case wire::ClientMessage::kCommand:
      case wire::ClientMessage::kStatusRequest:
        throw LinkError(describe_ + ": operator messages are not carried by a robot's DDS link");
      case wire::ClientMessage::MESSAGE_NOT_SET:
        // An empty envelope has no DDS form (each vorex type is its own topic).
        throw LinkError(describe_ + ": an empty ClientMessage cannot be sent over DDS");
    }
  }

  std::optional<wire::ServerMessage> Receive(std::chrono::milliseconds timeout) override {
    CheckUsable();
    const Clock::time_point deadline = Clock::now() + timeout;
    std::vector<dds_attach_t> triggered(4);
    for (;;) {
      TakeAll();
      if (std::optional<wire::ServerMessage> next = NextInOrder()) {
        if (next->has_error() ? wire::ClosesConnection(next->error().code()) : next->has_bye()) {
          ended_ = true;  // the server closes the session after it
        }
        return next;
      }
      if (ServerGone()) throw LinkError(describe_ + ": vorexd left the domain");
      const Clock::time_point now = Clock::now();
      if (now >= deadline) return std::nullopt;
      // Wake at least every 100 ms to notice a server that went away.
      const auto wait = std::min<Clock::duration>(deadline - now, std::chrono::milliseconds(100));
      dds_waitset_wait(waitset_, triggered.data(), triggered.size(),
                       std::chrono::duration_cast<std::chrono::nanoseconds>(wait).count());
    }
  }

  void Close() override {
    closed_ = true;
    participant_.reset();  // deletes every entity; the server sees the robot leave
  }

  std::string Describe() const override { return describe_; }

 private:
  void CheckUsable() const {
    if (closed_ || !participant_) throw LinkError(describe_ + ": link closed");
    if (ended_) throw LinkError(describe_ + ": the server ended the session");
  }

  dds::Order NextOrder() { return {++seq_, observations_sent_}; }

  template <class Msg>
  void Write(dds_entity_t writer, const Msg& sample) {
    if (!server_seen_) AwaitServer();  // else the first message would be lost to discovery
    if (ServerGone()) throw LinkError(describe_ + ": vorexd left the domain");
    const dds_return_t rc = dds_write(writer, &sample);
    if (rc != DDS_RETCODE_OK) throw LinkError(describe_ + ": dds_write: " + dds_strretcode(rc));
  }

  void SendHello(const wire::Hello& hello) {
    if (robot_.empty() && !hello.robot_name().empty()) {
      robot_ = hello.robot_name();
      const dds_entity_t p = participant_->handle();
      const dds::QosPtr qos = dds::SessionQos();
      try {
        scan_writer_ = dds::Check(
            dds_create_writer(
                p, dds::MakeTopic(p, sensor_msgs_msg_dds__LaserScan__desc, dds::ScanTopic(robot_)),
                qos.get(), nullptr),
            "scan writer");
        pose_writer_ = dds::Check(
            dds_create_writer(
                p,
                dds::MakeTopic(p, geometry_msgs_msg_dds__PoseStamped__desc, dds::PoseTopic(robot_)),
                qos.get(), nullptr),
            "pose writer");
      } catch (const dds::DdsError& e) {
        // Not a valid topic name; the server will reject the name itself.
        scan_writer_ = pose_writer_ = 0;
      }
    }
    // A Hello without start pose is an odom robot's (protocol version 2): OdomHello_, and its
    // poses are in "<robot>/odom".
    odom_ = !hello.has_start_pose();
    if (odom_) MakeOdomEndpoints();
    AwaitServer();
    if (odom_) {
      Write(odom_hello_writer_, dds::OdomHello(hello, ++seq_, /*await_discovery=*/true).msg);
    } else {
      Write(hello_writer_, dds::ToDds(hello, ++seq_, /*await_discovery=*/true).msg);
    }
  }

  void Watch(dds_entity_t reader) {
    const dds_entity_t c =
        dds::Check(dds_create_readcondition(reader, DDS_ANY_STATE), "dds_create_readcondition");
    dds::Check(dds_waitset_attach(waitset_, c, 0), "dds_waitset_attach");
  }

  // An odom robot's endpoints, made with its first Hello without start pose (so that a robot
  // with one needs no permission for them under DDS Security).
  void MakeOdomEndpoints() {
    if (odom_hello_writer_ != 0) return;
    const dds_entity_t p = participant_->handle();
    const dds::QosPtr qos = dds::SessionQos();
    try {
      odom_hello_writer_ = dds::Check(
          dds_create_writer(
              p, dds::MakeTopic(p, vorex_msgs_msg_dds__OdomHello__desc, dds::kOdomHelloTopic),
              qos.get(), nullptr),
          dds::kOdomHelloTopic);
      odom_goal_reader_ = dds::Check(
          dds_create_reader(
              p, dds::MakeTopic(p, vorex_msgs_msg_dds__OdomGoal__desc, dds::kOdomGoalTopic),
              qos.get(), nullptr),
          dds::kOdomGoalTopic);
      alignment_reader_ = dds::Check(
          dds_create_reader(
              p, dds::MakeTopic(p, vorex_msgs_msg_dds__MapAlignment__desc, dds::kAlignmentTopic),
              qos.get(), nullptr),
          dds::kAlignmentTopic);
      Watch(odom_goal_reader_);
      Watch(alignment_reader_);
    } catch (const dds::DdsError& e) {
      for (dds_entity_t* entity : {&odom_hello_writer_, &odom_goal_reader_, &alignment_reader_}) {
        if (*entity > 0) dds_delete(*entity);  // deleting a reader deletes its condition
        *entity = 0;
      }
      throw LinkError(describe_ + ": a Hello without start pose (an odom robot) needs " +
                      dds::kOdomHelloTopic + ", " + dds::kOdomGoalTopic + " and " +
                      dds::kAlignmentTopic + ": " + e.what());
    }
  }

  // Waits until this link and vorexd have discovered each other's session endpoints (an odom
  // robot's: OdomHello_, OdomGoal_ and MapAlignment_ instead of Hello_ and Goal_).
  void AwaitServer() {
    const Clock::time_point deadline = Clock::now() + options_.discovery_timeout;
    std::vector<dds_entity_t> writers = {request_writer_, outcome_writer_, report_writer_,
                                         bye_writer_};
    std::vector<dds_entity_t> readers = {welcome_reader_, error_reader_, server_bye_reader_};
    if (odom_) {
      writers.push_back(odom_hello_writer_);
      readers.insert(readers.end(), {odom_goal_reader_, alignment_reader_});
    } else {
      writers.push_back(hello_writer_);
      readers.push_back(goal_reader_);
    }
    for (;;) {
      const bool all = std::all_of(writers.begin(), writers.end(),
                                   [](dds_entity_t w) { return dds::MatchedCount(w, true) > 0; }) &&
                       std::all_of(readers.begin(), readers.end(),
                                   [](dds_entity_t r) { return dds::MatchedCount(r, false) > 0; });
      if (all) {
        server_seen_ = true;
        return;
      }
      if (Clock::now() >= deadline) {
        throw LinkError(describe_ + ": no vorexd found on the domain within " +
                        std::to_string(options_.discovery_timeout.count()) + " ms" +
                        (odom_ ? " that serves odom robots (Hello without start_pose, on " +
                                     std::string(dds::kOdomHelloTopic) + ")"
                               : std::string()));
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }

  void SendObservation(const wire::Observation& observation) {
    if (scan_writer_ == 0 || pose_writer_ == 0) {
      throw LinkError(describe_ +
                      ": an Observation needs a Hello with a robot name first (its "
                      "topics are rt/<robot>/scan and rt/<robot>/pose)");
    }
    if (!observation_topics_matched_) {
      const Clock::time_point deadline = Clock::now() + options_.discovery_timeout;
      // Matched with the server's readers, not just any (rviz may read the scan too); the
      // server is the participant that sent our messages.
      auto matched = [&](dds_entity_t writer) {
        return server_ ? dds::MatchedWith(writer, true, *server_)
                       : dds::MatchedCount(writer, true) > 0;
      };
      while (!matched(scan_writer_) || !matched(pose_writer_)) {
        if (ServerGone()) throw LinkError(describe_ + ": vorexd left the domain");
        if (Clock::now() >= deadline) {
          throw LinkError(describe_ + ": vorexd does not read " + dds::ScanTopic(robot_) + " and " +
                          dds::PoseTopic(robot_));
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
      observation_topics_matched_ = true;
    }
    const dds::ObservationSamples samples =
        dds::ToDds(observation, robot_, odom_ ? dds::OdomFrame(robot_) : dds::kMapFrame);
    Write(scan_writer_, samples.scan.msg);
    Write(pose_writer_, samples.pose.msg);
    ++observations_sent_;
  }

  bool ServerGone() const {
    return server_seen_ && dds::MatchedCount(welcome_reader_, false) == 0 &&
           dds::MatchedCount(hello_writer_, true) == 0;
  }

  void TakeAll() {
    Take<dds::WelcomeMsg>(welcome_reader_);
    Take<dds::GoalMsg>(goal_reader_);
    if (odom_hello_writer_ != 0) {
      Take<dds::OdomGoalMsg>(odom_goal_reader_);
      Take<dds::MapAlignmentMsg>(alignment_reader_);
    }
    Take<dds::ErrorMsg>(error_reader_);
    Take<dds::ServerByeMsg>(server_bye_reader_);
  }

  template <class Msg>
  void Take(dds_entity_t reader) {
    dds::TakeAll<Msg>(reader, [&](const Msg& m, const dds_sample_info_t& info) {
      if (!info.valid_data) return;
      if (!dds::AddressedTo(m.robot_name, m.participant_guid, robot_, participant_->guid())) return;
      if (!server_) server_ = dds::WriterParticipant(reader, info.publication_handle);
      if (m.seq == 0) {
        unordered_.push_back(dds::FromDds(m));
      } else if (m.seq >= next_in_) {
        held_.emplace(m.seq, dds::FromDds(m));
      }
    });
  }

  std::optional<wire::ServerMessage> NextInOrder() {
    if (!unordered_.empty()) {
      wire::ServerMessage m = std::move(unordered_.front());
      unordered_.erase(unordered_.begin());
      return m;
    }
    auto it = held_.find(next_in_);
    if (it == held_.end()) return std::nullopt;
    wire::ServerMessage m = std::move(it->second);
    held_.erase(it);
    ++next_in_;
    return m;
  }

  DdsLinkOptions options_;
  std::string describe_;
  std::optional<dds::Participant> participant_;
  dds_entity_t hello_writer_ = 0, odom_hello_writer_ = 0, request_writer_ = 0, outcome_writer_ = 0,
               report_writer_ = 0, bye_writer_ = 0, scan_writer_ = 0, pose_writer_ = 0;
  dds_entity_t welcome_reader_ = 0, goal_reader_ = 0, odom_goal_reader_ = 0, alignment_reader_ = 0,
               error_reader_ = 0, server_bye_reader_ = 0;
  dds_entity_t waitset_ = 0;

  std::string robot_;  // from the Hello; "" before it
  bool odom_ = false;  // the Hello had no start pose
  uint32_t seq_ = 0;   // vorex messages sent
  uint32_t observations_sent_ = 0;
  bool observation_topics_matched_ = false;
  bool server_seen_ = false;
  std::optional<dds::Guid> server_;  // vorexd's participant, once it has answered
  uint32_t next_in_ = 1;             // the server numbers its messages to us from 1
  std::map<uint32_t, wire::ServerMessage> held_;
  std::vector<wire::ServerMessage> unordered_;
  bool ended_ = false;
  bool closed_ = false;
};

}  // namespace

std::unique_ptr<RobotLink> MakeDdsLink(uint32_t domain, DdsLinkOptions options) {
  return std::make_unique<DdsLink>(domain, std::move(options));
}

}  // namespace vorex
