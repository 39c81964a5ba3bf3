#include "web_export/map_image.h"

#include <algorithm>
#include <array>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/voronoi.h"

namespace vorex {
namespace {

// Distinct colours (BGR), one per robot, cycling after eight.
constexpr std::array<std::array<int, 3>, 8> kRobotColours = {{
    {40, 40, 220},    // red
    {200, 120, 30},   // blue
    {40, 160, 40},    // green
    {0, 140, 255},    // orange
    {180, 50, 160},   // purple
    {160, 160, 0},    // teal
    {30, 100, 140},   // brown
    {120, 120, 120},  // grey
}};

cv::Scalar ColourOf(size_t robot) {
  const auto& c = kRobotColours[robot % kRobotColours.size()];
  return cv::Scalar(c[0], c[1], c[2]);
}

// The text of a label: OpenCV's Hershey simplex font, anti-aliased.
void PutText(cv::Mat& img, const std::string& text, cv::Point at, double scale, cv::Scalar colour,
             int thickness = 1) {
  cv::putText(img, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, colour, thickness, cv::LINE_AA);
}

}  // namespace

bool Overlaps(const LabelBox& a, const LabelBox& b) {
  return a.x < b.x + b.w && b.x < a.x + a.w && a.y < b.y + b.h && b.y < a.y + a.h;
}

std::vector<bool> PlaceLabels(std::span<const LabelCandidate> candidates,
                              std::span<const LabelBox> keep_clear) {
  std::vector<size_t> order(candidates.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    if (candidates[a].priority != candidates[b].priority) {
      return candidates[a].priority < candidates[b].priority;
    }
    return candidates[a].order < candidates[b].order;
  });
  std::vector<bool> drawn(candidates.size(), false);
  std::vector<LabelBox> placed;
  for (size_t i : order) {
    const LabelBox& box = candidates[i].box;
    const auto hits = [&box](const LabelBox& other) { return Overlaps(box, other); };
    if (std::any_of(placed.begin(), placed.end(), hits)) continue;
    if (std::any_of(keep_clear.begin(), keep_clear.end(), hits)) continue;
    placed.push_back(box);
    drawn[i] = true;
  }
  return drawn;
}

