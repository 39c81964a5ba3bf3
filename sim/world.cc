#include "sim/world.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <deque>
#include <limits>
#include <numbers>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <stdexcept>
#include <utility>

#include "core/grid_search.h"
#include "core/map_io.h"

namespace vorex {
namespace {

constexpr double kBuiltinResolution = 0.1;  // [m/cell]

// Portable seeded draws: std:: distributions differ between standard libraries, and a world
// must be the same everywhere for the same seed.
double Uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }
double UniformReal(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * Uniform01(rng);
}
// An integer in [lo, hi] (hi >= lo).
int UniformInt(std::mt19937_64& rng, int lo, int hi) {
  return lo + static_cast<int>(rng() % static_cast<uint64_t>(hi - lo + 1));
}

// A rectangle of cells [x0, x1) x [y0, y1).
struct CellRect {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  int width() const { return x1 - x0; }
  int height() const { return y1 - y0; }
  bool Intersects(const CellRect& o) const {
    return x0 < o.x1 && o.x0 < x1 && y0 < o.y1 && o.y0 < y1;
  }
  CellRect Grown(int margin) const { return {x0 - margin, y0 - margin, x1 + margin, y1 + margin}; }
};

// The drawing helper for built-in worlds: axis-aligned rectangles on a grid at
// kBuiltinResolution with origin (0, 0). Metre coordinates snap to the nearest cell border.
class Canvas {
 public:
  Canvas(double width_m, double height_m, int8_t fill)
      : geometry_(Sized(width_m, height_m)), grid_(geometry_, fill) {}

  // Sets the cells of [x0, x1) x [y0, y1) (clipped to the grid) to "value".
  void FillCells(CellRect r, int8_t value) {
    for (int y = std::max(r.y0, 0); y < std::min(r.y1, geometry_.height()); ++y) {
      for (int x = std::max(r.x0, 0); x < std::min(r.x1, geometry_.width()); ++x) {
        grid_.Set({x, y}, value);
      }
    }
  }
  // Rectangle [x0, x1] x [y0, y1] [m].
  void Box(double x0, double y0, double x1, double y1) { Fill(x0, y0, x1, y1, kOccupied); }
  void Clear(double x0, double y0, double x1, double y1) { Fill(x0, y0, x1, y1, kFree); }
  // Closed outer walls of "thickness" [m] around a free interior.
  void OuterWalls(double thickness) {
    const int t = geometry_.RoundCells(thickness);
    const int w = geometry_.width(), h = geometry_.height();
    FillCells({0, 0, w, t}, kOccupied);
    FillCells({0, h - t, w, h}, kOccupied);
    FillCells({0, 0, t, h}, kOccupied);
    FillCells({w - t, 0, w, h}, kOccupied);
  }

  const OccupancyGrid& grid() const { return grid_; }

 private:
  // The built-in grid of "width_m" x "height_m" [m], each rounded to whole cells.
  static GridGeometry Sized(double width_m, double height_m) {
    const GridGeometry lines(kBuiltinResolution, {0.0, 0.0}, {});
    return {
        kBuiltinResolution, {0.0, 0.0}, {lines.RoundCells(width_m), lines.RoundCells(height_m)}};
  }
  void Fill(double x0, double y0, double x1, double y1, int8_t value) {
    const CellBox b = geometry_.BoxBetweenBorders({std::min(x0, x1), std::min(y0, y1)},
                                                  {std::max(x0, x1), std::max(y0, y1)});
    FillCells({b.x0, b.y0, b.x1, b.y1}, value);
  }

