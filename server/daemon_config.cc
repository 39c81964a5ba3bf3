#include "server/daemon_config.h"

#include <yaml-cpp/yaml.h>

#include <charconv>
#include <set>

namespace vorex {
namespace {

template <class T>
T Get(const YAML::Node& node, const std::string& where) {
  try {
    return node.as<T>();
  } catch (const YAML::Exception&) {
    throw ConfigError(where + ": bad value \"" + (node.IsScalar() ? node.Scalar() : "...") + "\"");
  }
}

void CheckKeys(const YAML::Node& node, const std::set<std::string>& known,
               const std::string& where) {
  if (!node.IsMap()) throw ConfigError(where + ": expected a mapping");
  for (const auto& kv : node) {
    const std::string key = kv.first.as<std::string>();
    if (!known.count(key)) {
      std::string list;
      for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
      throw ConfigError(where + ": unknown key \"" + key + "\" (known: " + list + ")");
    }
  }
}

double Positive(const YAML::Node& node, const std::string& where) {
  const double v = Get<double>(node, where);
  if (!(v > 0.0) || !std::isfinite(v)) throw ConfigError(where + ": must be > 0");
  return v;
}

// An integer in [lo, hi].
int64_t WholeNumber(const YAML::Node& node, const std::string& where, int64_t lo, int64_t hi) {
  const int64_t v = Get<int64_t>(node, where);
  if (v < lo || v > hi) {
    throw ConfigError(where + ": must be an integer from " + std::to_string(lo) + " to " +
                      std::to_string(hi));
  }
  return v;
}

}  // namespace

void ParseListen(const std::string& value, TcpServerConfig& config, const std::string& what) {
  const size_t colon = value.rfind(':');
  if (colon == std::string::npos || colon == 0) {
    throw ConfigError(what + ": \"" + value + "\" is not HOST:PORT");
  }
  std::string host = value.substr(0, colon);
  if (host.size() > 2 && host.front() == '[' && host.back() == ']')
    host = host.substr(1, host.size() - 2);
  const std::string port_text = value.substr(colon + 1);
  unsigned port = 0;
  const auto [end, ec] =
      std::from_chars(port_text.data(), port_text.data() + port_text.size(), port);
  if (ec != std::errc() || end != port_text.data() + port_text.size() || port > 65535) {
    throw ConfigError(what + ": \"" + port_text + "\" is not a port (0-65535)");
  }
  config.host = host;
  config.port = static_cast<uint16_t>(port);
}

void ParseWsListen(const std::string& value, FoxgloveWsConfig& config, const std::string& what) {
  TcpServerConfig address;
  ParseListen(value, address, what);
  config.host = address.host;
  config.port = address.port;
}

HubSchedule ParseSchedule(const std::string& value, const std::string& what) {
  if (value == "sync") return HubSchedule::kSync;
  if (value == "async") return HubSchedule::kAsync;
  throw ConfigError(what + ": \"" + value + "\" is not sync or async");
}

DaemonConfig LoadDaemonConfig(const std::filesystem::path& path) {
  DaemonConfig c;
  YAML::Node root;
  const std::string file = path.string();
  try {
    root = YAML::LoadFile(file);
  } catch (const YAML::BadFile&) {
    throw ConfigError(file + ": cannot read");
  } catch (const YAML::Exception& e) {
    throw ConfigError(file + ": not YAML: " + e.what());
  }
  if (root.IsNull()) return c;
  CheckKeys(root,
            {"listen",
             "db",
             "strategy",
             "policy",
             "token",
             "operator_token",
             "seed",
             "schedule",
             "dds",
             "limits",
             "map",
             "log_level",
             "snapshot_every_steps",
             "decision_budget_ms",
             "storage",
             "ws",
             "return_home",
             "target_coverage",
             "resume_grace_s",
             "alignment_confirmations",
             "alignment_witnesses",
             "tls"},
            file);
  const auto at = [&](const std::string& key) { return file + ": " + key; };
  if (root["listen"])
    ParseListen(Get<std::string>(root["listen"], at("listen")), c.tcp, at("listen"));
  if (root["db"]) c.db = Get<std::string>(root["db"], at("db"));
  if (root["strategy"]) c.hub.strategy = Get<std::string>(root["strategy"], at("strategy"));
  if (root["policy"]) c.hub.policy = Get<std::string>(root["policy"], at("policy"));
  if (root["token"]) c.hub.fleet_token = Get<std::string>(root["token"], at("token"));
  if (root["operator_token"]) {
    c.hub.operator_token = Get<std::string>(root["operator_token"], at("operator_token"));
  }
  if (root["seed"]) c.hub.seed = Get<uint64_t>(root["seed"], at("seed"));
  if (root["schedule"]) {
    c.hub.schedule =
        ParseSchedule(Get<std::string>(root["schedule"], at("schedule")), at("schedule"));
  }
  if (root["log_level"]) c.log_level = Get<std::string>(root["log_level"], at("log_level"));
  if (root["snapshot_every_steps"]) {
    c.hub.snapshot_every_steps = Get<int>(root["snapshot_every_steps"], at("snapshot_every_steps"));
  }
  if (root["decision_budget_ms"]) {
    c.hub.decision_budget = std::chrono::milliseconds(
        WholeNumber(root["decision_budget_ms"], at("decision_budget_ms"), 0, 3'600'000));
  }
  if (root["return_home"]) c.hub.return_home = Get<bool>(root["return_home"], at("return_home"));
  if (root["resume_grace_s"]) {
    const double v = Get<double>(root["resume_grace_s"], at("resume_grace_s"));
    if (!(v >= 0.0 && v <= 86400.0)) {
      throw ConfigError(at("resume_grace_s") + ": must be from 0 to 86400 [s]");
    }
    c.resume_grace_s = v;
  }
  if (root["alignment_confirmations"]) {
    c.hub.alignment_confirmations = static_cast<int>(
        WholeNumber(root["alignment_confirmations"], at("alignment_confirmations"), 1, 20));
  }
  if (root["alignment_witnesses"]) {
    c.hub.alignment_witnesses = static_cast<int>(
        WholeNumber(root["alignment_witnesses"], at("alignment_witnesses"), 0, 100));
  }
  if (root["target_coverage"]) {
    const double x = Get<double>(root["target_coverage"], at("target_coverage"));
    if (!(x > 0.0 && x <= 1.0)) {
      throw ConfigError(at("target_coverage") + ": " + std::to_string(x) +
                        " is not a coverage in (0, 1] (0.9 is 90 %)");
    }
    c.hub.target_coverage = x;
  }
  if (const YAML::Node dds = root["dds"]) {
    CheckKeys(dds, {"enabled", "domain", "config", "loopback", "reliable_scans", "enclave"},
              at("dds"));
    if (dds["enclave"]) c.dds_enclave = Get<std::string>(dds["enclave"], at("dds.enclave"));
    if (dds["loopback"]) c.dds_loopback = Get<bool>(dds["loopback"], at("dds.loopback"));
    if (dds["reliable_scans"]) {
      c.dds_reliable_scans = Get<bool>(dds["reliable_scans"], at("dds.reliable_scans"));
    }
    if (dds["enabled"]) c.dds_enabled = Get<bool>(dds["enabled"], at("dds.enabled"));
    if (dds["domain"]) {
      c.dds_domain = Get<uint32_t>(dds["domain"], at("dds.domain"));
      if (c.dds_domain > 232) throw ConfigError(at("dds.domain") + ": must be 0-232");
    }
    if (dds["config"]) c.dds_config = Get<std::string>(dds["config"], at("dds.config"));
  }
  if (const YAML::Node tls = root["tls"]) {
    CheckKeys(tls, {"cert", "key", "ca", "allow_plaintext"}, at("tls"));
    if (tls["cert"]) c.tcp.tls.cert = Get<std::string>(tls["cert"], at("tls.cert"));
    if (tls["key"]) c.tcp.tls.key = Get<std::string>(tls["key"], at("tls.key"));
    if (tls["ca"]) c.tcp.tls.ca = Get<std::string>(tls["ca"], at("tls.ca"));
    if (tls["allow_plaintext"]) {
      c.tcp.tls_allow_plaintext = Get<bool>(tls["allow_plaintext"], at("tls.allow_plaintext"));
    }
  }
  if (const YAML::Node ws = root["ws"]) {
    CheckKeys(ws,
              {"listen", "token", "max_viewers", "max_queued_bytes", "max_queued_per_subscription",
               "map_interval_s"},
              at("ws"));
    FoxgloveWsConfig w;
    if (!ws["listen"]) throw ConfigError(at("ws") + ": \"listen\" (HOST:PORT) is required");
    ParseWsListen(Get<std::string>(ws["listen"], at("ws.listen")), w, at("ws.listen"));
    if (ws["token"]) w.token = Get<std::string>(ws["token"], at("ws.token"));
    if (ws["max_viewers"]) {
      w.max_viewers =
          static_cast<int>(WholeNumber(ws["max_viewers"], at("ws.max_viewers"), 1, 1024));
    }
    if (ws["max_queued_bytes"]) {
      w.max_queued_bytes = static_cast<size_t>(
          WholeNumber(ws["max_queued_bytes"], at("ws.max_queued_bytes"), 65536, int64_t{1} << 34));
    }
    if (ws["max_queued_per_subscription"]) {
      w.max_queued_per_subscription = static_cast<int>(WholeNumber(
          ws["max_queued_per_subscription"], at("ws.max_queued_per_subscription"), 1, 100000));
    }
    if (ws["map_interval_s"]) {
      w.map_interval_s = Get<double>(ws["map_interval_s"], at("ws.map_interval_s"));
      if (!(w.map_interval_s >= 0.0) || !std::isfinite(w.map_interval_s)) {
        throw ConfigError(at("ws.map_interval_s") + ": must be >= 0");
      }
    }
    c.ws = w;
  }
  if (const YAML::Node l = root["limits"]) {
    CheckKeys(l,
              {"max_robots", "max_connections", "max_frame_bytes", "max_goal_requests_per_s",
               "goal_request_burst", "silence_timeout_s", "hello_timeout_s",
               "max_pending_connections", "max_queued_bytes_per_robot", "first_round_timeout_s",
               "auth_failures_before_backoff", "auth_backoff_s", "auth_backoff_max_s"},
              at("limits"));
    if (l["max_robots"])
      c.hub.max_robots = static_cast<int>(Positive(l["max_robots"], at("limits.max_robots")));
    if (l["max_connections"]) {
      c.tcp.max_connections =
          static_cast<int>(Positive(l["max_connections"], at("limits.max_connections")));
    }
    if (l["max_frame_bytes"]) {
      const double v = Positive(l["max_frame_bytes"], at("limits.max_frame_bytes"));
      if (v < 1024 || v > 0x7fffffff)
        throw ConfigError(at("limits.max_frame_bytes") + ": must be 1024 to 2147483647");
      c.tcp.max_frame_bytes = static_cast<size_t>(v);
      c.hub.max_frame_bytes = static_cast<uint32_t>(v);
    }
    if (l["max_goal_requests_per_s"]) {
      c.hub.max_goal_requests_per_s =
          Positive(l["max_goal_requests_per_s"], at("limits.max_goal_requests_per_s"));
    }
    if (l["goal_request_burst"]) {
      c.hub.goal_request_burst = Positive(l["goal_request_burst"], at("limits.goal_request_burst"));
    }
    if (l["silence_timeout_s"])
      c.hub.silence_timeout_s = Positive(l["silence_timeout_s"], at("limits.silence_timeout_s"));
    if (l["hello_timeout_s"])
      c.hub.hello_timeout_s = Positive(l["hello_timeout_s"], at("limits.hello_timeout_s"));
    if (l["max_pending_connections"]) {
      c.tcp.max_pending_connections = static_cast<int>(WholeNumber(
          l["max_pending_connections"], at("limits.max_pending_connections"), 1, 100000));
    }
    if (l["max_queued_bytes_per_robot"]) {
      c.hub.max_queued_bytes_per_robot = static_cast<size_t>(
          WholeNumber(l["max_queued_bytes_per_robot"], at("limits.max_queued_bytes_per_robot"),
                      65536, int64_t{1} << 40));
    }
    if (l["first_round_timeout_s"]) {
      c.hub.first_round_timeout_s =
          Positive(l["first_round_timeout_s"], at("limits.first_round_timeout_s"));
    }
    if (l["auth_failures_before_backoff"]) {
      c.hub.auth_failures_before_backoff =
          static_cast<int>(WholeNumber(l["auth_failures_before_backoff"],
                                       at("limits.auth_failures_before_backoff"), 1, 1000000));
    }
    if (l["auth_backoff_s"]) {
      c.hub.auth_backoff_s = Positive(l["auth_backoff_s"], at("limits.auth_backoff_s"));
    }
    if (l["auth_backoff_max_s"]) {
      c.hub.auth_backoff_max_s = Positive(l["auth_backoff_max_s"], at("limits.auth_backoff_max_s"));
    }
  }
  if (c.hub.auth_backoff_max_s < c.hub.auth_backoff_s) {
    throw ConfigError(file + ": limits.auth_backoff_max_s must be >= limits.auth_backoff_s");
  }
  if (const YAML::Node m = root["map"]) {
    CheckKeys(m,
              {"resolution", "origin", "width", "height", "max_cells", "min_resolution",
               "max_resolution"},
              at("map"));
    if (m["min_resolution"]) {
      c.hub.min_map_resolution = Positive(m["min_resolution"], at("map.min_resolution"));
    }
    if (m["max_resolution"]) {
      c.hub.max_map_resolution = Positive(m["max_resolution"], at("map.max_resolution"));
    }
    if (c.hub.max_map_resolution < c.hub.min_map_resolution) {
      throw ConfigError(at("map.max_resolution") + ": must be >= map.min_resolution");
    }
    double res = c.hub.default_map.resolution();
    Point2 origin = c.hub.default_map.origin();
    GridSize size = c.hub.default_map.size();
    if (m["resolution"]) res = Positive(m["resolution"], at("map.resolution"));
    if (m["origin"]) {
      const YAML::Node o = m["origin"];
      if (!o.IsSequence() || o.size() < 2)
        throw ConfigError(at("map.origin") + ": expected [x, y]");
      origin = {Get<double>(o[0], at("map.origin")), Get<double>(o[1], at("map.origin"))};
    }
    if (m["width"]) size.width = static_cast<int>(Positive(m["width"], at("map.width")));
    if (m["height"]) size.height = static_cast<int>(Positive(m["height"], at("map.height")));
    if (m["max_cells"])
      c.hub.max_map_cells = static_cast<int64_t>(Positive(m["max_cells"], at("map.max_cells")));
    if (res < c.hub.min_map_resolution || res > c.hub.max_map_resolution) {
      throw ConfigError(at("map.resolution") +
                        ": must be within map.min_resolution and "
                        "map.max_resolution");
    }
    c.hub.default_map = GridGeometry(res, origin, size);
  }
  if (const YAML::Node st = root["storage"]) {
    CheckKeys(st,
              {"busy_timeout_ms", "keep_runs", "max_age_days", "vacuum", "pose_interval_s",
               "record_scans", "synchronous", "checkpoint", "checkpoint_map_every_rounds"},
              at("storage"));
    if (st["synchronous"]) {
      const std::string mode = Get<std::string>(st["synchronous"], at("storage.synchronous"));
      if (mode != "full" && mode != "normal") {
        throw ConfigError(at("storage.synchronous") + ": \"" + mode +
                          "\": expected full or normal");
      }
      c.synchronous_full = mode == "full";
    }
    if (st["busy_timeout_ms"]) {
      c.busy_timeout_ms = static_cast<int>(
          WholeNumber(st["busy_timeout_ms"], at("storage.busy_timeout_ms"), 0, 600000));
    }
    if (st["keep_runs"]) {
      c.retention.keep_runs =
          static_cast<int>(WholeNumber(st["keep_runs"], at("storage.keep_runs"), 0, 1'000'000'000));
    }
    if (st["max_age_days"]) {
      c.retention.max_age_days = Positive(st["max_age_days"], at("storage.max_age_days"));
    }
    if (st["vacuum"]) c.retention.vacuum = Get<bool>(st["vacuum"], at("storage.vacuum"));
    if (st["pose_interval_s"]) {
      const double v = Get<double>(st["pose_interval_s"], at("storage.pose_interval_s"));
      if (!(v >= 0.0 && v <= 3600.0)) {
        throw ConfigError(at("storage.pose_interval_s") + ": must be from 0 to 3600 [s]");
      }
      c.hub.recording.pose_interval_s = v;
    }
    if (st["record_scans"]) {
      c.hub.recording.scans = Get<bool>(st["record_scans"], at("storage.record_scans"));
    }
    if (st["checkpoint"]) c.hub.checkpoint = Get<bool>(st["checkpoint"], at("storage.checkpoint"));
    if (st["checkpoint_map_every_rounds"]) {
      c.hub.checkpoint_map_every_rounds =
          static_cast<int>(WholeNumber(st["checkpoint_map_every_rounds"],
                                       at("storage.checkpoint_map_every_rounds"), 1, 1'000'000));
    }
  }
  return c;
}

}  // namespace vorex
