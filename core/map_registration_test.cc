#include "core/map_registration.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

namespace vorex {
namespace {

// A fully known map of "w" x "h" metres at "res": free inside a closed outer wall, with
// "boxes" random obstacles (deterministic in "seed").
OccupancyGrid Building(double w, double h, double res, int boxes, uint64_t seed) {
  const GridGeometry g(
      res, {0.0, 0.0},
      {static_cast<int>(std::lround(w / res)), static_cast<int>(std::lround(h / res))});
  OccupancyGrid map(g, kFree);
  const int wall = std::max(1, static_cast<int>(std::lround(0.2 / res)));
  for (int y = 0; y < g.height(); ++y) {
    for (int x = 0; x < g.width(); ++x) {
      if (x < wall || y < wall || x >= g.width() - wall || y >= g.height() - wall) {
        map.Set({x, y}, kOccupied);
      }
    }
  }
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ux(0.5, w - 1.5), uy(0.5, h - 1.5), us(0.2, 1.2);
  for (int b = 0; b < boxes; ++b) {
    const double x0 = ux(rng), y0 = uy(rng), sx = us(rng), sy = us(rng);
    for (int y = g.CellOf({x0, y0})->y; y <= g.CellOf({x0 + sx, y0 + sy})->y; ++y) {
      for (int x = g.CellOf({x0, y0})->x; x <= g.CellOf({x0 + sx, y0 + sy})->x; ++x) {
        map.Set({x, y}, kOccupied);
      }
    }
  }
  return map;
}

// What a robot whose odom frame is "map_from_odom" knows of "truth" within "radius" [m] of
// "centre" (a map point): a map in its odom frame, unknown elsewhere.
OccupancyGrid SeenInOdom(const OccupancyGrid& truth, const Pose2& map_from_odom, Point2 centre,
                         double radius) {
  const double res = truth.geometry().resolution();
  const Point2 c = Apply(Inverse(map_from_odom), centre);
  const int n = static_cast<int>(std::ceil(2.0 * radius / res)) + 4;
  const GridGeometry g(res, {c.x - n * res / 2, c.y - n * res / 2}, {n, n});
  OccupancyGrid local(g);
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) {
      const Point2 p = Apply(map_from_odom, g.CenterOf({x, y}));
      if (Distance(p, centre) > radius) continue;
      const std::optional<Cell> cell = truth.geometry().CellOf(p);
      if (cell) local.Set({x, y}, truth.At(*cell));
    }
  }
  return local;
}

void ExpectRecovered(const RegistrationResult& r, const Pose2& truth) {
  EXPECT_TRUE(r.accepted) << r.reason;
  EXPECT_LT(std::hypot(r.transform.x - truth.x, r.transform.y - truth.y), 0.1)
      << r.transform.x << " " << r.transform.y << " vs " << truth.x << " " << truth.y;
  EXPECT_LT(std::abs(NormalizeAngle(r.transform.yaw - truth.yaw)), 2.0 * std::numbers::pi / 180)
      << r.transform.yaw << " vs " << truth.yaw;
}

TEST(MapRegistrationTest, RecoversKnownOffsetsAndRotationsOfAPartOfAClutteredBuilding) {
  const OccupancyGrid truth = Building(30.0, 20.0, 0.05, 40, 7);
  const Pose2 transforms[] = {
      {3.7, -2.2, 1.1}, {-12.0, 5.5, -2.9}, {0.4, 0.3, 0.05}, {25.0, 14.0, 3.0}};
  const Point2 centres[] = {{8.0, 6.0}, {20.0, 12.0}, {15.0, 10.0}, {5.0, 15.0}};
  for (int k = 0; k < 4; ++k) {
    SCOPED_TRACE(k);
    const OccupancyGrid local = SeenInOdom(truth, transforms[k], centres[k], 6.0);
    ExpectRecovered(RegisterMaps(truth, local), transforms[k]);
  }
}

TEST(MapRegistrationTest, AnEmptyRectangularRoomIsAmbiguous) {
  // 180 degrees turns the room onto itself: two equally good poses.
  const OccupancyGrid room = Building(10.0, 6.0, 0.05, 0, 1);
  const OccupancyGrid local = SeenInOdom(room, {2.0, 1.0, 0.7}, {5.0, 3.0}, 30.0);
  const RegistrationResult r = RegisterMaps(room, local);
  EXPECT_FALSE(r.accepted);
  EXPECT_NE(r.reason.find("ambiguous"), std::string::npos) << r.reason;
}

TEST(MapRegistrationTest, ASectionOfAFeaturelessCorridorIsAmbiguous) {
  const OccupancyGrid corridor = Building(40.0, 2.0, 0.05, 0, 1);
  const OccupancyGrid local = SeenInOdom(corridor, {-3.0, 4.0, 0.3}, {20.0, 1.0}, 4.0);
  const RegistrationResult r = RegisterMaps(corridor, local);
  EXPECT_FALSE(r.accepted);
  EXPECT_NE(r.reason.find("ambiguous"), std::string::npos) << r.reason;
}

TEST(MapRegistrationTest, AMapOfAnotherBuildingOrOfTooLittleIsNotAccepted) {
  const OccupancyGrid truth = Building(30.0, 20.0, 0.05, 40, 7);
  const OccupancyGrid other = Building(30.0, 20.0, 0.05, 40, 8);
  const RegistrationResult elsewhere =
      RegisterMaps(truth, SeenInOdom(other, {1.0, 2.0, 0.5}, {12.0, 9.0}, 6.0));
  EXPECT_FALSE(elsewhere.accepted) << "score " << elsewhere.score;
  const RegistrationResult little =
      RegisterMaps(truth, SeenInOdom(truth, {1.0, 2.0, 0.5}, {12.0, 9.0}, 0.4));
  EXPECT_FALSE(little.accepted);
  EXPECT_NE(little.reason.find("too little"), std::string::npos) << little.reason;
}

}  // namespace
}  // namespace vorex