  GridGeometry geometry_;
  OccupancyGrid grid_;
};

// World I: 20 m x 20 m of hallways 1.2-1.8 m wide, carved out of solid building, with side
// rooms, a lab, and dead-end corridors. Walls between carved spaces are >= 0.2 m.
OccupancyGrid CorridorWorld() {
  Canvas c(20.0, 20.0, kOccupied);
  // Hallways.
  c.Clear(1.0, 1.0, 19.0, 2.4);     // south hallway, 1.4 m
  c.Clear(1.0, 9.3, 19.0, 10.9);    // middle hallway, 1.6 m
  c.Clear(1.0, 17.0, 15.4, 18.2);   // north hallway, 1.2 m
  c.Clear(1.0, 1.0, 2.4, 18.2);     // west hallway, 1.4 m
  c.Clear(9.3, 2.4, 10.7, 9.3);     // central link, 1.4 m
  c.Clear(13.6, 10.9, 15.4, 17.0);  // east link, 1.8 m
  c.Clear(17.6, 2.4, 19.0, 9.3);    // east hallway, 1.4 m
  c.Clear(17.6, 10.9, 19.0, 16.0);  // dead end to the north-east, 1.4 m
  c.Clear(5.6, 10.9, 6.8, 15.0);    // narrow dead end, 1.2 m
  c.Clear(19.0, 4.0, 19.6, 6.0);    // a niche in the east wall
  // South-west block: four offices.
  c.Clear(2.6, 2.6, 5.8, 5.8);
  c.Clear(3.6, 2.4, 4.5, 2.6);  // door to the south hallway
  c.Clear(2.6, 6.0, 5.8, 9.1);
  c.Clear(2.4, 7.0, 2.6, 7.9);  // door to the west hallway
  c.Clear(3.6, 5.8, 4.5, 6.0);  // door between the two west offices
  c.Clear(6.0, 2.6, 9.1, 5.8);
  c.Clear(9.1, 3.6, 9.3, 4.5);  // door to the central link
  c.Clear(6.0, 6.0, 9.1, 9.1);
  c.Clear(7.0, 9.1, 7.9, 9.3);  // door to the middle hallway
  // South-east block: a lab with a partition.
  c.Clear(10.9, 2.6, 17.4, 9.1);
  c.Clear(10.7, 7.0, 10.9, 8.0);  // door to the central link
  c.Clear(15.0, 2.4, 16.0, 2.6);  // door to the south hallway
  c.Box(14.0, 2.6, 14.2, 7.0);    // partition
  c.Box(11.6, 4.0, 13.0, 4.8);    // benches
  c.Box(15.2, 5.0, 16.6, 5.8);
  // North-west: two rooms off the west hallway.
  c.Clear(2.6, 11.1, 5.4, 13.9);
  c.Clear(2.4, 12.0, 2.6, 12.9);  // door to the west hallway
  c.Clear(2.6, 14.1, 5.4, 16.8);
  c.Clear(3.5, 16.8, 4.4, 17.0);  // door to the north hallway
  // North-centre: a long room and two smaller ones.
  c.Clear(7.0, 11.1, 10.1, 16.8);
  c.Clear(6.8, 13.0, 7.0, 13.9);  // door to the narrow dead end
  c.Clear(10.3, 11.1, 13.4, 13.8);
  c.Clear(13.4, 12.0, 13.6, 12.9);  // door to the east link
  c.Clear(10.3, 14.0, 13.4, 16.8);
  c.Clear(11.5, 16.8, 12.4, 17.0);  // door to the north hallway
  // North-east: a narrow store room and a corner room.
  c.Clear(15.6, 11.1, 17.4, 15.8);
  c.Clear(17.4, 14.5, 17.6, 15.4);  // door to the north-east dead end
  c.Clear(15.6, 16.2, 19.0, 19.0);
  c.Clear(15.4, 17.1, 15.6, 18.0);  // door at the end of the north hallway
  return c.grid();
}

// World II: a 40 m x 40 m hall: warehouse shelving, a pillar field, exhibition booths and
// counters, split into zones by a few partition walls with wide openings.
OccupancyGrid HallWorld() {
  Canvas c(40.0, 40.0, kFree);
  c.OuterWalls(0.3);
  // Partitions.
  c.Box(19.9, 0.3, 20.1, 12.0);
  c.Box(19.9, 15.0, 20.1, 27.0);
  c.Box(0.3, 27.9, 9.0, 28.1);
  c.Box(12.0, 27.9, 26.0, 28.1);
  c.Box(30.0, 27.9, 34.0, 28.1);
  // Warehouse shelving in the south-west: 0.6 m racks, 2 m aisles.
  for (int i = 0; i < 6; ++i) {
    const double x = 2.5 + 2.6 * i;
    c.Box(x, 2.5, x + 0.6, 10.5);
  }
  // Cross racks further north, with a gap in the middle.
  for (int j = 0; j < 3; ++j) {
    const double y = 14.0 + 2.6 * j;
    c.Box(2.5, y, 8.5, y + 0.6);
    c.Box(11.0, y, 17.5, y + 0.6);
  }
  // Pallets.
  c.Box(3.0, 23.0, 4.2, 24.2);
  c.Box(6.0, 23.5, 7.2, 24.7);
  c.Box(13.0, 23.0, 15.4, 24.2);
  // Pillar field in the east half.
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 6; ++j) {
      const double x = 24.0 + 4.0 * i, y = 3.5 + 4.0 * j;
      c.Box(x, y, x + 0.6, y + 0.6);
    }
  }
  // Counters between the pillars.
  c.Box(25.5, 9.0, 27.0, 10.2);
  c.Box(33.0, 17.0, 34.2, 19.8);
  c.Box(29.5, 21.5, 31.5, 22.3);
  // Exhibition booths in the north: three-walled, open to the south.
  for (int i = 0; i < 7; ++i) {
    const double x = 2.0 + 5.2 * i;
    c.Box(x, 36.0, x + 3.0, 36.2);        // back
    c.Box(x, 33.6, x + 0.2, 36.2);        // west side
    c.Box(x + 2.8, 33.6, x + 3.0, 36.2);  // east side
  }
  // A row of round-table stand-ins in front of the booths.
  for (int i = 0; i < 6; ++i) {
    const double x = 4.8 + 5.2 * i;
    c.Box(x, 30.5, x + 1.0, 31.5);
  }
  return c.grid();
}

