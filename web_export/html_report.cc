#include "web_export/html_report.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <stdexcept>

#include "core/voronoi.h"
#include "web_export/map_image.h"

namespace vorex {
namespace {

// ---- Reading the store.

// The trajectory of "robot" in "episode": its stored pose stream (RunStore::ListPoses, schema 3),
// in stamp order. An episode stored before the pose stream (schema 1 and 2) has none; then the
// poses the robot was decided from, in the order decided (one per goal request). An odom
// robot's poses are in its own odom frame: each is placed in map by the server's latest
// estimate at its stamp ("alignments", by stamp), and left out while there was none.
std::vector<ReportPose> TrajectoryOf(const std::vector<StoredPose>& poses, const StoredRobot& robot,
                                     const std::vector<ReportDecision>& decisions,
                                     const std::vector<StoredAlignment>& alignments) {
  std::vector<ReportPose> trajectory;
  const bool odom = robot.frame == GoalFrame::kOdom;
  size_t next = 0;  // the first of "alignments" after the current pose's stamp
  std::optional<Pose2> map_from_odom;
  for (const StoredPose& p : poses) {
    if (p.robot != robot.id) continue;
    if (!odom) {
      trajectory.push_back({p.stamp_s, p.pose});
      continue;
    }
    for (; next < alignments.size() && alignments[next].alignment.stamp_s <= p.stamp_s; ++next) {
      if (alignments[next].robot_index != robot.index) continue;
      const OdomAlignment& a = alignments[next].alignment;
      map_from_odom = a.aligned ? std::optional(a.map_from_odom) : std::nullopt;
    }
    if (map_from_odom) trajectory.push_back({p.stamp_s, Compose(*map_from_odom, p.pose)});
  }
  if (!trajectory.empty() || odom) return trajectory;
  trajectory.reserve(decisions.size());
  for (const ReportDecision& d : decisions) trajectory.push_back({d.stamp_s, d.pose});
  return trajectory;
}

// The strategy that ran "episode" of "run": the episode's own (schema 3, several per run with
// `vorex eval --db`), which RunStore fills with the run's for older episodes.
std::string StrategyOf(const StoredRun& run, const StoredEpisode& episode) {
  return episode.strategy.empty() ? run.strategy : episode.strategy;
}

// Every map snapshot of "episode", by step.
std::vector<MapSnapshot> MapsOf(RunStore& store, EpisodeId episode) {
  std::vector<MapSnapshot> maps;
  for (int step : store.ListMapSnapshotSteps(episode)) {
    if (std::optional<MapSnapshot> snapshot = store.LoadMapSnapshot(episode, step)) {
      maps.push_back(std::move(*snapshot));
    }
  }
  return maps;
}

// The run's target coverage [0, 1] from its configuration; 0.9 (the default) when not said.
double TargetCoverageOf(const StoredRun& run) {
  const nlohmann::json config = nlohmann::json::parse(run.config_json, nullptr, false);
  if (config.is_object() && config.contains("target_coverage") &&
      config["target_coverage"].is_number()) {
    return config["target_coverage"].get<double>();
  }
  return 0.9;
}

// Time and step at which the episode reached 90 %: from the true coverage of its step metrics
// where stored, else (the server's own coverage counts every cell of the map, not the
// explorable area, so it is not used) the episode's end when it succeeded at a 90 % target.
void FillTimeTo90(ReportEpisode& e, double target_coverage) {
  for (const ReportStep& m : e.metrics) {
    if (m.true_coverage && *m.true_coverage >= 0.9) {
      e.time_to_90_s = m.stamp_s;
      e.steps_to_90 = m.step;
      return;
    }
  }
  const bool has_true = std::any_of(e.metrics.begin(), e.metrics.end(),
                                    [](const ReportStep& m) { return m.true_coverage; });
  if (!has_true && e.status == EpisodeStatus::kSuccess && std::abs(target_coverage - 0.9) < 1e-9) {
    e.time_to_90_s = e.time_s;
    e.steps_to_90 = e.steps;
  }
}

}  // namespace

double PathLengthOf(const std::vector<ReportPose>& trajectory) {
  double length = 0.0;
  for (size_t i = 1; i < trajectory.size(); ++i) {
    length += std::hypot(trajectory[i].pose.x - trajectory[i - 1].pose.x,
                         trajectory[i].pose.y - trajectory[i - 1].pose.y);
  }
  return length;
}

ReportInput LoadReportInput(RunStore& store, RunId run) {
  std::optional<RunDetails> details = store.GetRun(run);
  if (!details) throw StorageError("run " + std::to_string(run.value) + " is not in the database");
  ReportInput input;
  input.run = details->run;
  const double target = TargetCoverageOf(input.run);
  for (const StoredEpisode& stored : details->episodes) {
    ReportEpisode e;
    e.id = stored.id;
    e.index = stored.index;
    e.strategy = StrategyOf(input.run, stored);
    e.world = stored.world.empty() ? input.run.world : stored.world;
    e.seed = stored.seed;
    e.status = stored.status;
    e.steps = stored.steps;
    e.time_s = stored.time_s;
    e.coverage = stored.coverage;
    e.true_coverage = stored.true_coverage;
    e.overlap = stored.overlap;
    e.path_m = stored.path_m;
    for (const StepMetrics& m : store.ListStepMetrics(stored.id)) {
      e.metrics.push_back({m.step, m.stamp_s, m.coverage, m.true_coverage, std::nullopt});
    }
    e.maps = MapsOf(store, stored.id);
    const std::vector<StoredDecision> decisions = store.ListDecisions(stored.id);
    const std::vector<StoredPose> poses = store.ListPoses(stored.id);
    const std::vector<StoredAlignment> alignments = store.ListAlignments(stored.id);
    for (const StoredRobot& robot : store.ListRobots(stored.id)) {
      ReportRobot r;
      r.index = robot.index;
      r.name = robot.name;
      for (const StoredDecision& d : decisions) {
        // An unaligned odom robot's decisions are in its own odom frame: not on this map.
        if (d.robot_index != robot.index || d.frame != GoalFrame::kMap) continue;
        r.decisions.push_back({d.step, d.stamp_s, d.pose, d.target, d.cell, d.outcome, d.cell_kind,
                               d.cell_runs, d.cell_geometry});
      }
      r.trajectory = TrajectoryOf(poses, robot, r.decisions, alignments);
      e.robots.push_back(std::move(r));
    }
    FillTimeTo90(e, target);
    input.episodes.push_back(std::move(e));
  }
  return input;
}

namespace {

// ---- Writing HTML.

// Robot colours, as the PNG's (map_image.cc) in RGB.
constexpr std::array<const char*, 8> kRobotColours = {"#dc2828", "#1e78c8", "#28a028", "#ff8c00",
                                                      "#a032b4", "#00a0a0", "#8c641e", "#787878"};
// Episode colours of the plots (Tableau 10).
constexpr std::array<const char*, 10> kSeriesColours = {"#4e79a7", "#f28e2b", "#e15759", "#76b7b2",
                                                        "#59a14f", "#edc948", "#b07aa1", "#ff9da7",
                                                        "#9c755f", "#bab0ac"};

// Drawing limits that keep the file small for long episodes (see the README).
constexpr size_t kMaxTrajectoryPoints = 1500;  // per robot, drawn and replayed
constexpr size_t kMaxSeriesPoints = 1500;      // per plotted series
constexpr size_t kMaxSnapshots = 60;           // map snapshots per replayed episode
constexpr size_t kMaxReplays = 24;             // episodes with a replay view

const char* RobotColour(size_t r) { return kRobotColours[r % kRobotColours.size()]; }
const char* SeriesColour(size_t e) { return kSeriesColours[e % kSeriesColours.size()]; }

std::string Escape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string Num(double v, int decimals = 2) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, v);
  return buffer;
}

