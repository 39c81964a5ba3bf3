#pragma once
// RobotLink over DDS (Cyclone DDS, ROS 2 types): one robot's connection to vorexd through a DDS
// domain. The link has its own DomainParticipant, as a robot of a real fleet would. Send
// publishes each wire::ClientMessage as DDS samples: an Observation as a ROS 2 LaserScan on
// "rt/<robot>/scan" plus a PoseStamped on "rt/<robot>/pose" with the same header stamp, every
// other message as the vorex type of proto/dds/vorex_msgs.idl. Receive returns the
// wire::ServerMessage built from the samples vorexd addressed to this robot (by name until
// the Welcome, then by name and id). proto/README.md, section DDS, has the topics and QoS.
//
// A Hello without start_pose (protocol version 2, an odom robot) goes out as OdomHello_ on
// rt/vorex/odom_hello, the robot's poses then in frame "<robot>/odom"; its Goals arrive as
// OdomGoal_ (every field of wire::Goal) and the server's MapAlignments as MapAlignment_, both
// returned by Receive as the wire::ServerMessage they say, in the server's order.
//
// Timing: Send(Hello) first waits (at most DdsLinkOptions::discovery_timeout) until the link
// and the server have discovered each other; with no vorexd on the domain it throws LinkError.
// The first Send(Observation) after the Welcome likewise waits until the server's readers of
// this robot's scan and pose topics are matched. Once the server's participant has gone
// (deleted, or its liveliness lost), Send and Receive throw LinkError, after the messages
// already received have been returned.
//
// Stamps travel as builtin_interfaces/Time in the ROS types: an Observation's stamp_s arrives
// rounded to the nearest nanosecond; the stamps of the vorex types are exact doubles.

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

#include "client/robot_link.h"

namespace vorex {

struct DdsLinkOptions {
  // Cyclone DDS configuration for the domain when this process has not joined it yet: an XML
  // document, "file:///path/to/cyclonedds.xml" (what CYCLONEDDS_URI takes) or a path. Empty:
  // the CYCLONEDDS_URI environment variable if it is set, else the built-in copy of
  // deploy/cyclonedds-loopback.xml (vorexd's default too), so that `vorex fleet --server
  // dds://N` finds a vorexd on this host with no configuration at all. A domain this process
  // has already joined (another link, or a DdsTransport in the same process) keeps the
  // configuration it was created with.
  std::string cyclone_config;
  // DDS Security: the robot's enclave of a keystore (client/keystore.h, "KEYSTORE/enclaves/
  // NAME"): its identity, and permissions that allow it its own topics only. The server's
  // governance must be the same keystore's. Empty: no DDS Security.
  std::string security_enclave;
  // How long Send waits for discovery of the server's endpoints (see above) [ms].
  std::chrono::milliseconds discovery_timeout{10000};
};

// A link on DDS domain "domain" (0 to 232). Throws LinkError when the domain cannot be joined
// (a bad configuration, no usable network interface, no free participant index).
std::unique_ptr<RobotLink> MakeDdsLink(uint32_t domain, DdsLinkOptions options = {});

}  // namespace vorex