// World III: a 12 m x 17 m office floor: a lobby, a main corridor and a cross corridor, and
// eleven rooms, several reachable only through another room, with desks and cabinets.
OccupancyGrid OfficeWorld() {
  Canvas c(12.0, 17.0, kOccupied);
  c.Clear(3.0, 0.2, 9.0, 2.8);     // lobby
  c.Clear(5.0, 2.8, 6.4, 13.0);    // main corridor, 1.4 m
  c.Clear(0.2, 13.0, 11.8, 14.4);  // cross corridor, 1.4 m
  // West side.
  c.Clear(0.2, 0.2, 2.8, 2.8);  // reception office
  c.Clear(2.8, 1.0, 3.0, 1.9);  // door to the lobby
  c.Clear(0.2, 3.0, 4.8, 5.8);
  c.Clear(4.8, 4.0, 5.0, 4.9);  // door to the corridor
  c.Clear(0.2, 6.0, 4.8, 8.8);
  c.Clear(4.8, 7.0, 5.0, 7.9);  // door to the corridor
  c.Clear(1.0, 5.8, 1.9, 6.0);  // door between the two rooms
  c.Clear(0.2, 9.0, 4.8, 12.8);
  c.Clear(1.4, 12.8, 2.3, 13.0);  // door to the cross corridor
  c.Clear(3.0, 8.8, 3.9, 9.0);    // door from the room below
  // East side.
  c.Clear(9.2, 0.2, 11.8, 2.8);  // server room
  c.Clear(9.0, 1.0, 9.2, 1.9);   // door to the lobby
  c.Clear(6.6, 3.0, 11.8, 6.4);  // open-plan office
  c.Clear(6.4, 3.6, 6.6, 4.5);   // door to the corridor
  c.Clear(6.4, 5.2, 6.6, 6.1);   // second door
  c.Clear(6.6, 6.6, 9.0, 9.6);
  c.Clear(6.4, 7.6, 6.6, 8.5);   // door to the corridor
  c.Clear(9.2, 6.6, 11.8, 9.6);  // inner office, reached through its neighbour
  c.Clear(9.0, 7.6, 9.2, 8.5);
  c.Clear(6.6, 9.8, 11.8, 12.8);    // meeting room
  c.Clear(6.4, 10.6, 6.6, 11.5);    // door to the corridor
  c.Clear(10.0, 12.8, 10.9, 13.0);  // door to the cross corridor
  // North side.
  c.Clear(0.2, 14.6, 3.8, 16.8);
  c.Clear(1.5, 14.4, 2.4, 14.6);
  c.Clear(4.0, 14.6, 7.8, 16.8);
  c.Clear(5.4, 14.4, 6.3, 14.6);
  c.Clear(8.0, 14.6, 11.8, 16.8);
  c.Clear(9.4, 14.4, 10.3, 14.6);
  c.Clear(7.8, 15.6, 8.0, 16.4);  // door between the two north-east rooms
  // Furniture.
  c.Box(0.6, 3.6, 2.2, 4.4);  // desks
  c.Box(0.6, 10.0, 1.4, 11.6);
  c.Box(2.6, 10.4, 3.4, 11.8);
  c.Box(7.4, 4.2, 8.2, 5.8);
  c.Box(9.4, 4.2, 10.2, 5.8);
  c.Box(11.2, 3.2, 11.8, 4.4);   // cabinet
  c.Box(8.0, 10.6, 10.4, 11.8);  // meeting table
  c.Box(0.2, 15.8, 1.0, 16.8);   // shelves
  c.Box(10.6, 1.0, 11.8, 2.2);   // server racks
  return c.grid();
}

