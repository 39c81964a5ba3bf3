#pragma once
// One robot's connection to vorexd, whatever carries it: a TCP connection (client/tcp_link.h)
// or a DDS participant speaking ROS 2 types (client/dds_link.h). A link moves the protocol's
// messages (proto/vorex.proto) and nothing more; RobotClient (client/robot_client.h) gives
// them their meaning. A user writing their own robot client needs this file, robot_client.h
// and proto/README.md.
//
// Threading: one thread uses a link at a time. Failures of the transport (refused, reset,
// closed by the server, unreachable DDS domain) throw LinkError; a message the server sends
// that the link cannot carry is never silently dropped: it is a LinkError too.

#include <chrono>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "client/tls_files.h"
#include "proto/vorex.pb.h"

namespace vorex {

class LinkError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The server ended the session on purpose (it sent Bye: it is shutting down): not a link
// failure to reconnect after.
class SessionEnded : public LinkError {
 public:
  using LinkError::LinkError;
};

class RobotLink {
 public:
  virtual ~RobotLink() = default;

  // Sends one message to the server. Throws LinkError when the link is down.
  virtual void Send(const wire::ClientMessage& message) = 0;
  // The next message from the server, waiting at most "timeout"; nullopt when none came in
  // time. Throws LinkError when the link went down (after the server's last message, e.g. an
  // Error or a Bye, has been returned).
  virtual std::optional<wire::ServerMessage> Receive(std::chrono::milliseconds timeout) = 0;
  // Closes the link; later Send/Receive throw LinkError. Idempotent.
  virtual void Close() = 0;
  // "tcp://127.0.0.1:7411", "dds://7": where the link goes, for messages.
  virtual std::string Describe() const = 0;
};

struct LinkOptions {
  // For dds:// links: the Cyclone DDS configuration (an XML document, "file:///path" or a
  // path); empty: CYCLONEDDS_URI when it is set, else the built-in copy of
  // deploy/cyclonedds-loopback.xml (DdsLinkOptions::cyclone_config).
  std::string dds_config;
  // For dds:// links: the robot's DDS Security enclave (DdsLinkOptions::security_enclave);
  // empty: none.
  std::string dds_enclave;
  // For dds:// links: how long the Hello waits for the server's endpoints to be discovered
  // (DdsLinkOptions::discovery_timeout).
  std::chrono::milliseconds dds_discovery_timeout{10000};
  // For tls:// links: this robot's (or operator's) certificate and key and the fleet's CA
  // (client/tls.h); required there, unused elsewhere.
  TlsFiles tls;
};

// A link to "url": "tcp://HOST:PORT", "tls://HOST:PORT" (TCP over mutual TLS) or "dds://DOMAIN".
// Throws LinkError when it cannot be opened, std::invalid_argument naming the url when it is
// malformed.
std::unique_ptr<RobotLink> OpenLink(const std::string& url, const LinkOptions& options = {});

}  // namespace vorex
