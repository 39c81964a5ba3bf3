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
#include "server/foxglove_ws.h"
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
  // [ms] how long a database write waits for another connection's lock before it fails
  // (storage.busy_timeout_ms): short, so that a locked database does not stall the hub's one
  // thread; a write that fails is answered STORAGE_UNAVAILABLE (server/decision_hub.h).
  int busy_timeout_ms = 250;
  // Every commit fsync'ed (storage.synchronous: full, the default; normal: synced at
  // checkpoints only), so that an answered decision survives a power cut (RunStoreOptions).
  bool synchronous_full = true;
  // [s] At start, an episode an earlier vorexd left open with a checkpoint (one that was
  // killed, or lost power) is resumed: its robots have this long to reconnect (resume_grace_s;
  // --resume-grace). 0: nothing is resumed, the episode is marked interrupted.
  double resume_grace_s = 60.0;
  // Runs pruned at start, before the new run is created (storage.keep_runs,
  // storage.max_age_days; RunStore::Prune): none set, nothing is deleted.
  RetentionPolicy retention;
  bool dds_enabled = true;
  uint32_t dds_domain = 0;
  // A Cyclone DDS configuration (a file, or an XML document); empty: Cyclone's default, i.e.
  // CYCLONEDDS_URI when it is set.
  std::string dds_config;
  // The configuration keeps DDS on this machine: DDS robots count as loopback peers.
  bool dds_loopback = false;
  // Reliable scan readers (the vorex link's writers); false also matches ROS 2 SensorDataQoS.
  bool dds_reliable_scans = true;
  // DDS Security with this enclave of a keystore (dds.enclave, --dds-enclave); empty: none.
  std::string dds_enclave;
  std::string log_level = "info";
  // The live view (server/foxglove_ws.h): the ws: section, --ws-listen; none unless set.
  std::optional<FoxgloveWsConfig> ws;
};

// Reads "path" over the defaults. Unknown keys and bad values throw ConfigError.
DaemonConfig LoadDaemonConfig(const std::filesystem::path& path);
// "HOST:PORT" ("[::1]:7411" for IPv6) into config.tcp; throws ConfigError naming "what".
void ParseListen(const std::string& value, TcpServerConfig& config, const std::string& what);
// "HOST:PORT" into config.host and config.port, as ParseListen; throws ConfigError naming "what".
void ParseWsListen(const std::string& value, FoxgloveWsConfig& config, const std::string& what);
// "sync" | "async"; throws ConfigError.
HubSchedule ParseSchedule(const std::string& value, const std::string& what);

}  // namespace vorex
