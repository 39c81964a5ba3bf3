#pragma once
// vorexd's TCP transport: accepts robot connections, splits each byte stream into frames
// (proto/framing.h), parses them and hands the messages to a FleetHub; writes the hub's
// answers back. Asynchronous (Boost.Asio), on the io_context's one thread, so it may call the
// hub directly.
//
// Limits, per connection: a frame body over "max_frame_bytes" is refused from its length
// prefix alone (FRAME_TOO_LARGE, nothing buffered); at most "max_write_queue_bytes" of
// answers wait for a peer that does not read, then the connection is dropped. Silence is the
// hub's to judge (DecisionHub::CheckTimeouts). A stream that ends inside a frame is answered
// with BAD_FRAME when the peer only half-closed it.
//
// Connections, two budgets: a connection is "pending" until the hub welcomes it (a Welcome
// goes out on it), "admitted" after. At most "max_connections" admitted connections: one more
// is told FLEET_FULL at accept. At most "max_pending_connections" pending ones: when a new
// connection would exceed it, the oldest pending connection is closed (TIMEOUT) to make room,
// so idle or slow-Hello connections never keep a robot that says Hello promptly out, and never
// take an admitted robot's place. (The hub closes pending connections after
// HubConfig::hello_timeout_s.)
//
// TLS: the handshake is part of the connection's wait for Hello (a pending connection, counted
// in "max_pending_connections", closed by the hub's hello timeout when it stalls). A failed
// handshake (no certificate, another CA's, an expired one) is FleetHub::RefuseAuthentication:
// logged and counted for the peer's authentication back-off, during which its connections are
// closed before any handshake.
//
// Accept failures: when the process is out of file descriptors (EMFILE, ENFILE) or memory,
// accepting pauses (50 ms, doubling to 1 s while it keeps failing) instead of spinning, and
// the failure is logged at most once every 10 s (with the count in between).

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <cstddef>
#include <memory>
#include <string>

#include "client/tls.h"
#include "server/fleet_hub.h"

namespace vorex {

struct TcpServerConfig {
  std::string host = "127.0.0.1";  // an address to bind, IPv4 or IPv6 ("0.0.0.0": every one)
  uint16_t port = 7411;            // 0: any free port (see TcpServer::endpoint)
  size_t max_frame_bytes = 64 * 1024;
  size_t max_write_queue_bytes = 4 * 1024 * 1024;
  int max_connections = 256;         // admitted; beyond it a connection is told FLEET_FULL, closed
  int max_pending_connections = 64;  // not yet welcomed; beyond it the oldest is closed
  // TLS (mutual, client/tls.h): set, connections speak TLS; a connection's first bytes tell a
  // TLS ClientHello from a plaintext frame (see AdmitsPlaintext). Empty: plaintext only.
  TlsFiles tls;
  // A TLS server also admits plaintext connections from addresses other than loopback.
  bool tls_allow_plaintext = false;
};

// The admission rule for a plaintext connection: a server without TLS takes it; a server
// with TLS takes it from loopback (the fleet token and its rules apply), and from elsewhere
// only when "allow_plaintext" (TcpServerConfig::tls_allow_plaintext).
bool AdmitsPlaintext(bool tls_configured, bool peer_is_loopback, bool allow_plaintext);

class TcpServer {
 public:
  // Binds and listens at once; throws std::runtime_error naming the address when it cannot.
  TcpServer(boost::asio::io_context& io, FleetHub& hub, TcpServerConfig config);
  ~TcpServer();

  // The address actually bound (with the port chosen when the config said 0).
  boost::asio::ip::tcp::endpoint endpoint() const;
  // Stops accepting. Open connections are the hub's to close (DecisionHub::Shutdown).
  void StopAccepting();
  int connection_count() const;
  // Connections not yet welcomed by the hub.
  int pending_connection_count() const;

  class Connection;
  struct State;

 private:
  std::shared_ptr<State> state_;
};

}  // namespace vorex
