// vorexd: the vorex decision server. Robots connect over TCP (proto/vorex.proto) or DDS
// (ROS 2 types, proto/README.md), register with the fleet token, report their scans and ask
// for goals; every episode, decision and metric goes to the SQLite database as it happens.
//
// stdout: one line "listening tcp://HOST:PORT" once the socket is bound (the port it bound,
// when --listen asked for port 0), for scripts and tests; with the live view (--ws-listen) a
// second line "listening ws://HOST:PORT" likewise. stderr: the log, one line per event.
// Exit codes: 0 after SIGTERM/SIGINT and a clean shutdown, 2 for a bad flag or configuration,
// 1 when the server cannot start (port taken, database unusable), or when at shutdown the
// database still refuses what the server owes it (the log's last error line says what: the
// end of the run, an episode's end, goal outcomes).

#include <dlfcn.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/address.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/signal_set.hpp>
#include <boost/asio/steady_timer.hpp>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>

#include "server/daemon_config.h"
#include "server/decision_hub.h"
#include "server/foxglove_ws.h"
#include "server/tcp_server.h"
#include "sim/truth_strategies.h"
#include "storage/run_store.h"
#if VOREX_HAVE_DDS
#include "server/dds_transport.h"
#endif
#if VOREX_HAVE_LEARNED
#include "policy/learned/learned_strategies.h"
#endif

namespace asio = boost::asio;

