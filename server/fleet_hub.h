#pragma once
// The daemon's core: robot sessions, whatever transport carries them, in front of the
// coordinator of the episode in progress. A transport (server/tcp_server.h for TCP,
// server/dds_transport.h for DDS) turns what arrives into wire::ClientMessage (proto/vorex.proto)
// and hands it to Receive; the hub answers through the session's SessionSink. One code path
// for every check and every decision, whoever carries the bytes.
//
// Threading: every member is called from one thread, the daemon's io_context thread.
// Transports with threads of their own (DDS listeners) post their calls to it.

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "core/occupancy_grid.h"
#include "proto/vorex.pb.h"

namespace vorex {

// One robot's session as the hub sees it.
class SessionSink {
 public:
  virtual ~SessionSink() = default;
  // Queues "message" for the peer; never blocks.
  virtual void Send(const wire::ServerMessage& message) = 0;
  // Closes the session once the queued messages are out. The transport then calls
  // FleetHub::Closed (also when the hub asked for the close). Idempotent.
  virtual void Close() = 0;
  // The peer is on this machine (127.0.0.0/8, ::1, or a DDS participant restricted to
  // loopback): without a fleet token only such peers are admitted.
  virtual bool IsLoopback() const = 0;
  // "tcp 127.0.0.1:53412", "dds robot0": for the log.
  virtual std::string Describe() const = 0;
  // The peer's address without the port ("tcp 127.0.0.1"): what the authentication back-off
  // counts failures by. By default Describe().
  virtual std::string PeerAddress() const { return Describe(); }

  // The peer's verified certificate (TLS with a client certificate the CA signed): its
  // subject CN, the one robot or operator name it may register, and OU, its role ("robot",
  // "operator"; client/keystore.h). nullopt for a transport without one: then the tokens
  // decide. A session with one is admitted by it, without a token.
  struct Certificate {
    std::string name;
    std::string role;
  };
  virtual std::optional<Certificate> PeerCertificate() const { return std::nullopt; }
};

using SessionId = uint64_t;

class FleetHub {
 public:
  virtual ~FleetHub() = default;

  // A new session (a TCP connection accepted, a DDS robot announced itself). It must say
  // Hello first.
  virtual SessionId Open(std::shared_ptr<SessionSink> sink) = 0;
  // One message from the session's peer. Any error is answered with wire::Error on the
  // session (and the session closed when wire::ClosesConnection says so); it never throws.
  virtual void Receive(SessionId session, const wire::ClientMessage& message) = 0;
  // A failure the transport found below the message level (garbage, a frame over the limit,
  // a message that does not parse): the hub logs it, answers with an Error of "code" and
  // "message", and closes the session.
  virtual void Reject(SessionId session, wire::Error::Code code, const std::string& message) = 0;
  // The session's peer failed to authenticate below the message level (its TLS handshake
  // refused its certificate, plaintext where TLS is required): logged, counted with the failed
  // Hellos of its peer address for the authentication back-off, answered BAD_TOKEN "message"
  // when "answer" (a plaintext peer can read it), and the session closed.
  virtual void RefuseAuthentication(SessionId session, const std::string& message, bool answer) {
    (void)answer;
    Reject(session, wire::Error::BAD_TOKEN, message);
  }
  // True while the peer address (SessionSink::PeerAddress) is in its authentication back-off:
  // a transport may close its connections before spending a handshake on them.
  virtual bool InAuthBackoff(const std::string& peer_address) const {
    (void)peer_address;
    return false;
  }
  // The session is gone (closed by either side, reset, DDS peer lost). Its robot, if any,
  // leaves the fleet. Unknown or already closed ids are ignored.
  virtual void Closed(SessionId session) = 0;

  // Called with the merged map after every decision round, and for each newly admitted
  // robot (so a late subscriber gets the current map): what the DDS transport publishes on
  // "map". Never called concurrently with itself.
  using MapListener = std::function<void(const OccupancyGrid& map, double stamp_s)>;
  virtual void SetMapListener(MapListener listener) = 0;
};

}  // namespace vorex
