#pragma once
// vorexd's DDS transport: robots on a DDS domain (the vorex link of client/dds_link.h, or a ROS 2
// robot publishing the same topics) become FleetHub sessions, exactly as TCP connections do.
// proto/README.md, section DDS, has the topics, their QoS and the session on DDS.
//
// What it does:
// - one DomainParticipant on "domain"; a Hello on rt/vorex/hello from a participant it has no
//   session with for that robot name opens a session (FleetHub::Open) and creates the robot's
//   readers of rt/<robot>/scan and rt/<robot>/pose and its writer of rt/<robot>/goal_pose;
// - every sample becomes the wire::ClientMessage it says and goes to FleetHub::Receive, bad or
//   not (the hub's checks answer it); a scan and the pose with the same header stamp are one
//   wire::Observation; a robot's vorex messages are handed on in the order the robot sent them
//   and only after the observations it sent before them (vorex_msgs.idl, "seq" and
//   "observations_before"); an unnumbered one (seq 0) after the robot's observations that are
//   in its scan and pose readers when the message is taken;
// - a writer whose QoS the reader of a robot's scan or pose cannot match is logged, naming the
//   topic and the policy, and when that reader then has no writer at all the robot's session
//   is FleetHub::Reject-ed (BAD_VALUE, the same text); incompatible writers of the vorex
//   topics are logged;
// - a Hello that asks for it (await_discovery) is answered once the server has matched the
//   robot's endpoints, rt/vorex/episode_report (simulators only) not among them;
// - what the hub sends on a session's SessionSink goes out as vorex samples addressed to that
//   robot's participant (a Goal also as a PoseStamped on rt/<robot>/goal_pose);
// - odom robots (protocol version 2): a Hello on rt/vorex/odom_hello (OdomHello_, no start
//   pose) opens a session as one on rt/vorex/hello does; that session's Goals go out as
//   OdomGoal_ on rt/vorex/odom_goal (every field, the frame and the odom target among them;
//   goal_pose the odom target in "<robot>/odom") and its MapAlignments as MapAlignment_ on
//   rt/vorex/alignment and, when aligned, as tf2_msgs/TFMessage "map" -> "<robot>/odom" on
//   rt/tf, stamped MapAlignment.stamp_s, and again with each later observation of the robot
//   at its stamp, until an alignment says not aligned. The other sessions' Goals go out as
//   Goal_ (version 1's type), and a MapAlignment for one of them is logged and not sent;
// - scans and poses are observations only once the hub has welcomed the robot (a ROS 2 driver
//   streams regardless of any session);
// - the map given to the hub's MapListener goes out on rt/map (transient local);
// - operators (protocol version 2): a sample on rt/vorex/command is one command, carried out as
//   a hub operator session of its own (OperatorHello with the sample's token, then the
//   command, then closed) whose CommandAck or Error goes out on rt/vorex/command_answer to the
//   sender's participant; one watching operator session of the transport's own publishes every
//   FleetEvent on rt/vorex/events (reliable, transient local, keep last 100);
// - a robot whose participant disappears (deleted, or its lease expired) is FleetHub::Closed;
//   after SessionSink::Close its later samples are ignored until it says Hello again.
//
// Threading: the transport runs one thread of its own for DDS. It calls the hub only through
// "post": every FleetHub call (Open, Receive, Closed, SetMapListener) is wrapped in a function
// handed to post, which must run the functions it is given one at a time, in the order given,
// on the hub's thread (boost::asio::post onto a one-thread io_context does; so does a queue the
// caller drains). SessionSink::Send and Close may be called from the hub's thread at any time
// (they never block: the transport's thread writes the samples), also after the transport is
// gone (they then do nothing).
//
// Lifetime: the hub must outlive the transport and every function posted by it. The destructor
// stops the thread, posts FleetHub::Closed for every open session and SetMapListener({}), and
// deletes the participant (robots then see the server leave); functions it posted may still
// be queued, and run harmlessly after it returns (they refer to the hub only). It returns at
// once unless the thread is inside a reliable write that a robot's reader does not
// acknowledge; that write gives up after 10 s (max_blocking_time).

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "server/fleet_hub.h"

namespace vorex {

struct DdsTransportOptions {
  // Cyclone DDS configuration for the domain, as DdsLinkOptions::cyclone_config: an XML
  // document, "file:///path" or a path; empty: CYCLONEDDS_URI if it is set, else the built-in
  // copy of deploy/cyclonedds-loopback.xml. Ignored when this process has already joined the
  // domain.
  std::string cyclone_config;
  // The QoS of the server's rt/<robot>/scan readers. true: reliable, keep all: no scan is lost,
  // which the ordering above relies on; matches only reliable writers (the vorex link's). false:
  // best effort, keep last 10: also matches ROS 2 SensorDataQoS publishers, at the price of
  // possibly lost scans (a goal request waiting for a lost scan is then held until
  // "hold_timeout").
  bool reliable_scans = true;
  // SessionSink::IsLoopback of a DDS robot is true when its participant is in this process,
  // or announced only loopback locators (127.0.0.0/8, ::1: a robot whose Cyclone configuration
  // is restricted to lo, as deploy/cyclonedds-loopback.xml is; dds::Participant::PeerHostOf),
  // or the domain runs the built-in loopback configuration, or this is set: then every DDS robot
  // counts as loopback, whatever it announced.
  bool peers_are_loopback = false;
  // How long the answer to a Hello that asked for it (Hello_.await_discovery) waits for the
  // server to discover all of the robot's endpoints before it is sent anyway [ms].
  std::chrono::milliseconds discovery_timeout{10000};
  // How long a robot's message waits for the observations it says were sent before it before
  // it is handed on anyway [ms] (only lost scans make it wait that long).
  std::chrono::milliseconds hold_timeout{10000};
  // Called with one line for each thing the hub cannot see and an operator may want to know
  // (a robot's participant gone, a message handed on after hold_timeout, a failed write), on
  // the transport's own thread. Empty: not logged.
  std::function<void(const std::string& line)> log;
  // The daemon's operator token (HubConfig::operator_token): the transport's own watching
  // operator session, whose events it publishes on rt/vorex/events, says hello with it.
  std::string operator_token;
  // DDS Security: the server's enclave of a keystore (client/keystore.h, "KEYSTORE/enclaves/
  // vorexd"): governance that encrypts and signs every topic, the server's identity; robots
  // and operators then need the same keystore's enclaves. A robot's Hello then goes to the hub
  // only once its participant's writers of rt/<robot>/scan and rt/<robot>/pose have matched
  // (its permissions allow only its own), else it is refused (BAD_TOKEN) after
  // "discovery_timeout": the robot name is bound to the identity. Empty: no DDS Security.
  std::string security_enclave;
};

class DdsTransport {
 public:
  using Post = std::function<void(std::function<void()>)>;

  // Joins "domain" (0 to 232) and starts serving. Throws dds::DdsError (proto/dds/participant.h,
  // a std::runtime_error) when the domain cannot be joined or an entity cannot be created.
  DdsTransport(FleetHub& hub, uint32_t domain, DdsTransportOptions options, Post post);
  ~DdsTransport();
  DdsTransport(const DdsTransport&) = delete;
  DdsTransport& operator=(const DdsTransport&) = delete;

  uint32_t domain() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vorex
