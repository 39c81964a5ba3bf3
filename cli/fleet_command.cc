// `vorex fleet`: the bundled simulator as a real client of a running vorexd. Each simulated
// robot opens its own connection (TCP) or participant (DDS), registers, reports its scans and
// asks for goals; the episode runner is the one `vorex sim` uses, so with the sync schedule
// and the same seed and strategy the two print the same episode.

#include <cstdio>
#include <iostream>

#include "cli/commands.h"
#include "cli/episodes.h"
#include "client/remote_fleet.h"
#include "client/tls.h"
#include "sim/episode_runner.h"
#include "web_export/map_image.h"

namespace vorex {
namespace {

wire::EpisodeReport::End ToWire(EpisodeEnd end) {
  switch (end) {
    case EpisodeEnd::kCoverage:
      return wire::EpisodeReport::COVERAGE;
    case EpisodeEnd::kStepCap:
      return wire::EpisodeReport::STEP_CAP;
    case EpisodeEnd::kTimeCap:
      return wire::EpisodeReport::TIME_CAP;
    case EpisodeEnd::kNoFrontier:
      return wire::EpisodeReport::NO_FRONTIER;
    case EpisodeEnd::kStalled:
      return wire::EpisodeReport::STALLED;
    case EpisodeEnd::kDone:
      return wire::EpisodeReport::DONE;
    case EpisodeEnd::kStopped:
      return wire::EpisodeReport::STOPPED;
    case EpisodeEnd::kReturnedHome:
      return wire::EpisodeReport::RETURNED_HOME;
  }
  return wire::EpisodeReport::NO_FRONTIER;
}

}  // namespace

void AddTlsFlags(CLI::App& app, TlsFiles& files, const std::string& whose) {
  app.add_option("--tls-cert", files.cert,
                 "tls://: the certificate (PEM) of this client, " + whose +
                     " (vorex keys: KEYSTORE/enclaves/NAME/cert.pem)");
  app.add_option("--tls-key", files.key,
                 "tls://: its private key (PEM; KEYSTORE/enclaves/NAME/key.pem)");
  app.add_option("--tls-ca", files.ca,
                 "tls://: the fleet's CA that signed the server's certificate "
                 "(KEYSTORE/public/ca.cert.pem)");
}

void AddFleetOptions(CLI::App& app, FleetOptions& o) {
  app.add_option("--server", o.server, "vorexd to join: tcp://HOST:PORT or dds://DOMAIN")
      ->capture_default_str();
  app.add_option("--token", o.token, "The fleet token the server was started with");
  app.add_option("--dds-config", o.dds_config,
                 "Cyclone DDS configuration file for dds:// (default: CYCLONEDDS_URI, if set)");
  AddWorldFlags(app, o.world, o.seed, o.episodes);
  app.add_option("--timeout", o.timeout_s, "Seconds to wait for any answer from the server")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--reconnect", o.reconnect_s,
                 "When a robot's link fails (the server died or the network dropped), reconnect "
                 "every robot for up to this many seconds and go on: a restarted vorexd resumes "
                 "the episode (vorexd --resume-grace). 0: end with the error (default)")
      ->check(CLI::Range(0.0, 86400.0))
      ->capture_default_str();
  app.add_flag("--json", o.json, "Print one JSON object per episode, one per line");
  app.add_option("--name-prefix", o.name_prefix,
                 "Prefix of the robots' names (PREFIXrobot0, ...), for several fleet processes "
                 "in one episode");
  app.add_option("--fleet-size", o.fleet_size,
                 "Robots of the whole fleet, this process's and others' (Hello.fleet_size: the "
                 "first round waits for them); default --robots")
      ->check(CLI::Range(0, 1024));
  app.add_option("--dds-enclave", o.dds_enclave,
                 "dds://: DDS Security with each robot's enclave of a vorex keys keystore "
                 "(KEYSTORE/enclaves/{robot}: \"{robot}\" is replaced by its name)");
  AddTlsFlags(app, o.tls, "each robot's; \"{robot}\" in the path is replaced by its name");
  app.add_option("--png", o.png,
                 "Draw the last episode's explored map, trajectories and goals to this PNG");
  AddEpisodeFlags(app, o.episode);
}

