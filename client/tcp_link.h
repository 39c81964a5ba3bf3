#pragma once
// A RobotLink over one TCP connection: protobuf's delimited framing (proto/framing.h), as
// proto/README.md describes; over TLS (client/tls.h) when TcpLinkOptions::tls is set.
// Blocking, with a timeout on every wait.

#include <chrono>
#include <memory>
#include <string>

#include "client/robot_link.h"
#include "client/tls.h"

namespace vorex {

struct TcpLinkOptions {
  std::chrono::milliseconds connect_timeout{5000};
  size_t max_frame_bytes = 16 * 1024 * 1024;  // the largest server frame accepted [bytes]
  // Set: TLS with this certificate and key, the server's certificate checked against the CA
  // and HOST (within connect_timeout, handshake included). Empty: plaintext.
  TlsFiles tls;
};

// Connects to HOST:PORT (an IP address or a host name). Throws LinkError naming the address
// when it cannot (TLS: naming the handshake's failure; a server that refuses this client's
// certificate says so on the first Receive, as TLS 1.3 goes).
std::unique_ptr<RobotLink> MakeTcpLink(const std::string& host, uint16_t port,
                                       TcpLinkOptions options = {});

}  // namespace vorex