EpisodePngLayout WriteEpisodePng(const World& world, const EpisodeResult& result,
                                 const std::filesystem::path& png_path) {
  const OccupancyGrid& map = result.explored;
  const GridGeometry& g = map.geometry();
  const int scale = std::max(1, 900 / std::max(1, std::max(g.width(), g.height())));
  cv::Mat img(g.height() * scale, g.width() * scale, CV_8UC3);
  for (int y = 0; y < g.height(); ++y) {
    for (int x = 0; x < g.width(); ++x) {
      const Cell c{x, y};
      cv::Vec3b colour;
      if (map.IsUnknown(c)) {
        colour = world.IsObstacle(c) ? cv::Vec3b(150, 150, 150) : cv::Vec3b(70, 70, 70);
      } else if (map.IsObstacle(c)) {
        colour = cv::Vec3b(0, 0, 0);
      } else {
        colour = cv::Vec3b(255, 255, 255);
      }
      const int row = (g.height() - 1 - y) * scale;
      img(cv::Rect(x * scale, row, scale, scale)).setTo(colour);
    }
  }
  auto to_px = [&](Point2 p) {
    const GridPoint q = g.GridPointOf(p);
    const double fx = q.x * scale;
    const double fy = q.y * scale;
    return cv::Point(static_cast<int>(fx), static_cast<int>(img.rows - fy));
  };
  const int thickness = std::max(1, scale / 2);
  // The Voronoi cells of the robots' final positions, as thin outlines in their colours.
  std::vector<Point2> finals;
  for (const RobotTrack& track : result.tracks) {
    if (!track.poses.empty()) finals.push_back(track.poses.back().position());
  }
  const std::vector<VoronoiCell> cells = EuclideanVoronoi(finals, BoundsOf(g));
  for (size_t r = 0; r < cells.size(); ++r) {
    std::vector<cv::Point> outline;
    for (const Point2& v : cells[r].polygon.vertices) outline.push_back(to_px(v));
    if (outline.size() >= 3) {
      cv::polylines(img, outline, /*isClosed=*/true, ColourOf(r), 1, cv::LINE_AA);
    }
  }
  const int goal_radius = 3 * thickness + 3;
  const double font_scale = 0.35 + 0.1 * thickness;
  EpisodePngLayout layout;
  for (size_t r = 0; r < result.tracks.size(); ++r) {
    const RobotTrack& track = result.tracks[r];
    const cv::Scalar colour = ColourOf(r);
    for (size_t i = 1; i < track.poses.size(); ++i) {
      cv::line(img, to_px(track.poses[i - 1].position()), to_px(track.poses[i].position()), colour,
               thickness, cv::LINE_AA);
    }
    if (!track.poses.empty()) {
      const cv::Point s = to_px(track.poses.front().position());
      const int h = 3 * thickness + 2;
      cv::rectangle(img, s - cv::Point(h, h), s + cv::Point(h, h), colour, cv::FILLED);
    }
    for (const Point2& goal : track.goals) {
      cv::circle(img, to_px(goal), goal_radius, colour, thickness, cv::LINE_AA);
      ++layout.goals;
    }
  }
  // Goal numbers, right of their circles, where they overlap no other label and no circle.
  struct Label {
    std::string text;
    cv::Point baseline;
    size_t robot;
  };
  std::vector<Label> labels;
  std::vector<LabelCandidate> candidates;
  std::vector<LabelBox> circles;
  for (size_t r = 0; r < result.tracks.size(); ++r) {
    const RobotTrack& track = result.tracks[r];
    for (size_t i = 0; i < track.goals.size(); ++i) {
      const cv::Point p = to_px(track.goals[i]);
      const std::string text = std::to_string(i + 1);
      int base = 0;
      const cv::Size size = cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, font_scale, 1, &base);
      const cv::Point at = p + cv::Point(goal_radius + 2, size.height / 2);
      labels.push_back({text, at, r});
      candidates.push_back(
          {{static_cast<double>(at.x - 1), static_cast<double>(at.y - size.height - 1),
            static_cast<double>(size.width + 2), static_cast<double>(size.height + base + 2)},
           i + 1 == track.goals.size() ? 0 : 1,
           static_cast<int>(i)});
      circles.push_back({static_cast<double>(p.x - goal_radius),
                         static_cast<double>(p.y - goal_radius), 2.0 * goal_radius,
                         2.0 * goal_radius});
    }
  }
  const std::vector<bool> drawn = PlaceLabels(candidates, circles);
  for (size_t k = 0; k < labels.size(); ++k) {
    if (!drawn[k]) continue;
    // A white halo under the number keeps it readable on dark grey and black.
    PutText(img, labels[k].text, labels[k].baseline, font_scale, cv::Scalar(255, 255, 255), 3);
    PutText(img, labels[k].text, labels[k].baseline, font_scale, ColourOf(labels[k].robot));
    layout.labels.push_back(candidates[k].box);
  }

  // The title band above the map and the legend band below it, on white.
  char caption[256];
  std::snprintf(caption, sizeof caption, "%s  robots %d  steps %d  time %.1f s  coverage %.1f%%",
                result.world.c_str(), result.robots, result.steps, result.time_s,
                100.0 * result.coverage);
  const int width = std::max(img.cols, 360);
  const int title_height = 28;
  const int legend_row = 22;
  // Legend entries: one per robot, then start, goal, cell; laid out in rows that fit.
  struct Entry {
    std::string text;
    int kind;  // 0 robot line, 1 start, 2 goal, 3 cell
    cv::Scalar colour;
  };
  std::vector<Entry> entries;
  for (size_t r = 0; r < result.tracks.size(); ++r) {
    entries.push_back({result.tracks[r].name, 0, ColourOf(r)});
  }
  const cv::Scalar ink(40, 40, 40);
  entries.push_back({"start", 1, ink});
  entries.push_back({"goal (numbered in order)", 2, ink});
  entries.push_back({"Voronoi cell at the end", 3, ink});
  std::vector<std::pair<cv::Point, size_t>> placed;
  int x = 8, rows = 1;
  for (size_t k = 0; k < entries.size(); ++k) {
    const int w =
        28 + cv::getTextSize(entries[k].text, cv::FONT_HERSHEY_SIMPLEX, 0.45, 1, nullptr).width +
        16;
    if (x + w > width - 4 && x > 8) {
      x = 8;
      ++rows;
    }
    placed.push_back({cv::Point(x, (rows - 1) * legend_row), k});
    x += w;
  }
  const int legend_height = rows * legend_row + 8;
  cv::Mat page(title_height + img.rows + legend_height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  img.copyTo(page(cv::Rect(0, title_height, img.cols, img.rows)));
  PutText(page, caption, cv::Point(8, 19), 0.5, ink);
  const int legend_top = title_height + img.rows;
  for (const auto& [at, k] : placed) {
    const Entry& e = entries[k];
    const cv::Point mid = at + cv::Point(10, legend_top + 4 + legend_row / 2);
    switch (e.kind) {
      case 0:
        cv::line(page, mid - cv::Point(9, 0), mid + cv::Point(9, 0), e.colour, 3, cv::LINE_AA);
        break;
      case 1:
        cv::rectangle(page, mid - cv::Point(5, 5), mid + cv::Point(5, 5), e.colour, cv::FILLED);
        break;
      case 2:
        cv::circle(page, mid, 6, e.colour, 1, cv::LINE_AA);
        PutText(page, "7", mid + cv::Point(8, 4), 0.35, e.colour);
        break;
      default:
        cv::line(page, mid - cv::Point(9, 5), mid + cv::Point(9, -5), e.colour, 1, cv::LINE_AA);
        cv::line(page, mid + cv::Point(9, -5), mid + cv::Point(9, 6), e.colour, 1, cv::LINE_AA);
        break;
    }
    PutText(page, e.text, mid + cv::Point(e.kind == 2 ? 24 : 16, 5), 0.45, ink);
  }
  for (LabelBox& box : layout.labels) box.y += title_height;
  layout.width = page.cols;
  layout.height = page.rows;
  layout.title_height = title_height;
  layout.map_top = title_height;
  layout.map_height = img.rows;
  layout.legend_top = legend_top;
  bool ok = false;
  try {
    ok = cv::imwrite(png_path.string(), page);
  } catch (const cv::Exception& e) {
    throw std::runtime_error(png_path.string() + ": cannot write PNG: " + e.what());
  }
  if (!ok) throw std::runtime_error(png_path.string() + ": cannot write PNG");
  return layout;
}

}  // namespace vorex
