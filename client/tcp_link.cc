#include "client/tcp_link.h"

#include <poll.h>

#include <boost/asio/connect.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/ssl/error.hpp>
#include <boost/asio/ssl/host_name_verification.hpp>
#include <boost/asio/ssl/stream.hpp>
#include <boost/asio/write.hpp>
#include <deque>

#include "proto/framing.h"

namespace vorex {
namespace {

namespace asio = boost::asio;
using asio::ip::tcp;

class TcpLink final : public RobotLink {
 public:
  TcpLink(const std::string& host, uint16_t port, const TcpLinkOptions& options)
      : socket_(io_), decoder_(options.max_frame_bytes) {
    describe_ = (options.tls.empty() ? "tcp://" : "tls://") + host + ":" + std::to_string(port);
    if (!options.tls.empty()) {
      try {
        tls_context_.emplace(MakeTlsClientContext(options.tls));
      } catch (const TlsError& e) {
        throw LinkError(describe_ + ": " + e.what());
      }
    }
    const auto start = std::chrono::steady_clock::now();
    boost::system::error_code ec;
    tcp::resolver resolver(io_);
    const auto endpoints = resolver.resolve(host, std::to_string(port), ec);
    if (ec) throw LinkError(describe_ + ": cannot resolve: " + ec.message());
    // A connect with a deadline: async, run for at most the timeout.
    bool done = false;
    asio::async_connect(socket_, endpoints, [&](boost::system::error_code e, const tcp::endpoint&) {
      ec = e;
      done = true;
    });
    io_.run_for(options.connect_timeout);
    if (!done) {
      socket_.close(ec);
      throw LinkError(describe_ + ": connect timed out");
    }
    if (ec) throw LinkError(describe_ + ": cannot connect: " + ec.message());
    io_.restart();
    socket_.set_option(tcp::no_delay(true), ec);
    if (tls_context_)
      Handshake(host, options.connect_timeout - (std::chrono::steady_clock::now() - start));
  }

  ~TcpLink() override { Close(); }

  void Send(const wire::ClientMessage& message) override {
    if (!socket_.is_open()) throw LinkError(describe_ + ": closed");
    const std::string frame = wire::EncodeFrame(message);
    boost::system::error_code ec;
    if (tls_) {
      asio::write(*tls_, asio::buffer(frame), ec);
    } else {
      asio::write(socket_, asio::buffer(frame), ec);
    }
    if (ec) throw LinkError(describe_ + ": send: " + ec.message());
  }

  std::optional<wire::ServerMessage> Receive(std::chrono::milliseconds timeout) override {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      const wire::FrameResult frame = decoder_.Next();
      if (frame.status == wire::FrameStatus::kFrame) {
        wire::ParsedServerMessage parsed = wire::ParseServerMessage(frame.body);
        if (parsed.status != wire::MessageStatus::kOk) {
          throw LinkError(describe_ + ": the server sent a message this client cannot read (" +
                          std::string(wire::ToString(parsed.status)) + ")");
        }
        return std::move(parsed.message);
      }
      if (frame.status != wire::FrameStatus::kNeedMore) {
        throw LinkError(describe_ + ": bad frame from the server: " +
                        std::string(wire::ToString(frame.status)));
      }
      if (eof_ || !socket_.is_open()) throw LinkError(describe_ + ": the server closed the link");
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) return std::nullopt;
      pollfd fd{socket_.native_handle(), POLLIN, 0};
      // Bytes TLS has decrypted already are not on the socket.
      const bool pending = tls_ && SSL_pending(tls_->native_handle()) > 0;
      const int ready = pending ? 1 : ::poll(&fd, 1, static_cast<int>(left.count()));
      if (ready == 0) return std::nullopt;
      if (ready < 0) {
        if (errno == EINTR) continue;
        throw LinkError(describe_ + ": poll failed");
      }
      char buffer[16 * 1024];
      boost::system::error_code ec;
      const size_t n = tls_ ? tls_->read_some(asio::buffer(buffer), ec)
                            : socket_.read_some(asio::buffer(buffer), ec);
      if (ec == asio::error::eof || (tls_ && ec == asio::ssl::error::stream_truncated)) {
        eof_ = true;
      } else if (ec && tls_ && ec.category() == asio::error::get_ssl_category()) {
        // TLS 1.3: the server's verdict on this client's certificate arrives after the
        // handshake, as an alert on the first read.
        throw LinkError(describe_ +
                        ": the server refused the TLS session: " + DescribeTlsFailure(ec, nullptr));
      } else if (ec) {
        throw LinkError(describe_ + ": receive: " + ec.message());
      }
      decoder_.Feed(std::string_view(buffer, n));
    }
  }

  void Close() override {
    boost::system::error_code ignored;
    if (socket_.is_open()) {
      socket_.shutdown(tcp::socket::shutdown_both, ignored);
      socket_.close(ignored);
    }
  }

  std::string Describe() const override { return describe_; }

 private:
  // The TLS handshake within "timeout"; throws LinkError naming what failed.
  void Handshake(const std::string& host, std::chrono::steady_clock::duration timeout) {
    tls_ = std::make_unique<asio::ssl::stream<tcp::socket&>>(socket_, *tls_context_);
    SSL* ssl = tls_->native_handle();
    boost::system::error_code ec;
    const bool is_address = (asio::ip::make_address(host, ec), !ec);
    if (!is_address) SSL_set_tlsext_host_name(ssl, host.c_str());  // SNI
    tls_->set_verify_callback(asio::ssl::host_name_verification(host));
    bool done = false;
    tls_->async_handshake(asio::ssl::stream_base::client, [&](boost::system::error_code e) {
      ec = e;
      done = true;
    });
    io_.run_for(std::chrono::duration_cast<std::chrono::milliseconds>(timeout));
    if (!done) {
      socket_.close(ec);
      throw LinkError(describe_ + ": the TLS handshake timed out");
    }
    io_.restart();
    if (ec) {
      const std::string why = DescribeTlsFailure(ec, ssl);
      socket_.close(ec);
      throw LinkError(describe_ + ": TLS handshake failed: " + why);
    }
  }

  asio::io_context io_;
  std::optional<asio::ssl::context> tls_context_;
  tcp::socket socket_;
  std::unique_ptr<asio::ssl::stream<tcp::socket&>> tls_;
  wire::FrameDecoder decoder_;
  bool eof_ = false;
  std::string describe_;
};

}  // namespace

std::unique_ptr<RobotLink> MakeTcpLink(const std::string& host, uint16_t port,
                                       TcpLinkOptions options) {
  return std::make_unique<TcpLink>(host, port, options);
}

}  // namespace vorex
