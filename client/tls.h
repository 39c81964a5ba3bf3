#pragma once
// TLS for the TCP transport, both ends (Boost.Asio over OpenSSL): TLS 1.3, 1.2 as the floor
// (ECDHE with AES-GCM or ChaCha20 only), mutual authentication against one CA (the keystore's
// identity CA, client/keystore.h). The server requires and verifies the client's certificate;
// the client verifies the server's and its host name. No session tickets: nothing arrives on
// a connection after the handshake but the peer's messages.

#include <boost/asio/ssl/context.hpp>
#include <boost/system/error_code.hpp>
#include <optional>
#include <stdexcept>
#include <string>

#include "client/tls_files.h"

namespace vorex {

class TlsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Throws TlsError naming the file that cannot be read or does not fit.
boost::asio::ssl::context MakeTlsServerContext(const TlsFiles& files);
boost::asio::ssl::context MakeTlsClientContext(const TlsFiles& files);

// What a verified peer certificate says: subject CN (the robot's or operator's name) and OU
// (its role: robot, operator, server; client/keystore.h).
struct TlsPeer {
  std::string name;
  std::string role;
};
// The verified peer of a finished handshake; nullopt when it sent no certificate.
std::optional<TlsPeer> VerifiedPeer(SSL* ssl);

// A failed handshake (or a read that got the peer's alert), in words: the certificate check's
// verdict when there was one ("certificate has expired"), else OpenSSL's reason.
std::string DescribeTlsFailure(const boost::system::error_code& ec, SSL* ssl);

}  // namespace vorex
