#include "core/log_odds_map.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <random>
#include <set>
#include <vector>

#include "core/raycast.h"

namespace vorex {
namespace {

using ::testing::IsEmpty;
using ::testing::UnorderedElementsAreArray;

constexpr float kNan = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

// A 20 x 10 grid of 0.1 m cells at origin (0, 0).
GridGeometry SmallGrid() { return GridGeometry(0.1, {0.0, 0.0}, {20, 10}); }

// A scan whose beam "i" points along "angles[i]" [rad] and reads "ranges[i]" [m].
LaserScan ScanOf(std::vector<float> ranges, double angle_min = 0.0, double increment = 0.0) {
  LaserScan scan;
  scan.angle_min = angle_min;
  scan.angle_increment = increment;
  scan.range_min = 0.05;
  scan.range_max = 1.0;
  scan.ranges = std::move(ranges);
  return scan;
}

// The sensor sits in the middle of cell (2, 5), looking along +x.
constexpr Pose2 kSensor{0.25, 0.55, 0.0};

TEST(LogOddsMapTest, StartsWithEveryCellUnknown) {
  const LogOddsMap map(SmallGrid());
  EXPECT_EQ(map.CountKnown(), 0);
  EXPECT_FALSE(map.IsKnown({3, 3}));
  EXPECT_EQ(map.ValueAt({3, 3}), kUnknown);
  const OccupancyGrid grid = map.ToOccupancyGrid();
  EXPECT_EQ(grid.geometry(), SmallGrid());
  EXPECT_EQ(grid.CountKnown(), 0);
}

TEST(LogOddsMapTest, FromCellsGivesBackTheSameMapAndRefusesCellsThatDoNotFit) {
  LogOddsMap map(SmallGrid());
  map.Integrate(kSensor, ScanOf({0.62f, 0.3f, kInf}, 0.0, 0.7));
  map.Integrate({1.05, 0.45, 2.0}, ScanOf({0.5f, 0.8f}, -0.2, 0.3));
  const LogOddsMap copy =
      LogOddsMap::FromCells(map.geometry(), map.params(), map.log_odds(), map.observed());
  EXPECT_EQ(copy.log_odds(), map.log_odds());
  EXPECT_EQ(copy.CountKnown(), map.CountKnown());
  EXPECT_EQ(copy.CountFree(), map.CountFree());
  EXPECT_EQ(copy.ToOccupancyGrid().data(), map.ToOccupancyGrid().data());
  std::vector<float> short_cells(map.log_odds().begin(), map.log_odds().end() - 1);
  EXPECT_THROW(LogOddsMap::FromCells(SmallGrid(), {}, short_cells, map.observed()),
               std::invalid_argument);
  std::vector<float> nan_cells = map.log_odds();
  nan_cells[3] = kNan;
  EXPECT_THROW(LogOddsMap::FromCells(SmallGrid(), {}, nan_cells, map.observed()),
               std::invalid_argument);
}

TEST(LogOddsMapTest, SingleBeamClearsTheCellsItPassesAndMarksTheHitCell) {
  const LogOddsParams params;
  LogOddsMap map(SmallGrid(), params);
  map.Integrate(kSensor, ScanOf({0.5f}));  // ends at x = 0.75, in cell (7, 5)
  for (int x = 2; x <= 6; ++x) {
    EXPECT_TRUE(map.IsKnown({x, 5})) << x;
    EXPECT_FLOAT_EQ(map.LogOddsAt({x, 5}), params.miss) << x;
  }
  EXPECT_FLOAT_EQ(map.LogOddsAt({7, 5}), params.hit);
  EXPECT_FALSE(map.IsKnown({8, 5}));
  EXPECT_FALSE(map.IsKnown({4, 4}));
  EXPECT_FALSE(map.IsKnown({4, 6}));
  EXPECT_FALSE(map.IsKnown({1, 5})) << "nothing behind the sensor";
  EXPECT_EQ(map.CountKnown(), 6);
  EXPECT_EQ(map.ValueAt({7, 5}), kOccupied);
}

TEST(LogOddsMapTest, BeamDirectionFollowsSensorYawAndBeamAngle) {
  LogOddsMap map(SmallGrid());
  // Yaw pi/4 plus a beam at +pi/4: straight up (+y) from (0.25, 0.55); hit at y = 0.85.
  const Pose2 sensor{0.25, 0.55, std::numbers::pi / 4};
  map.Integrate(sensor, ScanOf({0.3f}, std::numbers::pi / 4));
  EXPECT_LT(map.LogOddsAt({2, 5}), 0.0f);
  EXPECT_LT(map.LogOddsAt({2, 7}), 0.0f);
  EXPECT_GT(map.LogOddsAt({2, 8}), 0.0f);
  EXPECT_EQ(map.CountKnown(), 4);
}

TEST(LogOddsMapTest, MaxRangeBeamClearsUpToRangeMaxAndMarksNothing) {
  const LogOddsParams params;
  LogOddsMap map(SmallGrid(), params);
  // Reads range_max (1.0 m): clears x in [0.25, 1.25], cells 2..12.
  map.Integrate(kSensor, ScanOf({1.0f}));
  for (int x = 2; x <= 12; ++x) EXPECT_FLOAT_EQ(map.LogOddsAt({x, 5}), params.miss) << x;
  EXPECT_FALSE(map.IsKnown({13, 5}));
  EXPECT_EQ(map.CountKnown(), 11);

  // Beyond range_max, including +inf (no return), behaves the same and still stops at range_max.
  LogOddsMap beyond(SmallGrid(), params);
  beyond.Integrate(kSensor, ScanOf({7.0f, kInf}, 0.0, 0.0));
  for (int x = 2; x <= 12; ++x) EXPECT_FLOAT_EQ(beyond.LogOddsAt({x, 5}), 2 * params.miss) << x;
  EXPECT_EQ(beyond.CountKnown(), 11);
}

TEST(LogOddsMapTest, InvalidBeamsAreSkipped) {
  LogOddsMap map(SmallGrid());
  map.Integrate(kSensor, ScanOf({kNan, 0.01f, -1.0f, -kInf}, 0.0, 0.5));
  EXPECT_EQ(map.CountKnown(), 0);
}

TEST(LogOddsMapTest, BeamEndingOutsideTheGridOnlyClears) {
  const LogOddsParams params;
  LogOddsMap map(SmallGrid(), params);
  // From (1.75, 0.55) along +x, 0.5 m: leaves the 2 m wide grid at x = 2.
  map.Integrate({1.75, 0.55, 0.0}, ScanOf({0.5f}));
  EXPECT_FLOAT_EQ(map.LogOddsAt({17, 5}), params.miss);
  EXPECT_FLOAT_EQ(map.LogOddsAt({19, 5}), params.miss) << "the border cell is passed, not hit";
  EXPECT_EQ(map.CountKnown(), 3);
}

TEST(LogOddsMapTest, SensorOutsideTheGridIntegratesThePartInside) {
  const LogOddsParams params;
  LogOddsMap map(SmallGrid(), params);
  map.Integrate({-0.3, 0.55, 0.0}, ScanOf({0.55f}));  // ends at x = 0.25, cell (2, 5)
  EXPECT_FLOAT_EQ(map.LogOddsAt({0, 5}), params.miss);
  EXPECT_FLOAT_EQ(map.LogOddsAt({1, 5}), params.miss);
  EXPECT_FLOAT_EQ(map.LogOddsAt({2, 5}), params.hit);
  EXPECT_EQ(map.CountKnown(), 3);
  // Entirely outside: nothing.
  map.Integrate({-0.3, 0.55, std::numbers::pi}, ScanOf({0.5f}));
  EXPECT_EQ(map.CountKnown(), 3);
}

TEST(LogOddsMapTest, RepeatedHitsAndMissesSaturateAtTheClamp) {
  const LogOddsParams params;
  LogOddsMap map(SmallGrid(), params);
  for (int i = 0; i < 50; ++i) map.Integrate(kSensor, ScanOf({0.5f}));
  EXPECT_FLOAT_EQ(map.LogOddsAt({7, 5}), params.clamp_max);
  EXPECT_FLOAT_EQ(map.LogOddsAt({4, 5}), params.clamp_min);
  // Saturation keeps the map responsive: a few opposite readings flip a clamped cell.
  for (int i = 0; i < 15; ++i) map.Integrate(kSensor, ScanOf({0.9f}));
  EXPECT_EQ(map.ValueAt({7, 5}), kFree);
}

TEST(LogOddsMapTest, ValueAtMapsProbabilityWithThresholds) {
  LogOddsParams params;
  params.hit = 0.3f;    // p = 0.574: in between
  params.miss = -0.4f;  // p = 0.401: in between
  LogOddsMap map(SmallGrid(), params);
  map.Integrate(kSensor, ScanOf({0.5f}));
  EXPECT_EQ(map.ValueAt({4, 5}), 40);  // round(100 * 0.4013)
  EXPECT_EQ(map.ValueAt({7, 5}), 57);  // round(100 * 0.5744)
  map.Integrate(kSensor, ScanOf({0.5f}));
  EXPECT_EQ(map.ValueAt({4, 5}), kFree);  // l = -0.8, p = 0.31 < 0.35
  EXPECT_EQ(map.ValueAt({7, 5}), 65);     // l = 0.6, p = 0.6457: not yet above 0.65
  map.Integrate(kSensor, ScanOf({0.5f}));
  EXPECT_EQ(map.ValueAt({7, 5}), kOccupied);  // l = 0.9, p = 0.71 > 0.65
  EXPECT_EQ(map.ValueAt({0, 0}), kUnknown);
}

TEST(LogOddsMapTest, ToOccupancyGridAgreesWithValueAtEverywhere) {
  LogOddsParams params;
  params.hit = 0.25f;
  params.miss = -0.15f;
  LogOddsMap map(SmallGrid(), params);
  // Several overlapping fans so the cells spread over the whole range of values.
  for (int k = 0; k < 6; ++k) {
    std::vector<float> ranges;
    for (int i = 0; i < 90; ++i)
      ranges.push_back(0.3f + 0.01f * static_cast<float>((i * 7 + k) % 60));
    map.Integrate({0.5 + 0.2 * k, 0.45, 0.1 * k}, ScanOf(ranges, -std::numbers::pi, 0.07));
  }
  const OccupancyGrid grid = map.ToOccupancyGrid();
  std::set<int> distinct;
  for (int y = 0; y < 10; ++y) {
    for (int x = 0; x < 20; ++x) {
      ASSERT_EQ(grid.At({x, y}), map.ValueAt({x, y})) << x << ", " << y;
      distinct.insert(grid.At({x, y}));
    }
  }
  EXPECT_EQ(grid.CountKnown(), map.CountKnown());
  EXPECT_GE(distinct.size(), 4u) << "the test should exercise unknown, free, occupied and between";
}

TEST(LogOddsMapTest, CountKnownCountsEachTouchedCellOnce) {
  LogOddsMap map(SmallGrid());
  map.Integrate(kSensor, ScanOf({0.5f, 0.5f}, 0.0, 0.0));  // the same beam twice
  EXPECT_EQ(map.CountKnown(), 6);
  map.Integrate(kSensor, ScanOf({0.3f}));  // a subset of it
  EXPECT_EQ(map.CountKnown(), 6);
  int64_t known = 0;
  for (int y = 0; y < 10; ++y) {
    for (int x = 0; x < 20; ++x) known += map.IsKnown({x, y}) ? 1 : 0;
  }
  EXPECT_EQ(known, map.CountKnown());
}

TEST(LogOddsMapTest, TakeNewlyKnownReturnsEachCellOnce) {
  LogOddsMap map(SmallGrid());
  map.Integrate(kSensor, ScanOf({0.2f}));  // before tracking: not recorded
  map.set_track_newly_known(true);
  EXPECT_THAT(map.TakeNewlyKnown(), IsEmpty());

  // A fan of beams; cells near the sensor are passed by many of them.
  std::vector<float> ranges(36, 0.4f);
  map.Integrate(kSensor, ScanOf(ranges, -std::numbers::pi, 2 * std::numbers::pi / 36));
  const std::vector<int64_t> first = map.TakeNewlyKnown();
  const std::set<int64_t> unique(first.begin(), first.end());
  EXPECT_EQ(unique.size(), first.size()) << "a cell was reported twice";
  EXPECT_EQ(static_cast<int64_t>(first.size()) + 3, map.CountKnown());
  for (const int64_t index : first) EXPECT_TRUE(map.IsKnown(map.geometry().CellAt(index)));

  map.Integrate(kSensor, ScanOf(ranges, -std::numbers::pi, 2 * std::numbers::pi / 36));
  EXPECT_THAT(map.TakeNewlyKnown(), IsEmpty()) << "the same scan reveals nothing new";

  map.Integrate(kSensor, ScanOf({0.9f}));
  const std::vector<int64_t> longer = map.TakeNewlyKnown();
  std::vector<int64_t> expected;
  for (int x = 7; x <= 11; ++x) expected.push_back(map.geometry().IndexOf({x, 5}));
  EXPECT_THAT(longer, UnorderedElementsAreArray(expected));
  EXPECT_THAT(map.TakeNewlyKnown(), IsEmpty());
}

TEST(LogOddsMapTest, FullScanOnARealisticGridStaysInsideAndIsConsistent) {
  // 720 beams, 5 m range, 0.05 m cells: the simulator's configuration.
  LogOddsMap map(GridGeometry(0.05, {-10.0, -10.0}, {384, 384}));
  LaserScan scan;
  scan.angle_min = -std::numbers::pi;
  scan.angle_increment = 2 * std::numbers::pi / 720;
  scan.range_min = 0.12;
  scan.range_max = 5.0;
  for (int i = 0; i < 720; ++i) scan.ranges.push_back(i % 3 == 0 ? kInf : 3.0f + 0.002f * i);
  map.set_track_newly_known(true);
  map.Integrate({-8.0, 1.0, 0.3}, scan);  // near the left edge: many beams leave the grid
  const auto taken = map.TakeNewlyKnown();
  EXPECT_EQ(static_cast<int64_t>(taken.size()), map.CountKnown());
  EXPECT_EQ(map.ToOccupancyGrid().CountKnown(), map.CountKnown());
  EXPECT_GT(map.CountKnown(), 10000);
}

// Free and known cells of a grid, counted the slow way.
std::pair<int64_t, int64_t> KnownAndFreeOf(const OccupancyGrid& grid) {
  int64_t known = 0, free = 0;
  for (int8_t v : grid.data()) {
    known += v != kUnknown ? 1 : 0;
    free += v == kFree ? 1 : 0;
  }
  return {known, free};
}

TEST(LogOddsMapTest, CountKnownAndCountFreeMatchTheGridAfterManyRandomScans) {
  // Default parameters and small steps that leave many cells in the in-between band, so cells
  // become free, stop being free (hit again) and become free again.
  LogOddsParams small;
  small.hit = 0.3f;
  small.miss = -0.2f;
  for (const LogOddsParams& params : {LogOddsParams{}, small}) {
    LogOddsMap map(GridGeometry(0.1, {0.0, 0.0}, {60, 40}), params);
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> x(-0.5, 6.5), y(-0.5, 4.5), yaw(-3.2, 3.2);
    std::uniform_real_distribution<float> range(0.0f, 2.5f);
    std::uniform_int_distribution<int> kind(0, 19);
    int64_t free_seen_max = 0;
    bool free_decreased = false;
    for (int k = 0; k < 300; ++k) {
      LaserScan scan = ScanOf({}, -std::numbers::pi, 2 * std::numbers::pi / 90);
      scan.range_max = 2.0;
      for (int i = 0; i < 90; ++i) {
        const int c = kind(rng);
        scan.ranges.push_back(c == 0 ? kNan : c == 1 ? kInf : range(rng));
      }
      const int64_t free_before = map.CountFree();
      map.Integrate({x(rng), y(rng), yaw(rng)}, scan);
      free_decreased = free_decreased || map.CountFree() < free_before;
      free_seen_max = std::max(free_seen_max, map.CountFree());
      const auto [known, free] = KnownAndFreeOf(map.ToOccupancyGrid());
      ASSERT_EQ(map.CountKnown(), known) << "scan " << k;
      ASSERT_EQ(map.CountFree(), free) << "scan " << k;
    }
    EXPECT_GT(free_seen_max, 100) << "the scans should free many cells";
    EXPECT_TRUE(free_decreased) << "the scans should turn free cells back into non-free ones";
  }
}

// TakeChangedBox holds every cell whose value changed since the last take, so a grid copy
// refreshed only inside those boxes stays equal to ToOccupancyGrid(); a scan that changes
// nothing leaves the box empty.
TEST(LogOddsMapTest, ARefreshInsideTheChangedBoxesKeepsAGridCopyExact) {
  LogOddsParams small;
  small.hit = 0.3f;
  small.miss = -0.2f;
  for (const LogOddsParams& params : {LogOddsParams{}, small}) {
    const GridGeometry g(0.1, {0.0, 0.0}, {60, 40});
    LogOddsMap map(g, params);
    OccupancyGrid copy = map.ToOccupancyGrid();
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> x(0.5, 5.5), y(0.5, 3.5), yaw(-3.2, 3.2);
    std::uniform_real_distribution<float> range(0.0f, 2.5f);
    int64_t box_cells = 0;
    for (int k = 0; k < 200; ++k) {
      LaserScan scan = ScanOf({}, -std::numbers::pi, 2 * std::numbers::pi / 90);
      scan.range_max = 2.0;
      for (int i = 0; i < 90; ++i) scan.ranges.push_back(range(rng));
      map.Integrate({x(rng), y(rng), yaw(rng)}, scan);
      const CellBox box = map.TakeChangedBox();
      box_cells += box.empty() ? 0 : int64_t{box.x1 - box.x0} * (box.y1 - box.y0);
      map.RefreshOccupancyGrid(copy, box);
      ASSERT_EQ(copy.data(), map.ToOccupancyGrid().data()) << "scan " << k;
      EXPECT_TRUE(map.TakeChangedBox().empty());
    }
    EXPECT_GT(box_cells, 0);
  }
  // The same scan again and again: its free cells saturate, then nothing changes.
  LogOddsMap map(GridGeometry(0.1, {0.0, 0.0}, {60, 40}));
  LaserScan scan =
      ScanOf(std::vector<float>(90, 1.5f), -std::numbers::pi, 2 * std::numbers::pi / 90);
  scan.range_max = 2.0;
  for (int k = 0; k < 2; ++k) {  // unknown -> in between (p 0.4) -> free
    map.Integrate({3.0, 2.0, 0.0}, scan);
    EXPECT_FALSE(map.TakeChangedBox().empty()) << k;
  }
  for (int k = 0; k < 5; ++k) map.Integrate({3.0, 2.0, 0.0}, scan);
  map.TakeChangedBox();
  map.Integrate({3.0, 2.0, 0.0}, scan);
  EXPECT_TRUE(map.TakeChangedBox().empty());
}

// The beam model applied the plain way: beam after beam, each cell it passes one clamped
// addition at a time. Returns the log-odds per cell and the cells in first-touch order.
struct PlainMap {
  std::vector<float> log_odds;
  std::vector<uint8_t> observed;
  std::vector<int64_t> first_touched;
};
void PlainIntegrate(PlainMap& m, const GridGeometry& g, const LogOddsParams& params, const Pose2& p,
                    const LaserScan& s) {
  for (size_t beam = 0; beam < s.ranges.size(); ++beam) {
    const double r = s.ranges[beam];
    if (std::isnan(r) || r < s.range_min) continue;
    const bool hit = r < s.range_max;
    if (!hit && !(std::isfinite(s.range_max) && s.range_max > 0.0)) continue;
    const double length = hit ? r + g.LengthOf(0.01) : s.range_max;
    const double angle = p.yaw + s.AngleOf(beam);
    const Point2 end{p.x + length * std::cos(angle), p.y + length * std::sin(angle)};
    const Cell none{-1, -1};  // no cell of the grid
    const Cell end_cell = hit ? g.CellOf(end).value_or(none) : none;
    TraverseSegment(g, p.position(), end, [&](Cell c) {
      const int64_t i = g.IndexOf(c);
      const bool is_hit = c == end_cell;
      m.log_odds[i] = std::clamp(m.log_odds[i] + (is_hit ? params.hit : params.miss),
                                 params.clamp_min, params.clamp_max);
      if (!m.observed[i]) m.first_touched.push_back(i);
      m.observed[i] = 1;
      return true;
    });
  }
}

TEST(LogOddsMapTest, EqualsBeamByBeamIntegrationBitForBit) {
  LogOddsParams small;
  small.hit = 0.3f;
  small.miss = -0.17f;
  for (const LogOddsParams& params : {LogOddsParams{}, small}) {
    const GridGeometry g(0.05, {0.0, 0.0}, {90, 70});
    LogOddsMap map(g, params);
    map.set_track_newly_known(true);
    PlainMap plain{
        std::vector<float>(g.cell_count(), 0.0f), std::vector<uint8_t>(g.cell_count(), 0), {}};
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> x(-0.3, 4.8), y(-0.3, 3.8), yaw(-3.2, 3.2);
    std::uniform_real_distribution<float> range(0.0f, 3.0f);
    std::uniform_int_distribution<int> kind(0, 29);
    std::vector<int64_t> newly_known;
    for (int k = 0; k < 200; ++k) {
      // Many beams, so cells near the sensor are touched many times in one scan.
      LaserScan scan = ScanOf({}, -std::numbers::pi, 2 * std::numbers::pi / 360);
      scan.range_max = 2.5;
      for (int i = 0; i < 360; ++i) {
        const int c = kind(rng);
        scan.ranges.push_back(c == 0 ? kNan : c == 1 ? kInf : range(rng));
      }
      const Pose2 pose{x(rng), y(rng), yaw(rng)};
      map.Integrate(pose, scan);
      PlainIntegrate(plain, g, params, pose, scan);
      const std::vector<int64_t> taken = map.TakeNewlyKnown();
      newly_known.insert(newly_known.end(), taken.begin(), taken.end());
    }
    for (int64_t i = 0; i < g.cell_count(); ++i) {
      const Cell c = g.CellAt(i);
      ASSERT_EQ(map.IsKnown(c), plain.observed[i] != 0) << i;
      ASSERT_EQ(map.LogOddsAt(c), plain.log_odds[i]) << i;  // bit for bit
    }
    EXPECT_EQ(newly_known, plain.first_touched);
  }
}

}  // namespace
}  // namespace vorex
