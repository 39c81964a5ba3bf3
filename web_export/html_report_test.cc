// The HTML report: what LoadReportInput reads from a store, what RenderHtmlReport writes, and
// the label placement the report and the PNG share.

#include "web_export/html_report.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <string>

#include "web_export/map_image.h"

namespace vorex {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

// How often "needle" occurs in "text".
size_t Count(const std::string& text, const std::string& needle) {
  size_t n = 0;
  for (size_t at = text.find(needle); at != std::string::npos; at = text.find(needle, at + 1)) ++n;
  return n;
}

// The text after the first "prefix" in "html" up to the next double quote; none when there is
// no "prefix".
std::optional<std::string> ValueAfter(const std::string& html, const std::string& prefix) {
  const size_t at = html.find(prefix);
  if (at == std::string::npos) return std::nullopt;
  const size_t begin = at + prefix.size();
  return html.substr(begin, html.find('"', begin) - begin);
}

class HtmlReportTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("vorex_html_report_test_" + std::to_string(getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  // A run of "strategy" with one episode of two robots, three decisions each (cells, goals),
  // step metrics with true coverage crossing 90 % at step 2 and map snapshots at steps 0 and 2.
  static RunId AddRun(RunStore& store, const std::string& strategy, const std::string& world) {
    const RunId run = store.CreateRun({strategy, world, R"({"target_coverage":0.9})", "h"});
    const EpisodeId e = store.BeginEpisode(run, 0, 7);
    const GridGeometry g(0.1, {-1.0, -1.0}, {40, 30});
    for (int r = 0; r < 2; ++r) store.AddRobot(e, r, "robot" + std::to_string(r), RobotSpec{});
    for (int step = 0; step < 3; ++step) {
      for (int r = 0; r < 2; ++r) {
        const double x = 0.5 * step + r, y = 0.2 * r;
        store.RecordDecision({e,
                              r,
                              step,
                              10.0 * step + r,
                              Pose2{x, y, 0.0},
                              Point2{x + 0.5, y + 0.5},
                              {{x - 0.5, y - 0.5}, {x + 0.5, y - 0.5}, {x, y + 0.5}}});
      }
      store.RecordStepMetrics(e, {step, 10.0 * step, 0.3 * step, 1.0, 0.46 * step});
      OccupancyGrid map(g, kUnknown);
      for (int x = 0; x <= 10 * step; ++x) map.Set(Cell{x, 5}, 0);
      store.SaveMapSnapshot(e, step == 1 ? 0 : step, map);
    }
    store.EndEpisode(e, {EpisodeStatus::kSuccess, 3, 25.0, 0.6, 0.25, 6.0, 0.92});
    store.FinishRun(run);
    return run;
  }

  std::filesystem::path dir_;
};

TEST_F(HtmlReportTest, LoadsEveryEpisodeRobotDecisionMetricAndSnapshotOfTheRun) {
  RunStore store(dir_ / "r.db");
  const RunId run = AddRun(store, "nearest", "office");
  const ReportInput input = LoadReportInput(store, run);
  EXPECT_EQ(input.run.strategy, "nearest");
  ASSERT_EQ(input.episodes.size(), 1u);
  const ReportEpisode& e = input.episodes[0];
  EXPECT_EQ(e.seed, 7u);
  EXPECT_EQ(e.strategy, "nearest");
  EXPECT_EQ(e.status, EpisodeStatus::kSuccess);
  EXPECT_EQ(e.metrics.size(), 3u);
  ASSERT_EQ(e.maps.size(), 2u);  // step 1 stored under step 0 replaced step 0's
  EXPECT_EQ(e.maps[0].step, 0);
  EXPECT_EQ(e.maps[1].step, 2);
  // 0.92 at step 2 (t = 20 s) is the first true coverage >= 90 %.
  ASSERT_TRUE(e.time_to_90_s.has_value());
  EXPECT_DOUBLE_EQ(*e.time_to_90_s, 20.0);
  EXPECT_EQ(e.steps_to_90, 2);
  ASSERT_EQ(e.robots.size(), 2u);
  const ReportRobot& r1 = e.robots[1];
  EXPECT_EQ(r1.name, "robot1");
  ASSERT_EQ(r1.decisions.size(), 3u);
  EXPECT_EQ(r1.decisions[2].cell.size(), 3u);
  // The trajectory is the decision poses in order (no pose stream in schema v1).
  ASSERT_EQ(r1.trajectory.size(), 3u);
  EXPECT_DOUBLE_EQ(r1.trajectory[2].pose.x, 2.0);
  EXPECT_DOUBLE_EQ(r1.trajectory[2].stamp_s, 21.0);
  EXPECT_DOUBLE_EQ(PathLengthOf(r1.trajectory), 1.0);
}

TEST_F(HtmlReportTest, AGeodesicCellIsDrawnAsItsMapCellsRowByRow) {
  RunStore store(dir_ / "r.db");
  const RunId run = store.CreateRun({"voronoi", "office", R"({"target_coverage":0.9})", "h"});
  const EpisodeId e = store.BeginEpisode(run, 0, 7);
  const GridGeometry g(0.1, {-1.0, -1.0}, {40, 30});
  store.AddRobot(e, 0, "robot0", RobotSpec{});
  NewDecision first{e, 0, 0, 0.0, Pose2{0.0, 0.0, 0.0}, Point2{0.5, 0.5}};
  first.cell_kind = CellKind::kGeodesic;
  first.cell_runs = {{5, 2, 4}, {7, 10, 11}};
  first.cell_geometry = g;
  store.RecordDecision(first);
  NewDecision second{e, 0, 1, 10.0, Pose2{0.5, 0.5, 0.0}, Point2{1.0, 0.5}};
  second.cell_kind = CellKind::kGeodesic;  // the robot owned no cell
  second.cell_geometry = g;
  store.RecordDecision(second);
  store.SaveMapSnapshot(e, 0, OccupancyGrid(g, kUnknown));
  store.EndEpisode(e, {EpisodeStatus::kSuccess, 2, 20.0, 0.6, 0.25, 6.0, 0.92});
  store.FinishRun(run);
  const ReportInput input = LoadReportInput(store, run);
  ASSERT_EQ(input.episodes.at(0).robots.at(0).decisions.size(), 2u);
  EXPECT_EQ(input.episodes[0].robots[0].decisions[0].cell_runs, first.cell_runs);
  const std::string html = RenderHtmlReport(input);
  // SVG units are map cells, y down from the top (row 29): row 5's cells 2 and 3 span x 2 to 4,
  // y 24 to 25; row 7's cell 10 x 10 to 11, y 22 to 23.
  EXPECT_THAT(html, HasSubstr("<path class=\"cell geodesic\" data-robot=\"0\" data-t=\"0.000\" "
                              "d=\"M2.00,24.00H4.00V25.00H2.00ZM10.00,22.00H11.00V23.00H10.00Z\""));
  // The decision of no cell still has its element, so that the slider hides the earlier one.
  EXPECT_THAT(html, HasSubstr("<path class=\"cell geodesic\" data-robot=\"0\" data-t=\"10.000\" "
                              "d=\"\""));
  EXPECT_THAT(html, Not(HasSubstr("cell computed")));
}

TEST_F(HtmlReportTest, AnUnknownRunIsAStorageErrorNamingIt) {
  RunStore store(dir_ / "r.db");
  try {
    LoadReportInput(store, RunId{42});
    FAIL() << "no error";
  } catch (const StorageError& error) {
    EXPECT_THAT(error.what(), HasSubstr("run 42"));
  }
}

TEST_F(HtmlReportTest, TheReportIsSelfContainedAndHoldsEveryStoredPoint) {
  RunStore store(dir_ / "r.db");
  const RunId run = AddRun(store, "nearest", "office <&> \"x\"");
  const std::string html = RenderHtmlReport(LoadReportInput(store, run));
  // Nothing to fetch: no URL scheme but data:, no external script, style or image.
  EXPECT_THAT(html, Not(HasSubstr("http:")));
  EXPECT_THAT(html, Not(HasSubstr("https:")));
  EXPECT_THAT(html, Not(HasSubstr(" src=")));
  EXPECT_THAT(html, Not(HasSubstr("<link")));
  // Names are escaped.
  EXPECT_THAT(html, HasSubstr("office &lt;&amp;&gt; &quot;x&quot;"));
  EXPECT_THAT(html, Not(HasSubstr("office <&>")));
  // The coverage series has one vertex per stored step, and says so.
  const std::optional<std::string> points = ValueAfter(
      html,
      "<polyline class=\"coverage\" data-episode=\"0\" data-rows=\"3\" data-points=\"3\" "
      "points=\"");
  ASSERT_TRUE(points.has_value());
  EXPECT_EQ(Count(*points, ","), 3u);
  // Two map snapshots embedded as PNGs, one replay, six goals (three per robot), stored cells.
  EXPECT_EQ(Count(html, "data:image/png;base64,"), 2u);
  EXPECT_THAT(html, HasSubstr("class=\"replay\" data-episode=\"0\""));
  EXPECT_EQ(Count(html, "<g class=\"goal\""), 6u);
  EXPECT_THAT(html, HasSubstr("<polygon class=\"cell\""));
  // One strategy: no comparison.
  EXPECT_THAT(html, Not(HasSubstr("Strategies compared")));
}

TEST_F(HtmlReportTest, SeveralStrategiesGetAComparisonTableAndPlot) {
  RunStore store(dir_ / "r.db");
  ReportInput input = LoadReportInput(store, AddRun(store, "nearest", "office"));
  ReportInput other = LoadReportInput(store, AddRun(store, "cost", "office"));
  other.episodes[0].index = 1;
  other.episodes[0].time_s = 35.0;
  input.episodes.push_back(other.episodes[0]);
  const std::string html = RenderHtmlReport(input);
  EXPECT_THAT(html, HasSubstr("Strategies compared"));
  EXPECT_THAT(html, HasSubstr("<table class=\"comparison\" data-rows=\"2\">"));
  EXPECT_THAT(html, HasSubstr("id=\"comparison-plot\""));
  EXPECT_THAT(html, HasSubstr("data-bars=\"2\""));
  EXPECT_THAT(html, HasSubstr("35.0 s"));
  EXPECT_THAT(html, HasSubstr("<option value=\"1\">"));
}

TEST_F(HtmlReportTest, ALongTrajectoryIsThinnedForDrawing) {
  ReportInput input;
  ReportEpisode e;
  e.maps.push_back({0, OccupancyGrid(GridGeometry(0.05, {0.0, 0.0}, {400, 400}), kUnknown)});
  ReportRobot robot;
  robot.name = "r";
  // 20,000 poses 1 cm apart along a spiral: far more than drawn.
  for (int i = 0; i < 20000; ++i) {
    const double a = 0.002 * i, rho = 1.0 + 0.0004 * i;
    robot.trajectory.push_back(
        {0.1 * i, Pose2{10.0 + rho * std::cos(a), 10.0 + rho * std::sin(a)}});
  }
  e.robots.push_back(robot);
  input.episodes.push_back(e);
  const std::string html = RenderHtmlReport(input);
  const std::optional<std::string> drawn_text =
      ValueAfter(html, "class=\"track-full\" data-robot=\"0\" data-points=\"");
  ASSERT_TRUE(drawn_text.has_value());
  EXPECT_THAT(html, HasSubstr("data-points=\"" + *drawn_text + "\" data-poses=\"20000\""));
  const int drawn = std::stoi(*drawn_text);
  EXPECT_LE(drawn, 1500);
  EXPECT_GT(drawn, 100);
  EXPECT_LT(html.size(), 200'000u);
}

TEST_F(HtmlReportTest, AnUnwritablePathIsAClearError) {
  try {
    WriteHtmlReport(ReportInput{}, "/nonexistent-dir/r.html");
    FAIL() << "no error";
  } catch (const std::runtime_error& error) {
    EXPECT_THAT(error.what(), HasSubstr("/nonexistent-dir/r.html"));
  }
}

TEST(PlaceLabelsTest, DrawnLabelsNeverOverlapAndTheFirstPriorityWins) {
  std::vector<LabelCandidate> candidates;
  // A row of 30 labels 4 units apart, each 10 wide: at most every third fits.
  for (int i = 0; i < 30; ++i) candidates.push_back({{4.0 * i, 0.0, 10.0, 5.0}, 1, i});
  candidates[29].priority = 0;  // the last goal: placed first
  const std::vector<bool> drawn = PlaceLabels(candidates);
  EXPECT_TRUE(drawn[29]);
  int count = 0;
  for (size_t a = 0; a < candidates.size(); ++a) {
    if (!drawn[a]) continue;
    ++count;
    for (size_t b = a + 1; b < candidates.size(); ++b) {
      if (drawn[b]) {
        EXPECT_FALSE(Overlaps(candidates[a].box, candidates[b].box)) << a << " " << b;
      }
    }
  }
  EXPECT_GE(count, 9);
  EXPECT_LE(count, 11);
  // A label over a mark that must stay clear is dropped; one clear of everything is drawn.
  const std::vector<LabelCandidate> two = {{{0, 0, 5, 5}, 1, 0}, {{20, 0, 5, 5}, 1, 1}};
  const std::vector<LabelBox> marks = {{2, 2, 1, 1}};
  EXPECT_EQ(PlaceLabels(two, marks), (std::vector<bool>{false, true}));
}

}  // namespace
}  // namespace vorex
