#include <charconv>
#include <stdexcept>

#include "client/robot_link.h"
#include "client/tcp_link.h"
#include "client/tls.h"
#if VOREX_HAVE_DDS
#include "client/dds_link.h"
#endif

namespace vorex {
namespace {

std::optional<uint32_t> ParseNumber(std::string_view text, uint32_t max) {
  uint32_t value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size() || value > max) return std::nullopt;
  return value;
}

}  // namespace

std::unique_ptr<RobotLink> OpenLink(const std::string& url, const LinkOptions& options) {
  const std::string_view u(url);
  const bool tls = u.rfind("tls://", 0) == 0;
  if (tls || u.rfind("tcp://", 0) == 0) {
    const std::string_view rest = u.substr(6);
    const size_t colon = rest.rfind(':');
    if (colon == std::string_view::npos || colon == 0) {
      throw std::invalid_argument("\"" + url + "\": expected " + std::string(u.substr(0, 3)) +
                                  "://HOST:PORT");
    }
    std::string host(rest.substr(0, colon));
    if (host.size() > 2 && host.front() == '[' && host.back() == ']') {
      host = host.substr(1, host.size() - 2);  // [::1]
    }
    const auto port = ParseNumber(rest.substr(colon + 1), 65535);
    if (!port || *port == 0) throw std::invalid_argument("\"" + url + "\": bad port");
    TcpLinkOptions tcp;
    if (tls) {
      try {
        options.tls.CheckComplete("--tls");
      } catch (const TlsError& e) {
        throw std::invalid_argument("\"" + url + "\": " + e.what());
      }
      tcp.tls = options.tls;
    }
    return MakeTcpLink(host, static_cast<uint16_t>(*port), tcp);
  }
  if (u.rfind("dds://", 0) == 0) {
    const auto domain = ParseNumber(u.substr(6), 232);  // DDS domain ids are 0..232
    if (!domain) throw std::invalid_argument("\"" + url + "\": expected dds://DOMAIN (0-232)");
#if VOREX_HAVE_DDS
    DdsLinkOptions dds;
    dds.cyclone_config = options.dds_config;
    dds.security_enclave = options.dds_enclave;
    dds.discovery_timeout = options.dds_discovery_timeout;
    return MakeDdsLink(*domain, dds);
#else
    (void)options;
    throw LinkError("\"" + url + "\": this build has no DDS");
#endif
  }
  throw std::invalid_argument("\"" + url +
                              "\": expected tcp://HOST:PORT, tls://HOST:PORT or dds://DOMAIN");
}

}  // namespace vorex