std::string Base64(const std::vector<uint8_t>& bytes) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (size_t i = 0; i < bytes.size(); i += 3) {
    const uint32_t b0 = bytes[i];
    const uint32_t b1 = i + 1 < bytes.size() ? bytes[i + 1] : 0;
    const uint32_t b2 = i + 2 < bytes.size() ? bytes[i + 2] : 0;
    const uint32_t triple = (b0 << 16) | (b1 << 8) | b2;
    out += kAlphabet[(triple >> 18) & 63];
    out += kAlphabet[(triple >> 12) & 63];
    out += i + 1 < bytes.size() ? kAlphabet[(triple >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? kAlphabet[triple & 63] : '=';
  }
  return out;
}

// "grid" as a grey PNG data: URI, one pixel per cell, north up: unknown mid grey, free white,
// occupied black, in-between probabilities in between.
std::string MapDataUri(const OccupancyGrid& grid) {
  const GridGeometry& g = grid.geometry();
  cv::Mat img(std::max(1, g.height()), std::max(1, g.width()), CV_8UC1, cv::Scalar(160));
  for (int y = 0; y < g.height(); ++y) {
    for (int x = 0; x < g.width(); ++x) {
      const int8_t v = grid.At(Cell{x, y});
      img.at<uint8_t>(g.height() - 1 - y, x) =
          v < 0 ? 160 : static_cast<uint8_t>(255 - std::min<int>(100, v) * 255 / 100);
    }
  }
  std::vector<uint8_t> png;
  cv::imencode(".png", img, png);
  return "data:image/png;base64," + Base64(png);
}

std::string_view EndReason(EpisodeStatus status) {
  switch (status) {
    case EpisodeStatus::kSuccess:
      return "target coverage reached";
    case EpisodeStatus::kStepCap:
      return "step cap";
    case EpisodeStatus::kTimeCap:
      return "time cap";
    case EpisodeStatus::kNoFrontier:
      return "no frontier left";
    case EpisodeStatus::kInterrupted:
      return "interrupted";
    case EpisodeStatus::kStalled:
      return "stalled";
    case EpisodeStatus::kStopped:
      return "stopped by an operator";
    case EpisodeStatus::kReturnedHome:
      return "returned home (an operator's return home)";
    case EpisodeStatus::kRunning:
      return "running";
  }
  return "?";
}

template <typename T>
std::string OrDash(const std::optional<T>& v, int decimals = 1, double scale = 1.0) {
  if (!v) return "&ndash;";
  return Num(static_cast<double>(*v) * scale, decimals);
}

// Indices of at most "limit" of "n" items, evenly spread, always the first and the last.
std::vector<size_t> Spread(size_t n, size_t limit) {
  std::vector<size_t> kept;
  if (n <= limit) {
    for (size_t i = 0; i < n; ++i) kept.push_back(i);
    return kept;
  }
  for (size_t k = 0; k < limit; ++k) kept.push_back(k * (n - 1) / (limit - 1));
  kept.erase(std::unique(kept.begin(), kept.end()), kept.end());
  return kept;
}

// The trajectory thinned for drawing: a pose is kept when it is at least "tolerance" [m] from
// the last kept one, with "tolerance" the map resolution, grown until at most
// kMaxTrajectoryPoints remain; the first and the last pose are always kept.
std::vector<ReportPose> Decimate(const std::vector<ReportPose>& poses, double resolution) {
  if (poses.size() <= 2) return poses;
  double tolerance = resolution;
  for (;;) {
    std::vector<ReportPose> kept{poses.front()};
    for (size_t i = 1; i + 1 < poses.size(); ++i) {
      if (std::hypot(poses[i].pose.x - kept.back().pose.x, poses[i].pose.y - kept.back().pose.y) >=
          tolerance) {
        kept.push_back(poses[i]);
      }
    }
    kept.push_back(poses.back());
    if (kept.size() <= kMaxTrajectoryPoints) return kept;
    tolerance *= 1.5;
  }
}

// Map coordinates: the SVG's user unit is one cell, y down from the map's top edge.
struct MapFrame {
  GridGeometry geometry;
  double x(Point2 p) const { return geometry.GridPointOf(p).x; }
  double y(Point2 p) const { return geometry.height() - geometry.GridPointOf(p).y; }
  std::string Xy(Point2 p) const { return Num(x(p)) + "," + Num(y(p)); }
};

// The SVG path data of "d"'s geodesic cell in "frame": one closed rectangle per row run of map
// cells (of "d.cell_geometry", placed by their world corners); empty for no cells.
std::string GeodesicCellPath(const MapFrame& frame, const ReportDecision& d) {
  std::string path;
  for (const CellRun& run : d.cell_runs) {
    const Point2 lo = d.cell_geometry.CornerOf(Cell{run.x_begin, run.y});
    const Point2 hi = d.cell_geometry.CornerOf(Cell{run.x_end, run.y + 1});
    path += "M" + Num(frame.x(lo)) + "," + Num(frame.y(hi)) + "H" + Num(frame.x(hi)) + "V" +
            Num(frame.y(lo)) + "H" + Num(frame.x(lo)) + "Z";
  }
  return path;
}

struct Stats {
  int n = 0;
  double mean = 0.0;
  double sd = 0.0;
};
Stats StatsOf(const std::vector<double>& v) {
  Stats s;
  s.n = static_cast<int>(v.size());
  if (v.empty()) return s;
  for (double x : v) s.mean += x;
  s.mean /= s.n;
  if (s.n > 1) {
    double ss = 0.0;
    for (double x : v) ss += (x - s.mean) * (x - s.mean);
    s.sd = std::sqrt(ss / (s.n - 1));
  }
  return s;
}
std::string StatsCell(const std::vector<double>& v, int decimals, double scale = 1.0) {
  if (v.empty()) return "&ndash;";
  const Stats s = StatsOf(v);
  return Num(s.mean * scale, decimals) + " &plusmn; " + Num(s.sd * scale, decimals);
}

// The stamp [s] from which the map stored at "step" was in force.
double StampOfStep(const ReportEpisode& e, int step) {
  for (const ReportStep& m : e.metrics) {
    if (m.step == step) return m.stamp_s;
  }
  std::optional<double> stamp;
  for (const ReportRobot& r : e.robots) {
    for (const ReportDecision& d : r.decisions) {
      if (d.step == step) stamp = std::max(stamp.value_or(d.stamp_s), d.stamp_s);
    }
  }
  if (stamp) return *stamp;
  if (e.steps && step >= *e.steps && e.time_s) return *e.time_s;
  return 0.0;
}

double EndStampOf(const ReportEpisode& e) {
  double end = e.time_s.value_or(0.0);
  for (const ReportRobot& r : e.robots) {
    if (!r.trajectory.empty()) end = std::max(end, r.trajectory.back().stamp_s);
    if (!r.decisions.empty()) end = std::max(end, r.decisions.back().stamp_s);
  }
  for (const ReportStep& m : e.metrics) end = std::max(end, m.stamp_s);
  return end;
}

void RenderEpisodeTable(std::ostringstream& out, const ReportInput& input) {
  out << "<h2>Episodes</h2>\n<table class=\"episodes\" data-rows=\"" << input.episodes.size()
      << "\">\n<tr><th>episode</th><th>strategy</th><th>seed</th><th>steps</th><th>time "
         "[s]</th><th>time to 90&nbsp;% [s]</th><th>T<sub>90</sub></th><th>coverage "
         "[%]</th><th>overlap [%]</th><th>path per robot [m]</th><th>path [m]</th><th>end "
         "reason</th></tr>\n";
  for (size_t i = 0; i < input.episodes.size(); ++i) {
    const ReportEpisode& e = input.episodes[i];
    std::string paths;
    for (size_t r = 0; r < e.robots.size(); ++r) {
      if (r > 0) paths += ", ";
      paths += "<span style=\"color:" + std::string(RobotColour(r)) + "\">" +
               Escape(e.robots[r].name) + "</span> " + Num(PathLengthOf(e.robots[r].trajectory), 1);
    }
    const std::optional<double> coverage = e.true_coverage ? e.true_coverage : e.coverage;
    out << "<tr><td><span class=\"swatch\" style=\"background:" << SeriesColour(i) << "\"></span>"
        << e.index << "</td><td>" << Escape(e.strategy) << "</td><td>" << e.seed << "</td><td>"
        << OrDash(e.steps, 0) << "</td><td>" << OrDash(e.time_s) << "</td><td>"
        << OrDash(e.time_to_90_s) << "</td><td>" << OrDash(e.steps_to_90, 0) << "</td><td>"
        << OrDash(coverage, 1, 100.0) << "</td><td>" << OrDash(e.overlap, 1, 100.0) << "</td><td>"
        << paths << "</td><td>" << OrDash(e.path_m) << "</td><td>" << EndReason(e.status)
        << "</td></tr>\n";
  }
  out << "</table>\n<p class=\"note\">Coverage is the share of the explorable area where the "
         "simulator reports it, else the share of the map's cells known. Time to 90&nbsp;% and "
         "T<sub>90</sub> (its step) come from the step metrics' true coverage, or are the "
         "episode's end when it reached a 90&nbsp;% target. Path per robot is measured along "
         "the stored poses.</p>\n";
}

// The SVG axes of a plot "w" x "h" px with margins; x in [0, x_max], y in [0, 1] as percent.
struct PlotFrame {
  double w = 760, h = 320, left = 50, right = 20, top = 15, bottom = 40;
  double x_max = 1.0;
  double X(double x) const { return left + (w - left - right) * (x_max > 0 ? x / x_max : 0.0); }
  double Y(double y) const { return top + (h - top - bottom) * (1.0 - y); }
};

// A "nice" axis end at or above "v".
double NiceCeil(double v) {
  if (v <= 0) return 1.0;
  const double p = std::pow(10.0, std::floor(std::log10(v)));
  for (double m : {1.0, 2.0, 2.5, 5.0, 10.0}) {
    if (m * p >= v) return m * p;
  }
  return 10.0 * p;
}

void RenderAxes(std::ostringstream& out, const PlotFrame& f, const std::string& x_label,
                const std::string& y_label) {
  out << "<g class=\"axes\" font-size=\"11\" fill=\"#333\">";
  for (int k = 0; k <= 5; ++k) {
    const double y = k / 5.0;
    out << "<line x1=\"" << Num(f.left) << "\" x2=\"" << Num(f.w - f.right) << "\" y1=\""
        << Num(f.Y(y)) << "\" y2=\"" << Num(f.Y(y)) << "\" stroke=\"#ddd\"/>"
        << "<text x=\"" << Num(f.left - 6) << "\" y=\"" << Num(f.Y(y) + 4)
        << "\" text-anchor=\"end\">" << k * 20 << "</text>";
  }
  for (int k = 0; k <= 5; ++k) {
    const double x = f.x_max * k / 5.0;
    out << "<text x=\"" << Num(f.X(x)) << "\" y=\"" << Num(f.h - f.bottom + 16)
        << "\" text-anchor=\"middle\">" << Num(x, x < 10 ? 1 : 0) << "</text>";
  }
  out << "<line x1=\"" << Num(f.left) << "\" x2=\"" << Num(f.w - f.right) << "\" y1=\""
      << Num(f.Y(0)) << "\" y2=\"" << Num(f.Y(0)) << "\" stroke=\"#333\"/>"
      << "<line x1=\"" << Num(f.left) << "\" x2=\"" << Num(f.left) << "\" y1=\"" << Num(f.Y(0))
      << "\" y2=\"" << Num(f.Y(1)) << "\" stroke=\"#333\"/>"
      << "<text x=\"" << Num((f.left + f.w - f.right) / 2) << "\" y=\"" << Num(f.h - 6)
      << "\" text-anchor=\"middle\">" << x_label << "</text>"
      << "<text transform=\"translate(12," << Num((f.top + f.h - f.bottom) / 2)
      << ") rotate(-90)\" text-anchor=\"middle\">" << y_label << "</text></g>\n";
}

void RenderCoveragePlot(std::ostringstream& out, const ReportInput& input) {
  PlotFrame f;
  double x_max = 0.0;
  for (const ReportEpisode& e : input.episodes) x_max = std::max(x_max, EndStampOf(e));
  f.x_max = NiceCeil(x_max);
  out << "<h2>Coverage and overlap over time</h2>\n<svg class=\"plot\" id=\"coverage-plot\" "
         "viewBox=\"0 0 "
      << f.w << " " << f.h << "\" data-series=\"" << input.episodes.size() << "\">\n";
  RenderAxes(out, f, "time [s]", "coverage, overlap [%]");
  for (size_t i = 0; i < input.episodes.size(); ++i) {
    const ReportEpisode& e = input.episodes[i];
    const char* colour = SeriesColour(i);
    const bool has_true = std::any_of(e.metrics.begin(), e.metrics.end(),
                                      [](const ReportStep& m) { return m.true_coverage; });
    const std::vector<size_t> kept = Spread(e.metrics.size(), kMaxSeriesPoints);
    std::string points;
    for (size_t k : kept) {
      const ReportStep& m = e.metrics[k];
      const double c = has_true ? m.true_coverage.value_or(0.0) : m.coverage;
      points += Num(f.X(m.stamp_s)) + "," + Num(f.Y(c)) + " ";
    }
    out << "<polyline class=\"coverage\" data-episode=\"" << e.index << "\" data-rows=\""
        << e.metrics.size() << "\" data-points=\"" << kept.size() << "\" points=\"" << points
        << "\" fill=\"none\" stroke=\"" << colour << "\" stroke-width=\"2\"/>\n";
    // The episode's end: its final coverage (the series' measure: the server's own when its
    // steps carry no true coverage), and its final overlap (the only overlap value of an
    // episode whose steps carry none).
    const bool true_measure = e.metrics.empty() ? e.true_coverage.has_value() : has_true;
    const std::optional<double> coverage = true_measure ? e.true_coverage : e.coverage;
    const double end = e.time_s.value_or(EndStampOf(e));
    if (coverage) {
      out << "<circle class=\"coverage-end\" data-episode=\"" << e.index << "\" cx=\""
          << Num(f.X(end)) << "\" cy=\"" << Num(f.Y(*coverage)) << "\" r=\"4\" fill=\"" << colour
          << "\"/>\n";
    }
    std::string overlap_points;
    size_t overlap_count = 0;
    for (size_t k : kept) {
      const ReportStep& m = e.metrics[k];
      if (!m.overlap) continue;
      overlap_points += Num(f.X(m.stamp_s)) + "," + Num(f.Y(*m.overlap)) + " ";
      ++overlap_count;
    }
    out << "<polyline class=\"overlap\" data-episode=\"" << e.index << "\" data-points=\""
        << overlap_count << "\" points=\"" << overlap_points << "\" fill=\"none\" stroke=\""
        << colour << "\" stroke-width=\"1.5\" stroke-dasharray=\"5 3\"/>\n";
    if (e.overlap) {
      const double x = f.X(end), y = f.Y(*e.overlap);
      out << "<rect class=\"overlap-end\" data-episode=\"" << e.index << "\" x=\"" << Num(x - 4)
          << "\" y=\"" << Num(y - 4) << "\" width=\"8\" height=\"8\" fill=\"none\" stroke=\""
          << colour << "\" stroke-width=\"2\"/>\n";
    }
  }
  out << "</svg>\n<p class=\"legend\">";
  for (size_t i = 0; i < input.episodes.size(); ++i) {
    out << "<span class=\"swatch\" style=\"background:" << SeriesColour(i) << "\"></span>episode "
        << input.episodes[i].index << " (" << Escape(input.episodes[i].strategy) << ") &nbsp; ";
  }
  out << "<br>solid line: coverage at each stored step (the true coverage where the simulator "
         "reported it, else the share of the map's cells known); dot: final coverage, same "
         "measure; dashed line: overlap at each step (where stored); square: final "
         "overlap.</p>\n";
}

void RenderComparison(std::ostringstream& out, const ReportInput& input) {
  std::vector<std::string> strategies;
  for (const ReportEpisode& e : input.episodes) {
    if (std::find(strategies.begin(), strategies.end(), e.strategy) == strategies.end()) {
      strategies.push_back(e.strategy);
    }
  }
  if (strategies.size() < 2) return;
  struct Column {
    std::vector<double> steps, time, t90, steps90, overlap, path;
    int success = 0, episodes = 0;
  };
  std::map<std::string, Column> columns;
  for (const ReportEpisode& e : input.episodes) {
    Column& c = columns[e.strategy];
    ++c.episodes;
    if (e.status == EpisodeStatus::kSuccess) ++c.success;
    if (e.steps) c.steps.push_back(*e.steps);
    if (e.time_s) c.time.push_back(*e.time_s);
    if (e.time_to_90_s) c.t90.push_back(*e.time_to_90_s);
    if (e.steps_to_90) c.steps90.push_back(*e.steps_to_90);
    if (e.overlap) c.overlap.push_back(*e.overlap);
    if (e.path_m) c.path.push_back(*e.path_m);
  }
  out << "<h2>Strategies compared</h2>\n<table class=\"comparison\" data-rows=\""
      << strategies.size()
      << "\">\n<tr><th>strategy</th><th>episodes</th><th>success [%]</th><th>steps</th><th>time "
         "[s]</th><th>time to 90&nbsp;% [s]</th><th>T<sub>90</sub></th><th>overlap "
         "[%]</th><th>path [m]</th></tr>\n";
  for (const std::string& s : strategies) {
    const Column& c = columns[s];
    out << "<tr><td>" << Escape(s) << "</td><td>" << c.episodes << "</td><td>"
        << Num(100.0 * c.success / std::max(1, c.episodes), 0) << "</td><td>"
        << StatsCell(c.steps, 1) << "</td><td>" << StatsCell(c.time, 1) << "</td><td>"
        << StatsCell(c.t90, 1) << "</td><td>" << StatsCell(c.steps90, 1) << "</td><td>"
        << StatsCell(c.overlap, 1, 100.0) << "</td><td>" << StatsCell(c.path, 1) << "</td></tr>\n";
  }
  out << "</table>\n<p class=\"note\">mean &plusmn; standard deviation over the episodes of each "
         "strategy.</p>\n";
  // Bars: mean exploration time per strategy with +- one standard deviation.
  const double w = 760, h = 60 + 34.0 * static_cast<double>(strategies.size()), left = 110;
  double x_max = 0.0;
  for (const std::string& s : strategies) {
    const Stats t = StatsOf(columns[s].time);
    x_max = std::max(x_max, t.mean + t.sd);
  }
  x_max = NiceCeil(x_max);
  auto X = [&](double v) { return left + (w - left - 30) * (x_max > 0 ? v / x_max : 0.0); };
  out << "<svg class=\"plot\" id=\"comparison-plot\" viewBox=\"0 0 " << w << " " << Num(h)
      << "\" data-bars=\"" << strategies.size() << "\" font-size=\"11\">\n";
  for (size_t k = 0; k < strategies.size(); ++k) {
    const Stats t = StatsOf(columns[strategies[k]].time);
    const double y = 15 + 34.0 * static_cast<double>(k);
    out << "<text x=\"" << Num(left - 8) << "\" y=\"" << Num(y + 16) << "\" text-anchor=\"end\">"
        << Escape(strategies[k]) << "</text><rect class=\"bar\" x=\"" << Num(left) << "\" y=\""
        << Num(y) << "\" width=\"" << Num(X(t.mean) - left) << "\" height=\"22\" fill=\""
        << SeriesColour(k) << "\"/><line x1=\"" << Num(X(t.mean - t.sd)) << "\" x2=\""
        << Num(X(t.mean + t.sd)) << "\" y1=\"" << Num(y + 11) << "\" y2=\"" << Num(y + 11)
        << "\" stroke=\"#222\"/><text x=\"" << Num(X(t.mean + t.sd) + 6) << "\" y=\"" << Num(y + 15)
        << "\">" << Num(t.mean, 1) << " s</text>\n";
  }
  const double axis_y = 15 + 34.0 * static_cast<double>(strategies.size());
  for (int k = 0; k <= 5; ++k) {
    const double v = x_max * k / 5.0;
    out << "<text x=\"" << Num(X(v)) << "\" y=\"" << Num(axis_y + 14)
        << "\" text-anchor=\"middle\">" << Num(v, 0) << "</text>";
  }
  out << "<text x=\"" << Num((left + w) / 2) << "\" y=\"" << Num(axis_y + 32)
      << "\" text-anchor=\"middle\">mean exploration time [s] (&plusmn; 1 sd)</text></svg>\n";
}

// One episode's map and its replay: the map snapshots (the one in force shown), each robot's
// whole trajectory faint and its trail so far, its start, its goals numbered in order (a goal
// appears once decided), its Voronoi cell of the last decision so far, and its position.
// Elements that appear over time carry data-t [s]; the script shows them by the slider.
void RenderReplay(std::ostringstream& out, const ReportEpisode& e, bool shown) {
  if (e.maps.empty()) {
    out << "<div class=\"replay\" data-episode=\"" << e.index << "\"" << (shown ? "" : " hidden")
        << "><p>No map was stored for this episode.</p></div>\n";
    return;
  }
  const MapFrame frame{e.maps.back().grid.geometry()};
  const GridGeometry& g = frame.geometry;
  const double unit = std::max(g.width(), g.height()) / 300.0;  // [cells] a line's width
  const double end = EndStampOf(e);
  out << "<div class=\"replay\" data-episode=\"" << e.index << "\"" << (shown ? "" : " hidden")
      << ">\n<div class=\"controls\"><label>time <input type=\"range\" class=\"slider\" min=\"0\" "
         "max=\""
      << Num(end, 3) << "\" step=\"any\" value=\"" << Num(end, 3)
      << "\"></label> <span class=\"clock\"></span></div>\n<svg class=\"map\" viewBox=\"0 0 "
      << g.width() << " " << g.height() << "\" data-robots=\"" << e.robots.size() << "\">\n";
  const std::vector<size_t> maps = Spread(e.maps.size(), kMaxSnapshots);
  for (size_t k : maps) {
    out << "<image class=\"snapshot\" data-step=\"" << e.maps[k].step << "\" data-t=\""
        << Num(StampOfStep(e, e.maps[k].step), 3) << "\" x=\"0\" y=\"0\" width=\"" << g.width()
        << "\" height=\"" << g.height() << "\" preserveAspectRatio=\"none\" href=\""
        << MapDataUri(e.maps[k].grid) << "\"/>\n";
  }
  // Cells first (under the tracks): the stored cells, or when none is stored the Euclidean
  // Voronoi cells of the robots' last poses, drawn dashed and said so.
  bool any_cell = false;
  for (size_t r = 0; r < e.robots.size(); ++r) {
    for (const ReportDecision& d : e.robots[r].decisions) {
      if (d.cell_kind == CellKind::kGeodesic) {
        // Filled, not outlined: a geodesic cell is a set of map cells, often apart (voronoi's
        // and vrptr's candidate goal cells). One element per stored cell, even of no cells, so
        // that the slider shows the last decision's.
        any_cell = true;
        out << "<path class=\"cell geodesic\" data-robot=\"" << r << "\" data-t=\""
            << Num(d.stamp_s, 3) << "\" d=\"" << GeodesicCellPath(frame, d) << "\" fill=\""
            << RobotColour(r) << "\" fill-opacity=\"0.45\" stroke=\"none\"/>\n";
        continue;
      }
      if (d.cell.size() < 3) continue;
      any_cell = true;
      std::string points;
      for (const Point2& v : d.cell) points += frame.Xy(v) + " ";
      out << "<polygon class=\"cell\" data-robot=\"" << r << "\" data-t=\"" << Num(d.stamp_s, 3)
          << "\" points=\"" << points << "\" fill=\"" << RobotColour(r)
          << "\" fill-opacity=\"0.07\" stroke=\"" << RobotColour(r) << "\" stroke-width=\""
          << Num(unit, 2) << "\"/>\n";
    }
  }
  if (!any_cell) {
    std::vector<Point2> last;
    for (const ReportRobot& r : e.robots) {
      if (!r.trajectory.empty()) last.push_back(r.trajectory.back().pose.position());
    }
    if (last.size() == e.robots.size() && !last.empty()) {
      const std::vector<VoronoiCell> cells = EuclideanVoronoi(last, BoundsOf(g));
      for (size_t r = 0; r < cells.size(); ++r) {
        std::string points;
        for (const Point2& v : cells[r].polygon.vertices) points += frame.Xy(v) + " ";
        out << "<polygon class=\"cell computed\" data-robot=\"" << r << "\" data-t=\""
            << Num(end, 3) << "\" points=\"" << points << "\" fill=\"none\" stroke=\""
            << RobotColour(r) << "\" stroke-width=\"" << Num(unit, 2) << "\" stroke-dasharray=\""
            << Num(4 * unit, 2) << " " << Num(3 * unit, 2) << "\"/>\n";
      }
    }
  }
  // Goal labels that do not overlap one another (map_image.h's placement, in cells).
  const double radius = 3.0 * unit;
  const double font = 9.0 * unit;
  std::vector<LabelCandidate> candidates;
  std::vector<LabelBox> circles;
  for (const ReportRobot& robot : e.robots) {
    std::vector<Point2> goals;
    for (const ReportDecision& d : robot.decisions) {
      if (d.goal) goals.push_back(*d.goal);
    }
    for (size_t k = 0; k < goals.size(); ++k) {
      const double gx = frame.x(goals[k]), gy = frame.y(goals[k]);
      const double tw = 0.6 * font * static_cast<double>(std::to_string(k + 1).size());
      candidates.push_back({{gx + radius + 0.5 * unit, gy - 0.5 * font, tw, font},
                            k + 1 == goals.size() ? 0 : 1,
                            static_cast<int>(k)});
      circles.push_back({gx - radius, gy - radius, 2 * radius, 2 * radius});
    }
  }
  const std::vector<bool> labelled = PlaceLabels(candidates, circles);
  size_t candidate = 0;
  for (size_t r = 0; r < e.robots.size(); ++r) {
    const ReportRobot& robot = e.robots[r];
    const char* colour = RobotColour(r);
    const std::vector<ReportPose> drawn = Decimate(robot.trajectory, g.resolution());
    std::string points, data;
    for (const ReportPose& p : drawn) {
      points += frame.Xy(p.pose.position()) + " ";
      data += Num(p.stamp_s, 3) + "," + frame.Xy(p.pose.position()) + ";";
    }
    if (!data.empty()) data.pop_back();
    out << "<g class=\"robot-layer\" data-robot=\"" << r << "\" data-name=\"" << Escape(robot.name)
        << "\">\n<polyline class=\"track-full\" data-robot=\"" << r << "\" data-points=\""
        << drawn.size() << "\" data-poses=\"" << robot.trajectory.size() << "\" points=\"" << points
        << "\" fill=\"none\" stroke=\"" << colour << "\" stroke-opacity=\"0.3\" "
        << "stroke-width=\"" << Num(unit, 2) << "\"/>\n<polyline class=\"trail\" data-robot=\"" << r
        << "\" data-track=\"" << data << "\" points=\"\" fill=\"none\" stroke=\"" << colour
        << "\" stroke-width=\"" << Num(1.5 * unit, 2) << "\" stroke-linejoin=\"round\"/>\n";
    if (!drawn.empty()) {
      const Point2 s = drawn.front().pose.position();
      out << "<rect class=\"start\" x=\"" << Num(frame.x(s) - 2.5 * unit) << "\" y=\""
          << Num(frame.y(s) - 2.5 * unit) << "\" width=\"" << Num(5 * unit) << "\" height=\""
          << Num(5 * unit) << "\" fill=\"" << colour << "\"/>\n";
    }
    int number = 0;
    for (const ReportDecision& d : robot.decisions) {
      if (!d.goal) continue;
      ++number;
      const LabelCandidate& c = candidates[candidate];
      out << "<g class=\"goal\" data-robot=\"" << r << "\" data-t=\"" << Num(d.stamp_s, 3)
          << "\"><circle cx=\"" << Num(frame.x(*d.goal)) << "\" cy=\"" << Num(frame.y(*d.goal))
          << "\" r=\"" << Num(radius, 2) << "\" fill=\"white\" fill-opacity=\"0.6\" stroke=\""
          << colour << "\" stroke-width=\"" << Num(unit, 2) << "\"/>";
      if (labelled[candidate]) {
        out << "<text x=\"" << Num(c.box.x) << "\" y=\"" << Num(c.box.y + 0.85 * font)
            << "\" font-size=\"" << Num(font, 2) << "\" fill=\"" << colour << "\" class=\"label\">"
            << number << "</text>";
      }
      out << "</g>\n";
      ++candidate;
    }
    out << "<circle class=\"robot\" data-robot=\"" << r << "\" r=\"" << Num(3.5 * unit, 2)
        << "\" fill=\"" << colour << "\" stroke=\"white\" stroke-width=\"" << Num(unit, 2)
        << "\"/>\n</g>\n";
  }
  out << "</svg>\n<p class=\"legend\">";
  for (size_t r = 0; r < e.robots.size(); ++r) {
    out << "<span class=\"swatch\" style=\"background:" << RobotColour(r) << "\"></span>"
        << Escape(e.robots[r].name) << " &nbsp; ";
  }
  out << "<br>square: start; dot: position at the slider's time; circle: goal, numbered in "
         "order (labels that would overlap are left off); faint line: the whole trajectory; "
      << (any_cell ? "outline: the Euclidean Voronoi cell of the robot's last decision so far; "
                     "filled cells: the map cells of its geodesic cell (path cost through the "
                     "known map) as its strategy used it."
                   : "dashed outline: the Euclidean Voronoi cells of the robots' last poses "
                     "(computed for this picture: this run stored no cells).")
      << " Map: the merged map stored at step <span class=\"map-step\"></span> (" << e.maps.size()
      << " stored";
  if (maps.size() < e.maps.size()) out << ", " << maps.size() << " embedded";
  out << "); grey unknown, white free, black occupied.</p>\n</div>\n";
}

constexpr const char* kStyle = R"css(
body { font-family: sans-serif; margin: 1.5em auto; max-width: 1000px; color: #222; }
h1 { font-size: 1.5em; } h2 { font-size: 1.2em; margin-top: 1.6em; }
table { border-collapse: collapse; font-size: 0.85em; }
th, td { border: 1px solid #ccc; padding: 3px 6px; text-align: right; }
th { background: #f0f0f0; } td:nth-child(2) { text-align: left; }
.swatch { display: inline-block; width: 0.8em; height: 0.8em; margin-right: 0.3em; }
.note, .legend { font-size: 0.85em; color: #555; }
svg.plot { width: 100%; max-width: 760px; background: #fff; }
svg.map { width: 100%; max-width: 900px; max-height: 80vh; background: #a0a0a0; }
svg.map image { image-rendering: pixelated; }
.controls { margin: 0.5em 0; } .slider { width: 500px; vertical-align: middle; }
.label { font-weight: bold; paint-order: stroke; stroke: white; stroke-width: 0.15em; }
)css";

// The replay: on every slider move, each visible replay shows what was known at time t.
constexpr const char* kScript = R"js(
(function () {
  'use strict';
  function parseTrack(text) {
    if (!text) return [];
    return text.split(';').map(function (p) { var v = p.split(',').map(Number);
      return { t: v[0], x: v[1], y: v[2] }; });
  }
  function positionAt(track, t) {
    if (track.length === 0) return null;
    if (t <= track[0].t) return track[0];
    for (var i = 1; i < track.length; ++i) {
      if (track[i].t >= t) {
        var a = track[i - 1], b = track[i], s = b.t > a.t ? (t - a.t) / (b.t - a.t) : 1;
        return { t: t, x: a.x + s * (b.x - a.x), y: a.y + s * (b.y - a.y) };
      }
    }
    return track[track.length - 1];
  }
  function show(el, on) { el.style.display = on ? '' : 'none'; }
  function update(replay) {
    var t = Number(replay.querySelector('.slider').value);
    replay.querySelector('.clock').textContent = t.toFixed(1) + ' s';
    var snaps = replay.querySelectorAll('image.snapshot'), current = null;
    snaps.forEach(function (s) { if (current === null || Number(s.dataset.t) <= t) current = s; });
    snaps.forEach(function (s) { show(s, s === current); });
    var stepEl = replay.querySelector('.map-step');
    if (stepEl && current) stepEl.textContent = current.dataset.step;
    replay.querySelectorAll('g.goal').forEach(function (g) { show(g, Number(g.dataset.t) <= t); });
    var lastCell = {};
    replay.querySelectorAll('.cell').forEach(function (c) {
      show(c, false);
      if (Number(c.dataset.t) <= t + 1e-9) lastCell[c.dataset.robot] = c;
    });
    Object.keys(lastCell).forEach(function (r) { show(lastCell[r], true); });
    replay.querySelectorAll('polyline.trail').forEach(function (trail) {
      var track = trail._track || (trail._track = parseTrack(trail.dataset.track));
      var pts = [];
      for (var i = 0; i < track.length && track[i].t <= t; ++i) pts.push(track[i].x + ',' + track[i].y);
      var p = positionAt(track, t);
      if (p) pts.push(p.x + ',' + p.y);
      trail.setAttribute('points', pts.join(' '));
      var robot = replay.querySelector('circle.robot[data-robot="' + trail.dataset.robot + '"]');
      if (robot && p) { robot.setAttribute('cx', p.x.toFixed(2)); robot.setAttribute('cy', p.y.toFixed(2)); }
    });
  }
  document.querySelectorAll('.replay').forEach(function (replay) {
    replay.querySelector('.slider').addEventListener('input', function () { update(replay); });
    update(replay);
  });
  var chooser = document.getElementById('episode-chooser');
  if (chooser) chooser.addEventListener('change', function () {
    document.querySelectorAll('.replay').forEach(function (r) { r.hidden = r.dataset.episode !== chooser.value; });
  });
  document.body.dataset.ready = 'true';
})();
)js";

}  // namespace

std::string RenderHtmlReport(const ReportInput& input) {
  std::ostringstream out;
  const StoredRun& run = input.run;
  const std::string title =
      "vorex run " + std::to_string(run.id.value) + ": " + run.world + ", " + run.strategy;
  out << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
         "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; img-src "
         "data:; style-src 'unsafe-inline'; script-src 'unsafe-inline'\">\n<title>"
      << Escape(title) << "</title>\n<style>" << kStyle << "</style>\n</head>\n<body data-run=\""
      << run.id.value << "\" data-episodes=\"" << input.episodes.size() << "\">\n<h1>"
      << Escape(title) << "</h1>\n<p>Started " << Escape(run.started_at);
  if (run.ended_at) out << ", ended " << Escape(*run.ended_at);
  out << " on " << Escape(run.host) << "; " << input.episodes.size() << " episode"
      << (input.episodes.size() == 1 ? "" : "s") << ", status " << ToString(run.status)
      << ". Configuration: <code>" << Escape(run.config_json) << "</code></p>\n";
  RenderEpisodeTable(out, input);
  RenderCoveragePlot(out, input);
  RenderComparison(out, input);
  out << "<h2>Map and replay</h2>\n";
  const size_t replays = std::min(input.episodes.size(), kMaxReplays);
  if (replays > 1) {
    out << "<p><label>episode <select id=\"episode-chooser\">";
    for (size_t i = 0; i < replays; ++i) {
      out << "<option value=\"" << input.episodes[i].index << "\">" << input.episodes[i].index
          << " (" << Escape(input.episodes[i].strategy) << ", seed " << input.episodes[i].seed
          << ")</option>";
    }
    out << "</select></label>";
    if (replays < input.episodes.size()) {
      out << " (the first " << replays << " of " << input.episodes.size() << " episodes)";
    }
    out << "</p>\n";
  }
  for (size_t i = 0; i < replays; ++i) RenderReplay(out, input.episodes[i], i == 0);
  if (input.episodes.empty()) out << "<p>This run has no episodes.</p>\n";
  out << "<script>" << kScript << "</script>\n</body>\n</html>\n";
  return out.str();
}

void WriteHtmlReport(const ReportInput& input, const std::filesystem::path& path) {
  const std::string html = RenderHtmlReport(input);
  std::ofstream file(path, std::ios::binary | std::ios::trunc);
  if (!file) throw std::runtime_error(path.string() + ": cannot write the HTML report");
  file.write(html.data(), static_cast<std::streamsize>(html.size()));
  file.close();
  if (!file) throw std::runtime_error(path.string() + ": cannot write the HTML report");
}

}  // namespace vorex
