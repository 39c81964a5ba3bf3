#pragma once
// vorexd's configuration: the YAML file (deploy/vorexd.yaml documents every key) and the
// flags that override it. Defaults are the embedded daemon's: loopback, a database file in the
// working directory, no fleet token (loopback clients only).

#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>

#include "server/decision_hub.h"
#include "server/tcp_server.h"

namespace vorex {

// A configuration file or value that cannot be used; the message names the file and key.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct DaemonConfig {
  TcpServerConfig tcp;  // listen
  HubConfig hub;
  std::string db = "vorex.db";
  bool dds_enabled = true;
  uint32_t dds_domain = 0;
  std::string dds_config;  // a Cyclone DDS XML file; empty: deploy/cyclonedds-loopback.xml
  std::string log_level = "info";
};

// Reads "path" over the defaults. Unknown keys and bad values throw ConfigError.
DaemonConfig LoadDaemonConfig(const std::filesystem::path& path);
// "HOST:PORT" ("[::1]:7411" for IPv6) into config.tcp; throws ConfigError naming "what".
void ParseListen(const std::string& value, TcpServerConfig& config, const std::string& what);
// "sync" | "async"; throws ConfigError.
HubSchedule ParseSchedule(const std::string& value, const std::string& what);

}  // namespace vorex
