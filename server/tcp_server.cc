#include "server/tcp_server.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <boost/asio/ip/address.hpp>
#include <boost/asio/ssl/stream.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/write.hpp>
#include <deque>
#include <set>
#include <stdexcept>

#include "proto/framing.h"

namespace vorex {

namespace asio = boost::asio;
using asio::ip::tcp;

struct TcpServer::State {
  State(asio::io_context& io_, FleetHub& hub_, TcpServerConfig config_)
      : io(io_), hub(hub_), config(std::move(config_)), acceptor(io_), retry(io_) {
    if (!config.tls.empty()) tls.emplace(MakeTlsServerContext(config.tls));
  }
  asio::io_context& io;
  FleetHub& hub;
  TcpServerConfig config;
  std::optional<asio::ssl::context> tls;  // TcpServerConfig::tls, when set
  tcp::acceptor acceptor;
  std::set<std::shared_ptr<Connection>> connections;
  bool accepting = true;
  uint64_t accepted = 0;  // connections accepted so far: each one's sequence number
  // Accept failures: the pause before the next try, and the rate-limited log.
  asio::steady_timer retry;
  std::chrono::milliseconds backoff{0};
  std::chrono::steady_clock::time_point last_failure_log{};
  uint64_t failures_unlogged = 0;
  // Pending connections closed to make room, and their rate-limited log.
  std::chrono::steady_clock::time_point last_eviction_log{};
  uint64_t evictions_unlogged = 0;
};

// One robot's connection: a SessionSink for the hub.
class TcpServer::Connection final : public SessionSink,
                                    public std::enable_shared_from_this<Connection> {
 public:
  Connection(std::shared_ptr<State> state, tcp::socket socket)
      : state_(std::move(state)),
        socket_(std::move(socket)),
        decoder_(state_->config.max_frame_bytes),
        sniff_timer_(state_->io),
        sequence_(++state_->accepted) {
    boost::system::error_code ec;
    const tcp::endpoint peer = socket_.remote_endpoint(ec);
    if (!ec) {
      loopback_ =
          peer.address().is_loopback() ||
          (peer.address().is_v6() && peer.address().to_v6().is_v4_mapped() &&
           asio::ip::make_address_v4(asio::ip::v4_mapped, peer.address().to_v6()).is_loopback());
      peer_address_ = "tcp " + peer.address().to_string();
      describe_ = peer_address_ + ":" + std::to_string(peer.port());
    } else {
      describe_ = "tcp (unknown peer)";
      peer_address_ = describe_;
    }
  }

  void Start() {
    id_ = state_->hub.Open(shared_from_this());
    if (closing_) return;
    if (!state_->tls) {
      ready_ = true;
      Read();
    } else if (state_->hub.InAuthBackoff(peer_address_)) {
      Close();  // no handshake for a peer in its back-off (the hub logged when it began)
    } else {
      Sniff();
    }
  }

  void Send(const wire::ServerMessage& message) override {
    if (done_) return;
    // Before a TLS server knows what the peer speaks, nothing can reach it (a hello timeout or
    // an eviction just closes).
    if (!ready_) return;
    if (message.has_welcome() || message.has_operator_welcome()) admitted_ = true;
    std::string frame = wire::EncodeFrame(message);
    queued_bytes_ += frame.size();
    if (queued_bytes_ > state_->config.max_write_queue_bytes) {
      spdlog::warn("{}: the peer does not read its answers ({} bytes queued); dropped", describe_,
                   queued_bytes_);
      Finish();
      return;
    }
    queue_.push_back(std::move(frame));
    if (!writing_) Write();
  }

  void Close() override {
    if (closing_) return;
    closing_ = true;
    if (!writing_) Finish();
  }

  bool IsLoopback() const override { return loopback_; }
  std::optional<Certificate> PeerCertificate() const override { return certificate_; }
  std::string Describe() const override { return describe_; }
  std::string PeerAddress() const override { return peer_address_; }
  bool admitted() const { return admitted_; }
  bool done() const { return done_ || closing_; }
  uint64_t sequence() const { return sequence_; }
  SessionId id() const { return id_; }

 private:
  // TLS server: waits for the first bytes (without reading them) to tell a TLS record (0x16,
  // then 0x03: a handshake record of TLS 1.x) from a plaintext frame (a length prefix of 0x16
  // is followed by a protobuf tag, never 0x03).
  void Sniff() {
    auto self = shared_from_this();
    socket_.async_wait(tcp::socket::wait_read,
                       [self](boost::system::error_code ec) { self->OnSniff(ec); });
  }

  void OnSniff(boost::system::error_code ec) {
    if (done_ || closing_) return;
    std::array<unsigned char, 2> first{};
    size_t n = 0;
    if (!ec) n = socket_.receive(asio::buffer(first), tcp::socket::message_peek, ec);
    if (ec || n == 0) {
      Finish();
      return;
    }
    if (first[0] == 0x16 && n < 2) {  // one byte so far: look again shortly
      auto self = shared_from_this();
      sniff_timer_.expires_after(std::chrono::milliseconds(5));
      sniff_timer_.async_wait([self](boost::system::error_code e) {
        if (!e) self->Sniff();
      });
      return;
    }
    if (first[0] == 0x16 && first[1] == 0x03) {
      tls_ = std::make_unique<asio::ssl::stream<tcp::socket&>>(socket_, *state_->tls);
      auto self = shared_from_this();
      tls_->async_handshake(asio::ssl::stream_base::server,
                            [self](boost::system::error_code e) { self->OnHandshake(e); });
      return;
    }
    ready_ = true;
    if (!AdmitsPlaintext(true, loopback_, state_->config.tls_allow_plaintext)) {
      state_->hub.RefuseAuthentication(
          id_,
          "plaintext: this server requires TLS (tls://HOST:PORT with a certificate) from "
          "addresses other than loopback",
          true);
      return;
    }
    Read();
  }

  void OnHandshake(boost::system::error_code ec) {
    if (done_ || closing_) return;
    if (ec) {
      state_->hub.RefuseAuthentication(
          id_, "TLS handshake failed: " + DescribeTlsFailure(ec, tls_->native_handle()), false);
      return;
    }
    if (const std::optional<TlsPeer> peer = VerifiedPeer(tls_->native_handle())) {
      certificate_ = Certificate{peer->name, peer->role};
    }
    describe_ = "tls " + describe_.substr(4);
    ready_ = true;
    Read();
  }

  void Read() {
    auto self = shared_from_this();
    const auto handler = [self](boost::system::error_code ec, size_t n) { self->OnRead(ec, n); };
    if (tls_) {
      tls_->async_read_some(asio::buffer(buffer_), handler);
    } else {
      socket_.async_read_some(asio::buffer(buffer_), handler);
    }
  }

  void OnRead(boost::system::error_code ec, size_t n) {
    if (done_ || closing_) return;
    if (ec) {
      if ((ec == asio::error::eof || ec == asio::ssl::error::stream_truncated) &&
          decoder_.buffered_bytes() > 0) {
        // Half-closed inside a frame: say so, then close.
        state_->hub.Reject(id_, wire::Error::BAD_FRAME,
                           "truncated frame: the stream ended with " +
                               std::to_string(decoder_.buffered_bytes()) +
                               " bytes of an incomplete frame");
        return;
      }
      Finish();
      return;
    }
    decoder_.Feed(std::string_view(buffer_.data(), n));
    for (;;) {
      const wire::FrameResult frame = decoder_.Next();
      if (frame.status == wire::FrameStatus::kNeedMore) break;
      if (frame.status != wire::FrameStatus::kFrame) {
        const std::string what =
            frame.status == wire::FrameStatus::kTooLarge
                ? "frame of " + std::to_string(frame.declared_bytes) + " bytes, the limit is " +
                      std::to_string(decoder_.max_frame_bytes())
                : std::string("bad length prefix: ") + std::string(ToString(frame.status));
        state_->hub.Reject(id_, wire::ErrorCodeFor(frame.status), what);
        return;
      }
      wire::ParsedClientMessage parsed = wire::ParseClientMessage(frame.body);
      if (parsed.status != wire::MessageStatus::kOk) {
        state_->hub.Reject(id_, wire::ErrorCodeFor(parsed.status),
                           std::string(wire::ToString(parsed.status)) + " (a frame of " +
                               std::to_string(frame.body.size()) + " bytes)");
        return;
      }
      state_->hub.Receive(id_, parsed.message);
      if (closing_ || done_) return;
    }
    Read();
  }

  void Write() {
    writing_ = true;
    auto self = shared_from_this();
    const auto handler = [self](boost::system::error_code ec, size_t) { self->OnWrite(ec); };
    if (tls_) {
      asio::async_write(*tls_, asio::buffer(queue_.front()), handler);
    } else {
      asio::async_write(socket_, asio::buffer(queue_.front()), handler);
    }
  }

  void OnWrite(boost::system::error_code ec) {
    writing_ = false;
    if (done_) return;
    if (ec) {
      Finish();
      return;
    }
    queued_bytes_ -= queue_.front().size();
    queue_.pop_front();
    if (!queue_.empty()) {
      Write();
    } else if (closing_) {
      Finish();
    }
  }

  // Closes the socket and tells the hub, once.
  void Finish() {
    if (done_) return;
    done_ = true;
    closing_ = true;
    boost::system::error_code ignored;
    sniff_timer_.cancel();
    socket_.shutdown(tcp::socket::shutdown_both, ignored);
    socket_.close(ignored);
    auto self = shared_from_this();
    state_->connections.erase(self);
    state_->hub.Closed(id_);
  }

  std::shared_ptr<State> state_;
  tcp::socket socket_;
  std::unique_ptr<asio::ssl::stream<tcp::socket&>> tls_;  // once the peer began a handshake
  std::optional<Certificate> certificate_;                // its verified certificate
  wire::FrameDecoder decoder_;
  asio::steady_timer sniff_timer_;
  std::array<char, 16 * 1024> buffer_{};
  std::deque<std::string> queue_;
  size_t queued_bytes_ = 0;
  SessionId id_ = 0;
  bool writing_ = false;
  bool closing_ = false;
  bool done_ = false;
  bool loopback_ = false;
  bool admitted_ = false;
  bool ready_ = false;  // what the peer speaks is known (always, without TLS): Send writes
  uint64_t sequence_ = 0;
  std::string describe_, peer_address_;
};

namespace {

void Accept(const std::shared_ptr<TcpServer::State>& state);

}  // namespace

bool AdmitsPlaintext(bool tls_configured, bool peer_is_loopback, bool allow_plaintext) {
  return !tls_configured || peer_is_loopback || allow_plaintext;
}

TcpServer::TcpServer(asio::io_context& io, FleetHub& hub, TcpServerConfig config)
    : state_(std::make_shared<State>(io, hub, std::move(config))) {
  boost::system::error_code ec;
  const asio::ip::address address = asio::ip::make_address(state_->config.host, ec);
  if (ec)
    throw std::runtime_error("--listen: \"" + state_->config.host + "\" is not an IP address");
  const tcp::endpoint endpoint(address, state_->config.port);
  const std::string where = state_->config.host + ":" + std::to_string(state_->config.port);
  state_->acceptor.open(endpoint.protocol(), ec);
  if (!ec) state_->acceptor.set_option(tcp::acceptor::reuse_address(true), ec);
  if (!ec) state_->acceptor.bind(endpoint, ec);
  if (!ec) state_->acceptor.listen(asio::socket_base::max_listen_connections, ec);
  if (ec) throw std::runtime_error("cannot listen on " + where + ": " + ec.message());
  Accept(state_);
}

TcpServer::~TcpServer() {
  boost::system::error_code ignored;
  state_->acceptor.close(ignored);
  state_->accepting = false;
  state_->retry.cancel();
}

tcp::endpoint TcpServer::endpoint() const { return state_->acceptor.local_endpoint(); }

void TcpServer::StopAccepting() {
  state_->accepting = false;
  boost::system::error_code ignored;
  state_->acceptor.close(ignored);
  state_->retry.cancel();
}

int TcpServer::connection_count() const { return static_cast<int>(state_->connections.size()); }

int TcpServer::pending_connection_count() const {
  return static_cast<int>(std::count_if(state_->connections.begin(), state_->connections.end(),
                                        [](const auto& c) { return !c->admitted(); }));
}

namespace {

// Out of file descriptors or memory: waiting is the only cure (accepting again at once
// fails again at once).
bool IsResourceShortage(const boost::system::error_code& ec) {
  return ec == asio::error::no_descriptors ||
         ec == boost::system::errc::too_many_files_open_in_system ||
         ec == asio::error::no_buffer_space || ec == asio::error::no_memory;
}

void OnAcceptFailure(const std::shared_ptr<TcpServer::State>& state,
                     const boost::system::error_code& ec) {
  const auto now = std::chrono::steady_clock::now();
  state->backoff = state->backoff.count() == 0
                       ? std::chrono::milliseconds(50)
                       : std::min(std::chrono::milliseconds(1000), state->backoff * 2);
  ++state->failures_unlogged;
  if (state->last_failure_log == std::chrono::steady_clock::time_point{} ||
      now - state->last_failure_log >= std::chrono::seconds(10)) {
    spdlog::warn("accept: {} ({} failure(s) since the last such line); pausing accepts for {} ms",
                 ec.message(), state->failures_unlogged, state->backoff.count());
    state->last_failure_log = now;
    state->failures_unlogged = 0;
  }
  state->retry.expires_after(state->backoff);
  state->retry.async_wait([state](boost::system::error_code wait_ec) {
    if (wait_ec || !state->accepting) return;
    Accept(state);
  });
}

void Admit(const std::shared_ptr<TcpServer::State>& state, tcp::socket socket) {
  boost::system::error_code ignored;
  socket.set_option(tcp::no_delay(true), ignored);
  auto connection = std::make_shared<TcpServer::Connection>(state, std::move(socket));
  int admitted = 0;
  std::shared_ptr<TcpServer::Connection> oldest_pending;
  int pending = 0;
  for (const auto& c : state->connections) {
    if (c->admitted()) {
      ++admitted;
    } else if (!c->done()) {
      ++pending;
      if (!oldest_pending || c->sequence() < oldest_pending->sequence()) oldest_pending = c;
    }
  }
  if (admitted >= state->config.max_connections) {
    spdlog::warn("{}: refused, {} robot connections open (limits.max_connections)",
                 connection->Describe(), admitted);
    state->connections.insert(connection);
    connection->Start();
    // The hub has a session for it now; tell it why and close.
    connection->Send(wire::MakeError(wire::Error::FLEET_FULL, "too many connections"));
    connection->Close();
    return;
  }
  if (pending >= state->config.max_pending_connections && oldest_pending) {
    // Room for the newcomer at the expense of the connection that has waited longest
    // without saying Hello. Told and closed here, not through the hub's Fail: a flood of
    // connections must not become a flood of log lines (one line every 10 s says how many).
    oldest_pending->Send(wire::MakeError(
        wire::Error::TIMEOUT, "no hello yet, and " + std::to_string(pending) +
                                  " connections are waiting to say hello (limits.max_pending_"
                                  "connections); the oldest is closed to make room"));
    oldest_pending->Close();
    ++state->evictions_unlogged;
    const auto now = std::chrono::steady_clock::now();
    if (state->last_eviction_log == std::chrono::steady_clock::time_point{} ||
        now - state->last_eviction_log >= std::chrono::seconds(10)) {
      spdlog::warn(
          "{} connection(s) that had not said hello closed to make room for new ones "
          "(limits.max_pending_connections {}), the latest {}",
          state->evictions_unlogged, state->config.max_pending_connections,
          oldest_pending->Describe());
      state->last_eviction_log = now;
      state->evictions_unlogged = 0;
    }
  }
  state->connections.insert(connection);
  connection->Start();
}

void Accept(const std::shared_ptr<TcpServer::State>& state) {
  state->acceptor.async_accept([state](boost::system::error_code ec, tcp::socket socket) {
    if (!state->accepting) return;
    if (ec) {
      if (ec == asio::error::operation_aborted) return;
      if (IsResourceShortage(ec)) {
        OnAcceptFailure(state, ec);
        return;
      }
      spdlog::warn("accept: {}", ec.message());
    } else {
      state->backoff = std::chrono::milliseconds(0);
      Admit(state, std::move(socket));
    }
    Accept(state);
  });
}

}  // namespace

}  // namespace vorex