int RunFleet(const FleetOptions& o) {
  const World world = LoadWorldOrUsageError(o.world);
  if (o.server.rfind("tcp://", 0) != 0 && o.server.rfind("tls://", 0) != 0 &&
      o.server.rfind("dds://", 0) != 0) {
    throw UsageError("--server: \"" + o.server +
                     "\": expected tcp://HOST:PORT, tls://HOST:PORT or dds://DOMAIN");
  }
  if (o.server.rfind("tls://", 0) == 0) {
    try {
      o.tls.CheckComplete("--tls");
    } catch (const TlsError& e) {
      throw UsageError(e.what());
    }
  }
  if (!o.dds_enclave.empty() && o.episode.robots > 1) {
    throw UsageError(
        "--dds-enclave: one robot per process with DDS Security (Cyclone DDS 0.10 gives every "
        "secure participant of a domain in one process the permissions of the first): run one "
        "`vorex fleet --robots 1 --name-prefix P --fleet-size N` per robot");
  }
  for (int k = 0; k < o.episodes; ++k) {
    const EpisodeConfig config = MakeEpisodeConfig(o.episode, o.seed + k);
    RemoteFleetOptions fo;
    fo.url = o.server;
    fo.fleet_token = o.token;
    fo.link.dds_config = o.dds_config;
    fo.link.tls = o.tls;
    fo.link.dds_enclave = o.dds_enclave;
    fo.fleet_size = static_cast<uint32_t>(o.fleet_size > 0 ? o.fleet_size : config.robots);
    fo.name_prefix = o.name_prefix;
    fo.map_hint = config.unknown_start ? UnknownStartMapGeometry(world.geometry(), config.seed)
                                       : world.geometry();
    fo.episode_seed = config.seed;
    fo.timeout = std::chrono::milliseconds(static_cast<int64_t>(o.timeout_s * 1000.0));
    fo.reconnect_timeout = std::chrono::milliseconds(static_cast<int64_t>(o.reconnect_s * 1000.0));
    fo.log = [](const std::string& line) { std::cerr << line << "\n"; };
    RemoteFleet fleet(fo);
    EpisodeResult r;
    try {
      r = RunEpisode(world, config, fleet);
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string("--server: ") + e.what());
    }
    wire::EpisodeReport report;
    report.set_end(ToWire(r.end));
    report.set_steps(static_cast<uint32_t>(r.steps));
    report.set_time_s(r.time_s);
    report.set_true_coverage(r.coverage);
    report.set_overlap(r.overlap);
    report.set_path_m(r.path_m);
    // The protocol has no answer to Bye: the server stores the episode's end when it handles
    // the last robot's Bye, after this process may have printed. So the summary names the
    // server's run and episode (from the Welcome) without claiming they are stored yet.
    fleet.Finish(report);
    if (o.json) {
      nlohmann::json j = EpisodeJson(r, fleet.strategy(), config);
      j["server"] = {{"url", o.server},
                     {"run", fleet.run_id()},
                     {"episode", fleet.episode_id()},
                     {"reconnects", fleet.reconnects()}};
      std::cout << j.dump() << std::endl;
    } else {
      std::printf(
          "%s | %s over %s | %d robots | seed %llu | %s\n"
          "  steps %d  time %.1f s (simulated)  coverage %.1f%%  overlap %.1f%%  path %.1f m\n"
          "  ended: %s  wall %.3f s  (%.0fx real time)\n"
          "  server: run %llu episode %llu (the server stores the episode's end once it has "
          "handled the robots' Bye)\n",
          r.world.c_str(), fleet.strategy().c_str(), o.server.c_str(), r.robots,
          static_cast<unsigned long long>(r.seed), r.success ? "SUCCESS" : "not reached", r.steps,
          r.time_s, 100.0 * r.coverage, 100.0 * r.overlap, r.path_m,
          std::string(ToString(r.end)).c_str(), r.wall_s, r.wall_s > 0 ? r.time_s / r.wall_s : 0.0,
          static_cast<unsigned long long>(fleet.run_id()),
          static_cast<unsigned long long>(fleet.episode_id()));
      if (config.unknown_start) std::fputs(AlignmentSummary(r).c_str(), stdout);
    }
    if (!o.png.empty() && k + 1 == o.episodes) WriteEpisodePng(world, r, o.png);
  }
  return 0;
}

}  // namespace vorex
