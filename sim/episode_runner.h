#pragma once
// The in-process episode runner: a simulated TurtleBot3 fleet in a ground-truth world, each
// robot with its own robot-side stack, asking a DecisionService for goals. It owns simulated
// time: the clock advances with the motion, never with the wall.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "client/decision_service.h"
#include "core/grid_geometry.h"
#include "core/robot_spec.h"
#include "sim/world.h"

namespace vorex {

enum class Schedule {
  kSync,   // a step is a decision round: every robot gets a goal; the round ends when all are done
  kAsync,  // a robot asks for its next goal as soon as its current one ends (a live fleet)
};

enum class EpisodeEnd {
  kCoverage,    // coverage reached the target: success
  kStepCap,     // the step cap was reached
  kTimeCap,     // the simulated-time cap was reached
  kNoFrontier,  // the service had no goal left for any robot before the target was reached
  kStalled,     // max_stalled_rounds decision rounds in a row explored nothing new
  // The service ended it (every robot was answered no target for this reason, a remote
  // server's operator or target coverage; NoTargetReason):
  kDone,          // the service's own target coverage was reached ("done")
  kStopped,       // an operator stopped the episode ("stopped")
  kReturnedHome,  // every robot is home after a return home ("returned_home")
};
std::string_view ToString(EpisodeEnd end);
std::string_view ToString(Schedule schedule);

struct EpisodeConfig {
  int robots = 2;
  uint64_t seed = 1;             // start poses, sensor noise
  double target_coverage = 0.9;  // [0, 1]
  std::optional<int> max_steps;  // none by default; 20 is the paper's protocol
  double max_time_s = 3600.0;    // [s] simulated
  // A strategy that keeps choosing goals that reveal nothing is stopped after this many
  // rounds in a row without the explored area growing (a round: every robot asked once).
  int max_stalled_rounds = 50;
  Schedule schedule = Schedule::kSync;
  double control_period_s = 0.1;  // [s] simulated, controller and physics tick
  double scan_period_s = 0.2;     // [s], the LiDAR rate (TurtleBot3 LDS: 5 Hz)
  // A scan is integrated (and sent) only after the robot moved or turned this much since the
  // last one, or after scan_max_interval_s: Cartographer's motion filter.
  double scan_min_travel_m = 0.2;    // [m]
  double scan_min_turn_rad = 0.2;    // [rad]
  double scan_max_interval_s = 5.0;  // [s]
  RobotSpec spec;
  // Issue 14. The service is not told the start poses: each robot registers without one (an
  // odom robot) and reports its poses in its own odometry frame, which starts at
  // InitialOdomPose; goals come back in that frame (GoalReply::odom_target).
  bool unknown_start = false;
  // With unknown_start: each robot's odometry drifts: its distances are off by a factor drawn
  // from N(1, odom_drift) and its heading turns by N(0, odom_drift / 10) rad per metre driven
  // (a wheel radius and a wheel base off by that much); 0: exact odometry.
  double odom_drift = 0.0;
  // With unknown_start, for the in-process coordinator RunInProcess builds (cli/episodes.cc):
  // AlignmentParams::confirmations. `vorex fleet` uses its server's.
  int alignment_confirmations = 1;
  // ... and AlignmentParams::witness_scans (0: no witness check).
  int alignment_witnesses = 2;
  // [m] robots start within this path distance of the first (World::SampleStarts).
  double start_spread_m = World::kTeamSpread;
};

// With EpisodeConfig::unknown_start: the pose robot "index"'s odometry reads at its start (a
// random offset of up to 2 m and any rotation, from the episode's seed), and the merged map a
// service should hold: a square at the world's resolution centred on robot 0's odom start
// (robot 0, the first to register, defines "map"), twice the world's diagonal plus 2 m wide,
// so that the building fits however it lies. The service learns nothing else of the world.
Pose2 InitialOdomPose(uint64_t seed, int index);
GridGeometry UnknownStartMapGeometry(const GridGeometry& world, uint64_t seed);

// How the service aligned an odom robot (EpisodeConfig::unknown_start), against the truth.
struct AlignmentTrack {
  std::optional<double> aligned_s;  // [s] simulated, when first aligned; 0 for robot 0
  int revisions = 0;                // estimates received (DecisionService::alignment)
  // Estimates accepted further than 0.5 m or 5 degrees from the truth (wrong merges).
  int wrong = 0;
  int undone = 0;  // estimates withdrawn (aligned, then not)
  bool aligned_at_end = false;
  // [m], [rad] of the last estimate, measured where the robot was when it came: the distance
  // between the robot's position under the estimate and under the truth, and the heading error.
  double error_m = 0.0;
  double error_rad = 0.0;
};

struct RobotTrack {
  std::string name;
  std::vector<Pose2> poses;          // sampled every 0.5 s simulated
  std::vector<Point2> goals;         // in the order given
  std::vector<GoalStatus> outcomes;  // one per goal
  double path_m = 0.0;               // [m] travelled
  AlignmentTrack alignment{};        // with EpisodeConfig::unknown_start
};

struct EpisodeResult {
  std::string world;
  int robots = 0;
  uint64_t seed = 0;
  int steps = 0;          // decision rounds (the paper's T)
  double time_s = 0.0;    // [s] simulated exploration time (the paper's tau)
  double coverage = 0.0;  // [0, 1] of the explorable free area
  double overlap = 0.0;   // [0, 1] of the explored area seen by more than one robot
  double path_m = 0.0;    // [m] summed over robots
  bool success = false;   // coverage reached the target
  EpisodeEnd end = EpisodeEnd::kTimeCap;
  double wall_s = 0.0;  // [s] wall-clock time of the run
  int64_t scans = 0;    // scans integrated, all robots
  std::vector<RobotTrack> tracks;
  OccupancyGrid explored;  // the union of the robots' maps at the end
};

// Runs one episode of "world" against "service" (which must be fresh: no robots yet).
EpisodeResult RunEpisode(const World& world, const EpisodeConfig& config, DecisionService& service);

}  // namespace vorex