// A procedural building: BSP rooms separated by 0.2 m walls with doors, some splits turned into
// corridors, and clutter inside rooms. Connected by construction: every split wall gets a door
// and no later wall may end in an existing door.
class RandomBuilding {
 public:
  explicit RandomBuilding(uint64_t seed) : rng_(seed) {}

  OccupancyGrid Build() {
    const double width = std::round(UniformReal(rng_, 12.0, 40.0));
    const double height = std::round(UniformReal(rng_, 12.0, 40.0));
    Canvas canvas(width, height, kFree);
    canvas_ = &canvas;
    const int t = kWall;
    canvas.OuterWalls(canvas.grid().geometry().LengthOf(t));
    Split({t, t, canvas.grid().geometry().width() - t, canvas.grid().geometry().height() - t}, 0);
    for (const CellRect& d : doors_) canvas.FillCells(d, kFree);
    for (const CellRect& room : rooms_) Clutter(room);
    canvas_ = nullptr;
    return canvas.grid();
  }

 private:
  static constexpr int kWall = 2;        // [cells], 0.2 m
  static constexpr int kMinRoom = 30;    // [cells], 3 m
  static constexpr int kMaxRoom = 80;    // [cells], a room may stay whole below 8 m
  static constexpr int kDoorMargin = 3;  // [cells] kept between a door and a wall end