namespace vorex {
namespace {

struct Flags {
  std::string config;
  std::optional<std::string> listen, db, strategy, policy, token, schedule, log_level, dds_config;
  std::optional<std::string> operator_token;
  std::optional<std::string> ws_listen, ws_token;
  std::optional<std::string> tls_cert, tls_key, tls_ca, dds_enclave;
  bool tls_allow_plaintext = false;
  std::optional<uint32_t> dds_domain;
  bool no_dds = false;
  bool dds_loopback = false;
  bool dds_best_effort_scans = false;
  std::optional<int> max_robots;
  std::optional<double> silence_timeout_s, hello_timeout_s;
  std::optional<double> pose_interval_s;
  std::optional<int64_t> decision_budget_ms;
  bool record_scans = false;
  bool return_home = false;
  std::optional<double> target_coverage;
  std::optional<double> resume_grace_s;
  std::optional<int> alignment_confirmations;
  std::optional<int> alignment_witnesses;
};

// The database could not be opened for this daemon (owned by another process, corrupt, not a
// database): a start-up error like a bad flag, exit 2.
class StoreOpenError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

std::unique_ptr<RunStore> OpenStore(const DaemonConfig& config) {
  try {
    return std::make_unique<RunStore>(config.db,
                                      RunStoreOptions{.busy_timeout_ms = config.busy_timeout_ms,
                                                      .synchronous_full = config.synchronous_full});
  } catch (const StorageError& e) {
    throw StoreOpenError(e.what());
  }
}

int Serve(const DaemonConfig& config) {
  const std::unique_ptr<RunStore> owned_store = OpenStore(config);
  RunStore& store = *owned_store;
  // The episode an earlier daemon left open, resumed unless told not to.
  std::optional<ResumableEpisode> resumable;
  if (config.resume_grace_s > 0.0 && config.hub.checkpoint) {
    try {
      resumable = store.FindResumableEpisode();
    } catch (const StorageError& e) {
      spdlog::error(
          "{}: the open episode's checkpoint cannot be read ({}); it is marked "
          "interrupted",
          config.db, e.what());
    }
  }
  const InterruptedCounts interrupted =
      store.MarkInterrupted(resumable ? std::optional(resumable->episode.id) : std::nullopt);
  if (interrupted.runs > 0 || interrupted.episodes > 0) {
    spdlog::warn(
        "{}: marked {} run(s) and {} episode(s) left running by an earlier process "
        "as interrupted",
        config.db, interrupted.runs, interrupted.episodes);
  }
  if (config.retention.keep_runs || config.retention.max_age_days) {
    const PruneResult pruned = store.Prune(config.retention);
    spdlog::info(
        "{}: retention deleted {} run(s), {} episode(s), {} decision(s), {} map snapshot(s)",
        config.db, pruned.runs.size(), pruned.episodes, pruned.decisions, pruned.map_snapshots);
  }
  const nlohmann::json run_config = {
      {"schedule", config.hub.schedule == HubSchedule::kSync ? "sync" : "async"},
      {"seed", config.hub.seed},
      {"policy", config.hub.policy},
      {"max_robots", config.hub.max_robots},
      {"decision_budget_ms",
       std::chrono::duration_cast<std::chrono::milliseconds>(config.hub.decision_budget).count()},
      {"silence_timeout_s", config.hub.silence_timeout_s},
      {"return_home", config.hub.return_home},
      {"alignment_confirmations", config.hub.alignment_confirmations},
      {"alignment_witnesses", config.hub.alignment_witnesses},
      {"target_coverage", config.hub.target_coverage ? nlohmann::json(*config.hub.target_coverage)
                                                     : nlohmann::json(nullptr)},
      {"listen", config.tcp.host + ":" + std::to_string(config.tcp.port)},
      {"dds", config.dds_enabled ? nlohmann::json(config.dds_domain) : nlohmann::json(nullptr)}};
  // A resumed episode's run goes on; else a new run.
  const RunId run = resumable
                        ? resumable->run
                        : store.CreateRun({config.hub.strategy, "fleet", run_config.dump(), ""});
  {
    boost::system::error_code ec;
    const auto address = asio::ip::make_address(config.tcp.host, ec);
    if (!ec && !address.is_loopback() && config.hub.fleet_token.empty() && config.tcp.tls.empty()) {
      spdlog::warn(
          "--listen {}: not a loopback address, and there is no fleet token: only clients on "
          "this machine (loopback) will be admitted, every other robot gets BAD_TOKEN. Set "
          "--token (or token: in the configuration) to serve robots on the network",
          config.tcp.host);
    }
  }

  asio::io_context io(1);
  // Before the "listening" line: a SIGTERM sent as soon as the port is known is handled.
  asio::signal_set signals(io, SIGINT, SIGTERM);
  std::unique_ptr<FoxgloveWsServer> ws;  // outlives the hub, which calls it
  DecisionHub hub(config.hub, &store, run);
  if (resumable) {
    try {
      hub.Resume(*resumable, config.resume_grace_s);
    } catch (const std::exception& e) {
      spdlog::error("episode {} of run {} cannot be resumed: {}; it is marked interrupted",
                    resumable->episode.id.value, run.value, e.what());
      store.InterruptEpisode(resumable->episode.id);
    }
  }
  TcpServer tcp(io, hub, config.tcp);
  const auto endpoint = tcp.endpoint();
  const std::string host = endpoint.address().is_v6() ? "[" + endpoint.address().to_string() + "]"
                                                      : endpoint.address().to_string();
  std::printf("listening %s://%s:%u\n", config.tcp.tls.empty() ? "tcp" : "tls", host.c_str(),
              static_cast<unsigned>(endpoint.port()));
  if (!config.tcp.tls.empty()) {
    spdlog::info("tls: certificate {}, clients' certificates checked against {}; plaintext {}",
                 config.tcp.tls.cert, config.tcp.tls.ca,
                 config.tcp.tls_allow_plaintext ? "admitted from anywhere (tls.allow_plaintext)"
                                                : "from loopback only");
  }
  if (config.ws) {
    ws = std::make_unique<FoxgloveWsServer>(io, *config.ws);
    hub.SetLiveView(ws.get());
    const auto bound = ws->endpoint();
    const std::string ws_host = bound.address().is_v6() ? "[" + bound.address().to_string() + "]"
                                                        : bound.address().to_string();
    std::printf("listening ws://%s:%u\n", ws_host.c_str(), static_cast<unsigned>(bound.port()));
    spdlog::info("live view: ws://{}:{} (Foxglove WebSocket), {}", ws_host, bound.port(),
                 config.ws->token.empty() ? "loopback viewers only" : "token required");
  }
  std::fflush(stdout);
  spdlog::info("run {} in {}: strategy {}, {} schedule, {}", run.value, config.db,
               config.hub.strategy, config.hub.schedule == HubSchedule::kSync ? "sync" : "async",
               config.hub.fleet_token.empty() ? "no fleet token (loopback clients only)"
                                              : "fleet token required");

#if VOREX_HAVE_DDS
  std::unique_ptr<DdsTransport> dds;
  if (config.dds_enabled) {
    DdsTransportOptions options;
    options.cyclone_config = config.dds_config;
    options.peers_are_loopback = config.dds_loopback;
    options.reliable_scans = config.dds_reliable_scans;
    options.operator_token = config.hub.operator_token;
    options.security_enclave = config.dds_enclave;
    options.log = [](const std::string& line) { spdlog::warn("{}", line); };
    dds = std::make_unique<DdsTransport>(
        hub, config.dds_domain, options,
        [&io](std::function<void()> f) { asio::post(io, std::move(f)); });
    spdlog::info(
        "dds: domain {}{}{}{}", config.dds_domain,
        config.dds_enclave.empty() ? "" : ", DDS Security (enclave " + config.dds_enclave + ")",
        config.dds_loopback ? ", peers on loopback" : "",
        config.dds_reliable_scans ? "" : ", best-effort scans");
  }
#else
  if (config.dds_enabled) spdlog::warn("this build has no DDS; serving TCP only");
#endif

  asio::steady_timer ticker(io);
  std::function<void()> tick = [&] {
    ticker.expires_after(std::chrono::milliseconds(250));
    ticker.async_wait([&](boost::system::error_code ec) {
      if (ec) return;
      hub.CheckTimeouts();
      tick();
    });
  };
  tick();

  asio::steady_timer drain(io);
  std::chrono::steady_clock::time_point give_up;
  std::function<void()> wait_closed = [&] {
    if ((tcp.connection_count() == 0 && (!ws || ws->viewer_count() == 0)) ||
        std::chrono::steady_clock::now() > give_up) {
      io.stop();
      return;
    }
    drain.expires_after(std::chrono::milliseconds(10));
    drain.async_wait([&](boost::system::error_code) { wait_closed(); });
  };
  signals.async_wait([&](boost::system::error_code ec, int signal) {
    if (ec) return;
    spdlog::info("signal {}: shutting down", signal);
    tcp.StopAccepting();
    if (ws) ws->Stop();
    ticker.cancel();
    hub.Shutdown("the server is shutting down");
    // Let the robots' last messages (Bye) go out: stop once every connection has closed, or
    // after 2 s at most.
    give_up = std::chrono::steady_clock::now() + std::chrono::seconds(2);
    wait_closed();
  });

  io.run();
#if VOREX_HAVE_DDS
  dds.reset();
#endif
  // What the hub could not store (the database was full, locked or read-only) it retried at
  // Shutdown; what still fails is named, and the exit code says it.
  std::vector<std::string> unstored = hub.unstored_writes();
  try {
    store.FinishRun(run, RunStatus::kFinished);
  } catch (const std::exception& e) {
    unstored.push_back("the end of run " + std::to_string(run.value) + " (" + e.what() + ")");
  }
  if (!unstored.empty()) {
    std::string list;
    for (const std::string& w : unstored) list += (list.empty() ? "" : "; ") + w;
    spdlog::error(
        "storage: could not store {} item(s): {}. What the database holds is intact; a run "
        "left running is marked interrupted by the next vorexd on {}",
        unstored.size(), list, config.db);
    return 1;
  }
  try {
    store.CheckpointWal();
  } catch (const std::exception& e) {
    spdlog::warn("storage: the WAL of {} was not checkpointed: {}", config.db, e.what());
  }
  if (hub.out_of_time_decisions() > 0) {
    spdlog::warn(
        "{} decision round(s) ran out of the {} ms decision budget", hub.out_of_time_decisions(),
        std::chrono::duration_cast<std::chrono::milliseconds>(config.hub.decision_budget).count());
  }
  spdlog::info("run {} finished; {} episode(s); database {} checkpointed{}", run.value,
               hub.episode_count(), config.db,
               hub.storage_failures() > 0
                   ? " (" + std::to_string(hub.storage_failures()) +
                         " write(s) had failed on the way; everything owed is stored now)"
                   : std::string());
  return 0;
}

}  // namespace
}  // namespace vorex

