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

}  // namespace

void WriteEpisodePng(const World& world, const EpisodeResult& result,
                     const std::filesystem::path& png_path) {
  const OccupancyGrid& map = result.explored;
  const GridGeometry& g = map.geometry();
  const int scale = std::max(1, 900 / std::max(g.width(), g.height()));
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
    for (size_t i = 0; i < track.goals.size(); ++i) {
      const cv::Point p = to_px(track.goals[i]);
      cv::circle(img, p, 3 * thickness + 3, colour, thickness, cv::LINE_AA);
      cv::putText(img, std::to_string(i + 1), p + cv::Point(4 * thickness + 2, -2),
                  cv::FONT_HERSHEY_SIMPLEX, 0.35 + 0.1 * thickness, colour, 1, cv::LINE_AA);
    }
  }
  char caption[256];
  std::snprintf(caption, sizeof caption, "%s  robots %d  steps %d  time %.1f s  coverage %.1f%%",
                result.world.c_str(), result.robots, result.steps, result.time_s,
                100.0 * result.coverage);
  cv::putText(img, caption, cv::Point(8, 18), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 200),
              1, cv::LINE_AA);
  bool ok = false;
  try {
    ok = cv::imwrite(png_path.string(), img);
  } catch (const cv::Exception& e) {
    throw std::runtime_error(png_path.string() + ": cannot write PNG: " + e.what());
  }
  if (!ok) throw std::runtime_error(png_path.string() + ": cannot write PNG");
}

}  // namespace vorex