  // Splits the free rectangle "r" (bounded by walls) into rooms.
  void Split(CellRect r, int depth) {
    const bool can_x = r.width() >= 2 * kMinRoom + kWall;
    const bool can_y = r.height() >= 2 * kMinRoom + kWall;
    const bool small = r.width() <= kMaxRoom && r.height() <= kMaxRoom;
    if ((!can_x && !can_y) || (small && Uniform01(rng_) < 0.3)) {
      rooms_.push_back(r);
      return;
    }
    // Split across the longer side (a vertical wall when splitting along x).
    bool along_x = can_x && (!can_y || r.width() > r.height() ||
                             (r.width() == r.height() && Uniform01(rng_) < 0.5));
    const int length = along_x ? r.width() : r.height();
    const int corridor = UniformInt(rng_, 12, 20);
    const bool make_corridor =
        depth < 3 && length >= 2 * kMinRoom + corridor + 2 * kWall && Uniform01(rng_) < 0.45;
    for (int attempt = 0; attempt < 12; ++attempt) {
      if (make_corridor) {
        const int span = corridor + 2 * kWall;
        const int p = UniformInt(rng_, kMinRoom, length - kMinRoom - span);
        const CellRect wall_a = Band(r, along_x, p, kWall);
        const CellRect wall_b = Band(r, along_x, p + kWall + corridor, kWall);
        if (HitsDoor(wall_a) || HitsDoor(wall_b)) continue;
        Wall(wall_a, along_x);
        Wall(wall_b, along_x);
        auto [low, high] = Halves(r, along_x, p, span);
        Split(low, depth + 1);
        Split(high, depth + 1);
        return;
      }
      const int p = UniformInt(rng_, kMinRoom, length - kMinRoom - kWall);
      const CellRect wall = Band(r, along_x, p, kWall);
      if (HitsDoor(wall)) continue;
      Wall(wall, along_x);
      auto [low, high] = Halves(r, along_x, p, kWall);
      Split(low, depth + 1);
      Split(high, depth + 1);
      return;
    }
    rooms_.push_back(r);
  }

  // The band of "r" from offset "p" of thickness "t" [cells] across the split axis.
  static CellRect Band(CellRect r, bool along_x, int p, int t) {
    return along_x ? CellRect{r.x0 + p, r.y0, r.x0 + p + t, r.y1}
                   : CellRect{r.x0, r.y0 + p, r.x1, r.y0 + p + t};
  }
  static std::pair<CellRect, CellRect> Halves(CellRect r, bool along_x, int p, int span) {
    if (along_x) return {{r.x0, r.y0, r.x0 + p, r.y1}, {r.x0 + p + span, r.y0, r.x1, r.y1}};
    return {{r.x0, r.y0, r.x1, r.y0 + p}, {r.x0, r.y0 + p + span, r.x1, r.y1}};
  }
  // True when "wall", extended to touch the walls it ends at, would cut into a door.
  bool HitsDoor(CellRect wall) const {
    const CellRect probe = wall.Grown(kDoorMargin);
    return std::any_of(doors_.begin(), doors_.end(),
                       [&](const CellRect& d) { return d.Intersects(probe); });
  }
  // Draws "wall" and gives it one door per ~7 m of length, 0.9-1.2 m wide.
  void Wall(CellRect wall, bool vertical) {
    canvas_->FillCells(wall, kOccupied);
    const int length = vertical ? wall.height() : wall.width();
    const int doors = std::max(1, length / 70);
    const int slot = length / doors;
    for (int i = 0; i < doors; ++i) {
      const int width = UniformInt(rng_, 9, 12);
      const int lo = i * slot + kDoorMargin;
      const int hi = (i + 1) * slot - kDoorMargin - width;
      const int at = hi > lo ? UniformInt(rng_, lo, hi) : lo;
      doors_.push_back(vertical ? CellRect{wall.x0, wall.y0 + at, wall.x1, wall.y0 + at + width}
                                : CellRect{wall.x0 + at, wall.y0, wall.x0 + at + width, wall.y1});
    }
  }
  // Up to three boxes 0.3-1.2 m, each >= 0.8 m from the room's walls and from each other, so
  // the room stays connected and its doorways clear.
  void Clutter(CellRect room) {
    constexpr int kGap = 8;  // [cells], 0.8 m
    std::vector<CellRect> placed;
    const int count = UniformInt(rng_, 0, 3);
    for (int i = 0; i < count; ++i) {
      const int w = UniformInt(rng_, 3, 12), h = UniformInt(rng_, 3, 12);
      const int x_hi = room.x1 - kGap - w, y_hi = room.y1 - kGap - h;
      if (x_hi < room.x0 + kGap || y_hi < room.y0 + kGap) continue;
      const int x = UniformInt(rng_, room.x0 + kGap, x_hi);
      const int y = UniformInt(rng_, room.y0 + kGap, y_hi);
      const CellRect box{x, y, x + w, y + h};
      const bool crowded = std::any_of(placed.begin(), placed.end(), [&](const CellRect& o) {
        return o.Grown(kGap).Intersects(box);
      });
      if (crowded) continue;
      placed.push_back(box);
      canvas_->FillCells(box, kOccupied);
    }
  }

