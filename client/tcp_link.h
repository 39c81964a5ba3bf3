#pragma once
// A RobotLink over one TCP connection: protobuf's delimited framing (proto/framing.h), as
// proto/README.md describes. Blocking, with a timeout on every wait.

#include <chrono>
#include <memory>
#include <string>

#include "client/robot_link.h"

namespace vorex {

struct TcpLinkOptions {
  std::chrono::milliseconds connect_timeout{5000};
  size_t max_frame_bytes = 16 * 1024 * 1024;  // the largest server frame accepted [bytes]
};

// Connects to HOST:PORT (an IP address or a host name). Throws LinkError naming the address
// when it cannot.
std::unique_ptr<RobotLink> MakeTcpLink(const std::string& host, uint16_t port,
                                       TcpLinkOptions options = {});

}  // namespace vorex
