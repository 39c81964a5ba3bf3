#include <sstream>
#include <string>

#include "cli/commands.h"

namespace vorex {

std::vector<std::string> SplitCommaList(const std::string& list) {
  std::vector<std::string> items;
  std::stringstream in(list);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (!item.empty()) items.push_back(item);
  }
  return items;
}

void AddWorldFlags(CLI::App& app, std::string& world, uint64_t& seed, int& episodes) {
  app.add_option("--world", world, "corridor, hall, office, random:SEED, or a ROS map YAML file")
      ->capture_default_str();
  app.add_option("--seed", seed, "Seed of the first episode; episode k uses seed + k")
      ->capture_default_str();
  app.add_option("--episodes", episodes, "Episodes to run, one after the other")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
}

void AddEpisodeFlags(CLI::App& app, EpisodeFlags& flags) {
  app.add_option("--robots", flags.robots, "Number of robots")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  app.add_option("--max-steps", flags.max_steps,
                 "Step cap: decision rounds per episode (none by default; 20 is the paper's)")
      ->check(CLI::PositiveNumber);
  app.add_option("--max-time", flags.max_time_s, "Simulated-time cap per episode [s]")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--target-coverage", flags.target_coverage,
                 "Coverage at which an episode succeeds and ends, in (0, 1]")
      ->check(CLI::Range(0.01, 1.0))
      ->capture_default_str();
  app.add_option("--schedule", flags.schedule,
                 "sync: a step is a round in which every robot gets a goal; async: a robot gets "
                 "its next goal as soon as it finishes")
      ->check(CLI::IsMember({"sync", "async"}))
      ->capture_default_str();
  app.add_option("--lidar-noise", flags.noise_m, "LiDAR range noise, Gaussian stddev [m]")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  app.add_flag("--unknown-start", flags.unknown_start,
               "Hide the start poses from the server: each robot says Hello without one and "
               "reports its poses in its own odometry frame (a random offset and rotation); the "
               "server aligns the robots by map registration (README, \"Robots whose start "
               "poses nobody knows\")");
  app.add_option("--odom-drift", flags.odom_drift,
                 "With --unknown-start: odometry error, the standard deviation of the distance "
                 "factor (0.01: 1 %); the heading drifts a tenth of it in rad per metre")
      ->check(CLI::Range(0.0, 0.2))
      ->capture_default_str();
  app.add_option("--confirmations", flags.alignment_confirmations,
                 "With --unknown-start: registrations after the first that must find the same "
                 "match before the server takes it (more: fewer wrong merges, later alignment). "
                 "vorex sim and eval only: vorex fleet's server has vorexd "
                 "--alignment-confirmations")
      ->check(CLI::Range(1, 20))
      ->capture_default_str();
  app.add_option("--witnesses", flags.alignment_witnesses,
                 "With --unknown-start: scans of other robots that must have seen through where "
                 "a robot would stand before its match is refused or its estimate undone (the "
                 "robots see each other on their LiDAR); 0: no such check. vorex sim and eval "
                 "only: vorex fleet's server has vorexd --alignment-witnesses")
      ->check(CLI::Range(0, 100))
      ->capture_default_str();
  app.add_option("--start-spread", flags.start_spread_m,
                 "Robots start within this path distance of the first [m]")
      ->check(CLI::Range(1.0, 100.0))
      ->capture_default_str();
}

void AddRecordFlags(CLI::App& app, RecordFlags& flags) {
  app.add_option("--pose-interval", flags.pose_interval_s,
                 "With --db: record a robot's pose at most once per this many seconds of its "
                 "observations' stamps [s]; 0: every observation")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  app.add_flag("--record-scans", flags.record_scans,
               "With --db: record the LiDAR scan of every recorded pose too (for `vorex export "
               "--mcap`; about 160 kB per simulated robot-minute, see the README)");
  app.add_option("--snapshot-every", flags.snapshot_every,
                 "With --db: store the merged map every this many decision rounds (unchanged "
                 "maps are not stored again); 0: only the final map")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
}

}  // namespace vorex