  std::mt19937_64 rng_;
  Canvas* canvas_ = nullptr;
  std::vector<CellRect> doors_;
  std::vector<CellRect> rooms_;  // leaf rooms, to be cluttered; corridors stay clear
};

[[noreturn]] void ThrowUnknownWorld(std::string_view spec, std::string_view why) {
  throw std::invalid_argument("unknown world '" + std::string(spec) + "'" + std::string(why) +
                              "; valid: corridor, hall, office, random:SEED (SEED an unsigned "
                              "integer), or a map file ending in .yaml");
}

}  // namespace

World::World(std::string name, const OccupancyGrid& map)
    : name_(std::move(name)),
      truth_(map.geometry(), kOccupied),
      inverse_resolution_(1.0 / map.geometry().resolution()) {
  const GridGeometry& g = map.geometry();
  const int w = g.width(), h = g.height();
  // Padded by one obstacle cell on every side: the outside of the grid is an obstacle.
  cv::Mat free_mask(h + 2, w + 2, CV_8UC1, cv::Scalar(0));
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (map.IsFree({x, y})) {
        truth_.Set({x, y}, kFree);
        free_mask.at<uint8_t>(y + 1, x + 1) = 255;
        ++free_cells_;
      }
    }
  }
  cv::Mat distance;
  cv::distanceTransform(free_mask, distance, cv::DIST_L2, cv::DIST_MASK_PRECISE, CV_32F);
  centre_distance_.resize(static_cast<size_t>(g.cell_count()));
  const float res = static_cast<float>(g.resolution());
  for (int y = 0; y < h; ++y) {
    const float* row = distance.ptr<float>(y + 1);
    for (int x = 0; x < w; ++x) centre_distance_[g.IndexOf({x, y})] = row[x + 1] * res;
  }
}

double World::FreeArea() const { return geometry().AreaOf(free_cells_); }

double World::ExactClearance(Point2 p, double search_radius) const {
  const GridGeometry& g = geometry();
  const double half = g.LengthOf(0.5);
  // One cell of slack on each side: a square whose edge is exactly "search_radius" away.
  const CellBox box = g.UnboundedBoxAround(p, search_radius).Grown(1);
  double best_sq = search_radius * search_radius;
  for (int y = box.y0; y < box.y1; ++y) {
    const double dy = std::max(std::abs(p.y - g.CenterOf({box.x0, y}).y) - half, 0.0);
    const double dy_sq = dy * dy;
    if (dy_sq >= best_sq) continue;
    for (int x = box.x0; x < box.x1; ++x) {
      if (!IsObstacle({x, y})) continue;
      const double dx = std::max(std::abs(p.x - g.CenterOf({x, y}).x) - half, 0.0);
      best_sq = std::min(best_sq, dx * dx + dy_sq);
    }
  }
  return std::sqrt(best_sq);
}

double World::ClearanceLowerBound(Point2 p) const {
  // The hot path of the LiDAR: plain arithmetic instead of CellOf and hypot.
  const GridGeometry& g = geometry();
  const double u = (p.x - g.origin().x) * inverse_resolution_;
  const double v = (p.y - g.origin().y) * inverse_resolution_;
  if (!(u >= 0.0 && v >= 0.0 && u < g.width() && v < g.height())) return 0.0;
  const int x = static_cast<int>(u), y = static_cast<int>(v);
  const double du = u - x - 0.5, dv = v - y - 0.5;  // [cells], offset from the cell centre
  const double offset = g.LengthOf(std::sqrt(du * du + dv * dv));
  const double bound = CentreDistance(int64_t{y} * g.width() + x) - offset -
                       g.resolution() * std::numbers::sqrt2 / 2.0;
  return std::max(bound, 0.0);
}

