#pragma once
// The files of one TLS end (client/tls.h), as a plain value: what LinkOptions and the servers'
// configurations carry without pulling in OpenSSL.

#include <string>

namespace vorex {

// PEM files: this end's certificate and key, and the CA that the peer's certificate must be
// signed by.
struct TlsFiles {
  std::string cert, key, ca;
  bool empty() const { return cert.empty() && key.empty() && ca.empty(); }
  // Throws TlsError (client/tls.h) naming the first missing one ("what" prefixes it: "--tls"
  // gives "--tls-key: missing").
  void CheckComplete(const std::string& what) const;
};

}  // namespace vorex
