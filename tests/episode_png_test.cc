// The picture of an episode: written, readable, the map's shape, robots drawn in colour.

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "server/coordinator.h"
#include "sim/episode_runner.h"
#include "web_export/map_image.h"

namespace vorex {
namespace {

TEST(EpisodePngTest, DrawsTheExploredMapWithColouredTracks) {
  const World world = MakeWorld("office");
  EpisodeConfig config;
  config.seed = 3;
  config.max_steps = 3;
  CoordinatorConfig cc;
  cc.map_geometry = world.geometry();
  cc.strategy = "nearest";
  Coordinator coordinator(cc);
  const EpisodeResult r = RunEpisode(world, config, coordinator);

  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() /
      ("vorex_png_test_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
       std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const std::filesystem::path png = dir / "office.png";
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
  std::filesystem::remove_all(dir);
}

TEST(EpisodePngTest, AnUnwritablePathIsAClearError) {
  const World world = MakeWorld("office");
  EpisodeResult r;
  r.explored = OccupancyGrid(world.geometry(), kUnknown);
  EXPECT_THROW(WriteEpisodePng(world, r, "/nonexistent-dir/x.png"), std::runtime_error);
}

}  // namespace
}  // namespace vorex