double World::ClearanceAt(Point2 p) const {
  const std::optional<Cell> cell = geometry().CellOf(p);
  if (!cell || IsObstacle(*cell)) return 0.0;
  const double res = geometry().resolution();
  const double offset = Distance(p, geometry().CenterOf(*cell));
  const double centre = CentreDistance(geometry().IndexOf(*cell));
  // Every obstacle square is at least this far from "p" (a square lies within res / sqrt(2)
  // of its centre).
  const double lower = centre - offset - res * std::numbers::sqrt2 / 2.0;
  if (lower >= kExactClearance) return lower;
  // The nearest obstacle centre to the cell centre is within centre + offset of "p".
  return ExactClearance(p, centre + offset);
}

bool World::IsFreeDisc(Point2 centre, double radius) const {
  const std::optional<Cell> cell = geometry().CellOf(centre);
  if (!cell || IsObstacle(*cell)) return false;
  if (radius <= 0.0) return true;
  const double res = geometry().resolution();
  const double offset = Distance(centre, geometry().CenterOf(*cell));
  const double d = CentreDistance(geometry().IndexOf(*cell));
  if (d - offset - res * std::numbers::sqrt2 / 2.0 >= radius) return true;
  // Some obstacle square is nearer than its centre, which is nearer than d + offset.
  if (d + offset - geometry().LengthOf(0.5) < radius) return false;
  return ExactClearance(centre, radius) >= radius;
}

