#include "client/tls.h"

#include <openssl/ssl.h>
#include <openssl/x509.h>
#include <openssl/x509v3.h>

#include <boost/asio/ssl/error.hpp>
#include <filesystem>
#include <functional>

namespace vorex {
namespace {

namespace ssl = boost::asio::ssl;

void Load(const std::string& what, const std::string& file,
          const std::function<void(boost::system::error_code&)>& load) {
  if (!std::filesystem::exists(file)) throw TlsError(what + ": " + file + ": no such file");
  boost::system::error_code ec;
  load(ec);
  if (ec) throw TlsError(what + ": " + file + ": " + ec.message());
}

ssl::context MakeContext(const TlsFiles& files, bool server) {
  files.CheckComplete("--tls");
  ssl::context context(server ? ssl::context::tls_server : ssl::context::tls_client);
  SSL_CTX* ctx = context.native_handle();
  SSL_CTX_set_min_proto_version(ctx, TLS1_2_VERSION);
  SSL_CTX_set_cipher_list(ctx, "ECDHE+AESGCM:ECDHE+CHACHA20");
  context.set_options(ssl::context::default_workarounds | ssl::context::no_compression);
  if (server) SSL_CTX_set_num_tickets(ctx, 0);
  Load("--tls-cert", files.cert,
       [&](boost::system::error_code& ec) { context.use_certificate_chain_file(files.cert, ec); });
  Load("--tls-key", files.key, [&](boost::system::error_code& ec) {
    context.use_private_key_file(files.key, ssl::context::pem, ec);
  });
  Load("--tls-ca", files.ca,
       [&](boost::system::error_code& ec) { context.load_verify_file(files.ca, ec); });
  context.set_verify_mode(ssl::verify_peer |
                          (server ? ssl::verify_fail_if_no_peer_cert : ssl::verify_none));
  if (server) {
    // The CA's name in the CertificateRequest, so that a client picks the right certificate.
    SSL_CTX_set_client_CA_list(ctx, SSL_load_client_CA_file(files.ca.c_str()));
  }
  return context;
}

std::string NameEntry(X509_NAME* name, int nid) {
  const int i = X509_NAME_get_index_by_NID(name, nid, -1);
  if (i < 0) return {};
  ASN1_STRING* data = X509_NAME_ENTRY_get_data(X509_NAME_get_entry(name, i));
  unsigned char* utf8 = nullptr;
  const int n = ASN1_STRING_to_UTF8(&utf8, data);
  if (n < 0) return {};
  std::string out(reinterpret_cast<char*>(utf8), static_cast<size_t>(n));
  OPENSSL_free(utf8);
  return out;
}

}  // namespace

void TlsFiles::CheckComplete(const std::string& what) const {
  if (cert.empty())
    throw TlsError(what + "-cert: missing (TLS needs --tls-cert, --tls-key, --tls-ca)");
  if (key.empty())
    throw TlsError(what + "-key: missing (TLS needs --tls-cert, --tls-key, --tls-ca)");
  if (ca.empty()) throw TlsError(what + "-ca: missing (TLS needs --tls-cert, --tls-key, --tls-ca)");
}

ssl::context MakeTlsServerContext(const TlsFiles& files) { return MakeContext(files, true); }
ssl::context MakeTlsClientContext(const TlsFiles& files) { return MakeContext(files, false); }

std::optional<TlsPeer> VerifiedPeer(SSL* ssl) {
  X509* cert = SSL_get1_peer_certificate(ssl);
  if (!cert || SSL_get_verify_result(ssl) != X509_V_OK) {
    X509_free(cert);
    return std::nullopt;
  }
  X509_NAME* subject = X509_get_subject_name(cert);
  TlsPeer peer{NameEntry(subject, NID_commonName), NameEntry(subject, NID_organizationalUnitName)};
  X509_free(cert);
  return peer;
}

std::string DescribeTlsFailure(const boost::system::error_code& ec, SSL* ssl) {
  if (ssl) {
    const long verify = SSL_get_verify_result(ssl);
    if (verify != X509_V_OK) {
      return std::string("certificate refused: ") + X509_verify_cert_error_string(verify);
    }
  }
  if (ec == ssl::error::stream_truncated) return "the peer closed the connection mid-handshake";
  std::string what = ec.message();
  const size_t paren = what.find(" (");
  if (paren != std::string::npos) what = what.substr(0, paren);  // " (SSL routines)"
  return what;
}

}  // namespace vorex
