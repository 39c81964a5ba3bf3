#pragma once
// The HTML report of a stored run: one self-contained file (every script, style and image
// inline, no external URL) that a browser opens from disk with no network. It shows, per
// episode, the map with each robot's trajectory, its goals numbered in order and its last
// Voronoi cell, with a time slider that replays the episode (positions, goals so far, the map
// snapshot in force); coverage and overlap over time of every episode on one plot; a table of
// the episodes; and, when the run holds several strategies, a comparison table and plot.
//
// Plots and the map are plain SVG written here; the slider is a few lines of inline script.
// Counts a test can check are in data- attributes: the plot's polylines carry data-points
// (points drawn), each robot marker data-robot, each map view data-episode.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/decision_record.h"
#include "core/goal_status.h"
#include "core/occupancy_grid.h"
#include "core/pose.h"
#include "storage/run_store.h"

namespace vorex {

// One pose of a robot's trajectory.
struct ReportPose {
  double stamp_s = 0.0;  // [s] episode time
  Pose2 pose{};          // map frame
};

// One decision (goal request answered) of a robot.
struct ReportDecision {
  int step = 0;                  // the decision round
  double stamp_s = 0.0;          // [s]
  Pose2 pose{};                  // where the robot was when decided, map frame
  std::optional<Point2> goal{};  // [m]; none: nothing left to explore
  std::vector<Point2> cell{};    // its Euclidean Voronoi cell polygon [m]; empty: none stored
  std::optional<GoalStatus> outcome{};
  // Its geodesic cell (core/decision_record.h), when its strategy used one: "cell_runs" the map
  // cells of "cell_geometry" (the decision's merged map; may be empty: no cell owned).
  CellKind cell_kind = CellKind::kNone;
  std::vector<CellRun> cell_runs{};
  GridGeometry cell_geometry{};
};

struct ReportRobot {
  int index = 0;
  std::string name{};
  std::vector<ReportPose> trajectory{};     // by stamp
  std::vector<ReportDecision> decisions{};  // in the order decided
};

// The metrics of one step.
struct ReportStep {
  int step = 0;
  double stamp_s = 0.0;                   // [s]
  double coverage = 0.0;                  // [0, 1] of the merged map, as the server sees it
  std::optional<double> true_coverage{};  // [0, 1] of the explorable area (simulator)
  std::optional<double> overlap{};        // [0, 1]; none: not stored (schema v1)
};

struct ReportEpisode {
  EpisodeId id{};
  int index = 0;  // within the run
  std::string strategy{};
  std::string world{};
  uint64_t seed = 0;
  EpisodeStatus status = EpisodeStatus::kRunning;  // the end reason
  std::optional<int> steps{};
  std::optional<double> time_s{};         // [s] simulated exploration time
  std::optional<double> coverage{};       // [0, 1] as the server sees it
  std::optional<double> true_coverage{};  // [0, 1]
  std::optional<double> overlap{};        // [0, 1] at the end
  std::optional<double> path_m{};         // [m] summed over robots
  // The first time [s] and step (T_90) at which coverage (true coverage where known) reached
  // 90 %; none when it never did (or nothing says when).
  std::optional<double> time_to_90_s{};
  std::optional<int> steps_to_90{};
  std::vector<ReportStep> metrics{};  // by step
  std::vector<MapSnapshot> maps{};    // by step; the last is the final map
  std::vector<ReportRobot> robots{};  // by index
};

struct ReportInput {
  StoredRun run{};
  std::vector<ReportEpisode> episodes{};  // by index
};

// Everything the report shows of run "run", read from "store". Throws StorageError for an
// unknown run (naming it) and for what RunStore's readers throw.
ReportInput LoadReportInput(RunStore& store, RunId run);

// The path length [m] of a trajectory (sum of the straight segments between its poses).
double PathLengthOf(const std::vector<ReportPose>& trajectory);

// The report as one HTML document (UTF-8).
std::string RenderHtmlReport(const ReportInput& input);

// Writes RenderHtmlReport("input") to "path". Throws std::runtime_error naming the file when it
// cannot be written.
void WriteHtmlReport(const ReportInput& input, const std::filesystem::path& path);

}  // namespace vorex