std::vector<Pose2> World::SampleStarts(int n, double robot_radius, uint64_t seed,
                                       double team_spread) const {
  if (n < 0) throw std::invalid_argument("SampleStarts: negative robot count");
  if (n == 0) return {};
  const GridGeometry& g = geometry();
  const int64_t cells = g.cell_count();
  // Cells whose centre a robot disc can occupy, and their 4-connected components.
  std::vector<int32_t> component(static_cast<size_t>(cells), -1);
  std::vector<uint8_t> drivable(static_cast<size_t>(cells), 0);
  for (int64_t i = 0; i < cells; ++i) {
    drivable[i] = IsFreeDisc(g.CenterOf(g.CellAt(i)), robot_radius) ? 1 : 0;
  }
  int32_t best_component = -1;
  int64_t best_size = 0;
  int32_t next_id = 0;
  std::vector<int64_t> queue;
  for (int64_t start = 0; start < cells; ++start) {
    if (!drivable[start] || component[start] >= 0) continue;
    const int32_t id = next_id++;
    component[start] = id;
    queue.assign(1, start);
    grid_search::FloodFill(g.size(), queue, [&](int64_t, int64_t j) {
      if (!drivable[j] || component[j] >= 0) return false;
      component[j] = id;
      return true;
    });
    const int64_t size = static_cast<int64_t>(queue.size());
    if (size > best_size) {
      best_size = size;
      best_component = id;
    }
  }
  const double clearance = robot_radius + kStartMargin;
  std::vector<int64_t> roomy;
  for (int64_t i = 0; i < cells; ++i) {
    if (component[i] == best_component && best_component >= 0 &&
        IsFreeDisc(g.CenterOf(g.CellAt(i)), clearance)) {
      roomy.push_back(i);
    }
  }
  std::mt19937_64 rng(seed);
  // A seeded point inside cell "i" with the start clearance, if the draw finds one.
  const auto jittered = [&](int64_t i) -> std::optional<Point2> {
    const Point2 c = g.CenterOf(g.CellAt(i));
    const Point2 p{c.x + g.LengthOf(UniformReal(rng, -0.49, 0.49)),
                   c.y + g.LengthOf(UniformReal(rng, -0.49, 0.49))};
    if (IsFreeDisc(p, clearance)) return p;
    if (IsFreeDisc(c, clearance)) return c;
    return std::nullopt;
  };
  std::vector<int32_t> steps(static_cast<size_t>(cells), -1);
  std::vector<int64_t> reached;
  constexpr int kTeamAttempts = 100;
  // A team that does not fit within kTeamSpread (a large fleet) gets twice the spread, up to
  // kMaxSpreadDoublings times; a team that fits is drawn exactly as before.
  constexpr int kMaxSpreadDoublings = 3;
  double spread = team_spread;
  for (int doubling = 0; doubling <= kMaxSpreadDoublings; ++doubling, spread *= 2.0) {
    const int spread_steps = g.FloorCells(spread);
    for (int attempt = 0; attempt < kTeamAttempts && !roomy.empty(); ++attempt) {
      const int64_t first_cell = roomy[rng() % roomy.size()];
      const std::optional<Point2> first = jittered(first_cell);
      if (!first) continue;
      // Breadth-first search within the component: 4-connected paths of at most kTeamSpread.
      for (int64_t i : reached) steps[i] = -1;  // the previous attempt's marks
      reached.assign(1, first_cell);
      steps[first_cell] = 0;
      grid_search::FloodFill(
          g.size(), reached,
          [&](int64_t i, int64_t j) {
            if (steps[i] >= spread_steps || component[j] != best_component || steps[j] >= 0) {
              return false;
            }
            steps[j] = steps[i] + 1;
            return true;
          },
          grid_search::kFourNeighboursWestFirst);
      std::vector<int64_t> nearby;
      for (int64_t i : reached) {
        if (IsFreeDisc(g.CenterOf(g.CellAt(i)), clearance)) nearby.push_back(i);
      }
      std::vector<Point2> team{*first};
      for (int tries = 0; tries < 50 * n && static_cast<int>(team.size()) < n; ++tries) {
        const std::optional<Point2> p = jittered(nearby[rng() % nearby.size()]);
        if (!p) continue;
        const bool spaced = std::all_of(team.begin(), team.end(),
                                        [&](Point2 q) { return Distance(*p, q) >= kStartSpacing; });
        if (spaced) team.push_back(*p);
      }
      if (static_cast<int>(team.size()) < n) continue;
      std::vector<Pose2> starts;
      for (Point2 p : team) {
        starts.push_back(
            {p.x, p.y, NormalizeAngle(UniformReal(rng, -std::numbers::pi, std::numbers::pi))});
      }
      return starts;
    }
  }
  throw std::runtime_error("world '" + name_ + "': no room for " + std::to_string(n) +
                           " robots of radius " + std::to_string(robot_radius) + " m within " +
                           std::to_string(team_spread * (1 << kMaxSpreadDoublings)) +
                           " m of each other");
}

World MakeWorld(std::string_view spec) {
  const std::string name(spec);
  if (spec == "corridor") return World(name, CorridorWorld());
  if (spec == "hall") return World(name, HallWorld());
  if (spec == "office") return World(name, OfficeWorld());
  constexpr std::string_view kRandom = "random:";
  if (spec.starts_with(kRandom)) {
    const std::string_view digits = spec.substr(kRandom.size());
    uint64_t seed = 0;
    const auto [end, error] = std::from_chars(digits.data(), digits.data() + digits.size(), seed);
    if (digits.empty() || error != std::errc() || end != digits.data() + digits.size()) {
      ThrowUnknownWorld(spec, ": SEED must be an unsigned 64-bit integer");
    }
    return World(name, RandomBuilding(seed).Build());
  }
  if (spec.ends_with(".yaml")) return World(name, LoadMap(std::filesystem::path(name)).grid);
  ThrowUnknownWorld(spec, "");
}

std::vector<std::string> BuiltinWorldNames() { return {"corridor", "hall", "office"}; }

}  // namespace vorex
