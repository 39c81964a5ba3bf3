// The picture of an episode: written, readable, the map's shape, robots drawn in colour.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "server/coordinator.h"
#include "sim/episode_runner.h"
#include "web_export/map_image.h"

namespace vorex {
namespace {

// The drawn goal labels of "layout" overlap none of one another.
void ExpectDisjoint(const EpisodePngLayout& layout) {
  for (size_t a = 0; a < layout.labels.size(); ++a) {
    for (size_t b = a + 1; b < layout.labels.size(); ++b) {
      EXPECT_FALSE(Overlaps(layout.labels[a], layout.labels[b])) << "labels " << a << ", " << b;
    }
  }
}

// Pixels of "region" within 40 of "bgr" in every channel.
int CountColour(const cv::Mat& region, cv::Vec3b bgr) {
  int n = 0;
  for (int y = 0; y < region.rows; ++y) {
    for (int x = 0; x < region.cols; ++x) {
      const cv::Vec3b p = region.at<cv::Vec3b>(y, x);
      if (std::abs(p[0] - bgr[0]) < 40 && std::abs(p[1] - bgr[1]) < 40 &&
          std::abs(p[2] - bgr[2]) < 40) {
        ++n;
      }
    }
  }
  return n;
}

std::filesystem::path TempPng(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("vorex_png_test_" + name + "_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  return dir / (name + ".png");
}

// A "nearest" episode of "world" with "robots" robots; "max_steps" 0: no cap.
EpisodeResult RunNearest(const World& world, uint64_t seed, int robots, int max_steps) {
  EpisodeConfig config;
  config.seed = seed;
  config.robots = robots;
  if (max_steps > 0) config.max_steps = max_steps;
  CoordinatorConfig cc;
  cc.map_geometry = world.geometry();
  cc.strategy = "nearest";
  Coordinator coordinator(cc);
  return RunEpisode(world, config, coordinator);
}

TEST(EpisodePngTest, DrawsTheExploredMapWithColouredTracks) {
  const World world = MakeWorld("office");
  const EpisodeResult r = RunNearest(world, 3, EpisodeConfig{}.robots, 3);
  const std::filesystem::path png = TempPng("office");
  const EpisodePngLayout layout = WriteEpisodePng(world, r, png);
  const cv::Mat img = cv::imread(png.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.rows, layout.height);
  EXPECT_EQ(img.cols, layout.width);
  // The map keeps its aspect ratio (office: 12 m wide, 17 m tall).
  EXPECT_NEAR(static_cast<double>(layout.map_height) / img.cols, 17.0 / 12.0, 0.02);
  // Some pixels are neither grey nor white: the robots' colours.
  int coloured = 0;
  for (int y = 0; y < img.rows; ++y) {
    for (int x = 0; x < img.cols; ++x) {
      const cv::Vec3b p = img.at<cv::Vec3b>(y, x);
      if (std::max({p[0], p[1], p[2]}) - std::min({p[0], p[1], p[2]}) > 60) ++coloured;
    }
  }
  EXPECT_GT(coloured, 100);
  std::filesystem::remove_all(png.parent_path());
}

TEST(EpisodePngTest, ALongEpisodeHasATitleBandALegendAndLabelsThatDoNotOverlap) {
  const World world = MakeWorld("hall");
  const EpisodeResult r = RunNearest(world, 5, 3, 0);
  const std::filesystem::path png = TempPng("hall");
  const EpisodePngLayout layout = WriteEpisodePng(world, r, png);
  const cv::Mat img = cv::imread(png.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());
  int goals = 0;
  for (const RobotTrack& t : r.tracks) goals += static_cast<int>(t.goals.size());
  EXPECT_EQ(layout.goals, goals);
  ASSERT_GT(goals, 30) << "not a long episode";
  EXPECT_GT(layout.labels.size(), 3u);
  EXPECT_LE(static_cast<int>(layout.labels.size()), goals);
  ExpectDisjoint(layout);
  // The title band is white with dark text, no map and no robot colour in it.
  const cv::Mat title = img(cv::Rect(0, 0, img.cols, layout.title_height));
  EXPECT_GT(CountColour(title, {255, 255, 255}), title.rows * title.cols * 8 / 10);
  EXPECT_GT(CountColour(title, {40, 40, 40}), 20);  // the text
  EXPECT_EQ(CountColour(title, {40, 40, 220}), 0);
  // The legend band below the map holds every robot's colour (red, blue, green).
  ASSERT_EQ(layout.legend_top, layout.map_top + layout.map_height);
  const cv::Mat legend =
      img(cv::Rect(0, layout.legend_top, img.cols, img.rows - layout.legend_top));
  EXPECT_GT(CountColour(legend, {40, 40, 220}), 10);
  EXPECT_GT(CountColour(legend, {200, 120, 30}), 10);
  EXPECT_GT(CountColour(legend, {40, 160, 40}), 10);
  std::filesystem::remove_all(png.parent_path());
}

TEST(EpisodePngTest, CrowdedGoalsGetFewerLabelsNeverOverlapping) {
  // 200 goals of one robot on a 1 m circle: their numbers cannot all fit.
  const World world = MakeWorld("office");
  EpisodeResult r;
  r.world = "office";
  r.robots = 1;
  r.explored = OccupancyGrid(world.geometry(), 0);
  RobotTrack track;
  track.name = "robot0";
  const Point2 centre =
      world.geometry().CenterOf(Cell{world.geometry().width() / 2, world.geometry().height() / 2});
  for (int i = 0; i < 200; ++i) {
    const double a = 0.0314 * i;
    const Pose2 p{centre.x + std::cos(a), centre.y + std::sin(a), 0.0};
    track.poses.push_back(p);
    track.goals.push_back(p.position());
  }
  r.tracks.push_back(track);
  const std::filesystem::path png = TempPng("crowded");
  const EpisodePngLayout layout = WriteEpisodePng(world, r, png);
  EXPECT_EQ(layout.goals, 200);
  EXPECT_GT(layout.labels.size(), 0u);
  EXPECT_LT(layout.labels.size(), 60u);
  ExpectDisjoint(layout);
  std::filesystem::remove_all(png.parent_path());
}

TEST(EpisodePngTest, AnUnwritablePathIsAClearError) {
  const World world = MakeWorld("office");
  EpisodeResult r;
  r.explored = OccupancyGrid(world.geometry(), kUnknown);
  EXPECT_THROW(WriteEpisodePng(world, r, "/nonexistent-dir/x.png"), std::runtime_error);
}

}  // namespace
}  // namespace vorex