int main(int argc, char** argv) {
  using namespace vorex;
  spdlog::set_default_logger(spdlog::stderr_color_mt("vorexd"));
  spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%e %^%l%$ %v");

  CLI::App app{"vorexd: the vorex decision server for a fleet of exploring robots"};
  app.footer(
      "Flags override the --config file (deploy/vorexd.yaml documents every key).\n"
      "Prints `listening tcp://HOST:PORT` on stdout once bound; logs to stderr.\n"
      "SIGTERM or SIGINT: tells the robots, closes the episode, checkpoints the database.");
  Flags f;
  app.add_option("--config", f.config, "YAML configuration file")->check(CLI::ExistingFile);
  app.add_option("--listen", f.listen,
                 "TCP address HOST:PORT (default 127.0.0.1:7411; port 0: any)");
  app.add_option("--db", f.db, "SQLite database file (default ./vorex.db)");
  app.add_option("--strategy", f.strategy, "Exploration strategy (default cost)");
  app.add_option("--policy", f.policy,
                 "Checkpoint of a learned strategy (default: the shipped one)");
  app.add_option("--token", f.token,
                 "Fleet token robots must present; without one only loopback clients are admitted");
  app.add_option("--operator-token", f.operator_token,
                 "Token operators (vorex ctl) must present; without one only loopback operators "
                 "are admitted (config key operator_token)");
  app.add_option("--schedule", f.schedule, "sync (decision rounds, default) or async")
      ->check(CLI::IsMember({"sync", "async"}));
  app.add_option("--dds-domain", f.dds_domain, "DDS domain id (default 0)")
      ->check(CLI::Range(0, 232));
  app.add_option("--dds-config", f.dds_config, "Cyclone DDS XML configuration file");
  app.add_flag("--no-dds", f.no_dds, "Serve TCP only");
  app.add_option("--dds-enclave", f.dds_enclave,
                 "DDS Security with this enclave of a vorex keys keystore (KEYSTORE/enclaves/"
                 "vorexd): every topic encrypted and signed, robots need their own enclaves "
                 "(config key dds.enclave)");
  app.add_flag("--dds-loopback", f.dds_loopback,
               "The DDS configuration restricts DDS to this machine: DDS robots count as "
               "loopback clients (admitted without a token)");
  app.add_flag("--dds-best-effort-scans", f.dds_best_effort_scans,
               "Read rt/<robot>/scan best effort, so that ROS 2 LiDAR drivers publishing "
               "SensorDataQoS match (dds.reliable_scans: false)");
  app.add_option("--decision-budget-ms", f.decision_budget_ms,
                 "Time budget of one decision round [ms]; robots it leaves undecided get no "
                 "target (reason out_of_time). 0: none, the default (decisions never depend on "
                 "time)")
      ->check(CLI::Range(int64_t{0}, int64_t{3'600'000}));
  app.add_flag("--return-home", f.return_home,
               "End every episode with the robots sent to their start poses: once a round has "
               "no target for any robot (done, or no frontier left), each robot's next goal is "
               "its start pose (config key return_home)");
  app.add_option("--target-coverage", f.target_coverage,
                 "Every episode's target coverage, a known share of the merged map in (0, 1]: "
                 "once reached, every robot is answered done (config key target_coverage; "
                 "default none, the fleet ends its episodes)")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--resume-grace", f.resume_grace_s,
                 "At start, resume the episode an earlier vorexd left open on the database (it "
                 "was killed or lost power) and give its robots this many seconds to reconnect; "
                 "0: mark it interrupted instead (config key resume_grace_s, default 60)")
      ->check(CLI::Range(0.0, 86400.0));
  app.add_option("--alignment-confirmations", f.alignment_confirmations,
                 "Robots without start poses: registrations after the first that must find "
                 "the same match before it is taken; more accept fewer wrong merges and align "
                 "later (config key alignment_confirmations, default 1)")
      ->check(CLI::Range(1, 20));
  app.add_option("--alignment-witnesses", f.alignment_witnesses,
                 "Robots without start poses: scans of other robots that saw through where a "
                 "robot would stand (robots see each other on their LiDAR) that refuse its match "
                 "or undo its estimate; 0: no such check, for robots the others' LiDAR cannot see "
                 "(config key alignment_witnesses, default 2)")
      ->check(CLI::Range(0, 100));
  app.add_option("--max-robots", f.max_robots, "Robots per episode (default 64)")
      ->check(CLI::Range(1, 1024));
  app.add_option("--silence-timeout", f.silence_timeout_s,
                 "Seconds of silence after which a robot is dropped (default 30)")
      ->check(CLI::PositiveNumber);
  app.add_option("--hello-timeout", f.hello_timeout_s,
                 "Seconds a new connection has to say hello (default 10)")
      ->check(CLI::PositiveNumber);
  app.add_option("--pose-interval", f.pose_interval_s,
                 "Store a robot's pose at most once per this many seconds of its observations' "
                 "stamps; 0: every observation (storage.pose_interval_s, default 0.2)")
      ->check(CLI::Range(0.0, 3600.0));
  app.add_flag("--record-scans", f.record_scans,
               "Store the scans of the stored poses too, for `vorex export --mcap` "
               "(storage.record_scans)");
  app.add_option("--ws-listen", f.ws_listen,
                 "Serve the live view (Foxglove WebSocket) at HOST:PORT (port 0: any); off by "
                 "default");
  app.add_option("--ws-token", f.ws_token,
                 "Token viewers must present (ws://HOST:PORT/?token=...); without one the live "
                 "view binds and admits loopback only");
  app.add_option("--tls-cert", f.tls_cert,
                 "TLS: this server's certificate (PEM; vorex keys: KEYSTORE/enclaves/vorexd/"
                 "cert.pem). With --tls-key and --tls-ca, TCP clients speak TLS (tls://) and "
                 "prove who they are with a certificate (config key tls.cert)");
  app.add_option("--tls-key", f.tls_key, "TLS: the server's private key (PEM; tls.key)");
  app.add_option("--tls-ca", f.tls_ca,
                 "TLS: the CA clients' certificates must be signed by (KEYSTORE/public/"
                 "ca.cert.pem; tls.ca)");
  app.add_flag("--tls-allow-plaintext", f.tls_allow_plaintext,
               "With TLS: admit plaintext TCP from other machines too (default: loopback only; "
               "tls.allow_plaintext)");
  app.add_option("--log-level", f.log_level, "trace, debug, info, warn, error (default info)")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }

  DaemonConfig config;
  try {
    if (!f.config.empty()) config = LoadDaemonConfig(f.config);
    if (f.listen) ParseListen(*f.listen, config.tcp, "--listen");
    if (f.db) config.db = *f.db;
    if (f.strategy) config.hub.strategy = *f.strategy;
    if (f.policy) config.hub.policy = *f.policy;
    if (f.token) config.hub.fleet_token = *f.token;
    if (f.operator_token) config.hub.operator_token = *f.operator_token;
    if (f.schedule) config.hub.schedule = ParseSchedule(*f.schedule, "--schedule");
    if (f.dds_domain) config.dds_domain = *f.dds_domain;
    if (f.dds_config) config.dds_config = *f.dds_config;
    if (f.dds_enclave) config.dds_enclave = *f.dds_enclave;
    if (f.no_dds) config.dds_enabled = false;
    if (f.dds_loopback) config.dds_loopback = true;
    if (f.dds_best_effort_scans) config.dds_reliable_scans = false;
    if (f.max_robots) config.hub.max_robots = *f.max_robots;
    if (f.return_home) config.hub.return_home = true;
    if (f.resume_grace_s) config.resume_grace_s = *f.resume_grace_s;
    if (f.alignment_confirmations) config.hub.alignment_confirmations = *f.alignment_confirmations;
    if (f.alignment_witnesses) config.hub.alignment_witnesses = *f.alignment_witnesses;
    if (f.target_coverage) {
      if (*f.target_coverage <= 0.0) {
        throw ConfigError("--target-coverage: 0 is not a coverage in (0, 1] (0.9 is 90 %)");
      }
      config.hub.target_coverage = *f.target_coverage;
    }
    if (f.decision_budget_ms) {
      config.hub.decision_budget = std::chrono::milliseconds(*f.decision_budget_ms);
    }
    if (f.silence_timeout_s) config.hub.silence_timeout_s = *f.silence_timeout_s;
    if (f.hello_timeout_s) config.hub.hello_timeout_s = *f.hello_timeout_s;
    if (f.log_level) config.log_level = *f.log_level;
    if (f.pose_interval_s) config.hub.recording.pose_interval_s = *f.pose_interval_s;
    if (f.record_scans) config.hub.recording.scans = true;
    if (f.ws_listen) {
      if (!config.ws) config.ws.emplace();
      ParseWsListen(*f.ws_listen, *config.ws, "--ws-listen");
    }
    if (f.ws_token) {
      if (!config.ws) throw ConfigError("--ws-token: there is no live view (--ws-listen)");
      config.ws->token = *f.ws_token;
    }
    if (config.ws) FoxgloveWsServer::Check(*config.ws);
    if (f.tls_cert) config.tcp.tls.cert = *f.tls_cert;
    if (f.tls_key) config.tcp.tls.key = *f.tls_key;
    if (f.tls_ca) config.tcp.tls.ca = *f.tls_ca;
    if (f.tls_allow_plaintext) config.tcp.tls_allow_plaintext = true;
    if (!config.tcp.tls.empty()) MakeTlsServerContext(config.tcp.tls);  // every file, now
  } catch (const TlsError& e) {
    std::cerr << "vorexd: " << e.what() << "\n";
    return 2;
  } catch (const FoxgloveWsConfigError& e) {
    std::cerr << "vorexd: " << e.what() << "\n";
    return 2;
  } catch (const ConfigError& e) {
    std::cerr << "vorexd: " << e.what() << "\n";
    return 2;
  }
  // Never served: a decision server has no ground truth to give it.
  if (IsGroundTruthStrategy(config.hub.strategy)) {
    std::cerr << "vorexd: strategy " << config.hub.strategy
              << ": it sees the ground truth and is for `vorex sim`/`vorex eval` only\n";
    return 2;
  }
  spdlog::set_level(spdlog::level::from_str(config.log_level));
  config.tcp.max_frame_bytes = config.hub.max_frame_bytes;

#if VOREX_HAVE_LEARNED
  RegisterLearnedStrategies();
  // OpenBLAS (under libtorch) starts one busy-waiting thread per core; with one decision
  // thread they only take the core from it. Looked up at run time: OpenBLAS is torch's
  // dependency, not ours, and may be absent.
  using SetThreads = void (*)(int);
  if (auto set = reinterpret_cast<SetThreads>(::dlsym(RTLD_DEFAULT, "openblas_set_num_threads"))) {
    set(1);
  }
#endif
  try {
    MakeStrategy(config.hub.strategy, StrategyOptions{config.hub.policy});
  } catch (const std::invalid_argument& e) {
    std::cerr << "vorexd: --strategy: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "vorexd: --policy: " << e.what() << "\n";
    return 2;
  }
  try {
    return Serve(config);
  } catch (const StoreOpenError& e) {
    std::cerr << "vorexd: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "vorexd: " << e.what() << "\n";
    return 1;
  }
}
