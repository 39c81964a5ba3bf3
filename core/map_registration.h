#pragma once
// Map registration (issue 14): the rigid transform that lays a robot's own occupancy map, built
// in its own odom frame, onto a reference map (the merged map in "map"), found by a global
// search and accepted only when it can be verified. A wrong merge is worse than none.
//
// The search is a multi-resolution correlative matcher with branch and bound (Olson, "Real-time
// correlative scan matching", ICRA 2009; the precomputed max-grids of Hess et al., "Real-time
// loop closure in 2D LIDAR SLAM", ICRA 2016): the robot map's occupied cells, pooled to
// "search_resolution", are scored against a likelihood field of the reference's obstacles
// (exp(-d^2 / 2), d the distance to the nearest obstacle in search cells) over every rotation
// (steps that move the farthest point by one search cell) and every translation that puts the
// robot map's centroid inside the reference. Best first: a node's bound, the points' sum over
// the max of the field in the node's translation window, is never below the score of any
// translation in it, so the first leaf taken is the best pose of the grid. It is then refined
// at the reference's own resolution around that pose.
//
// Verification, all of which must hold for "accepted":
//  - the best score reaches "min_score" (the mean match of the points, in [0, 1]);
//  - no distinct hypothesis (further than "distinct_translation" or "distinct_rotation" from the
//    best) scores above "max_second_ratio" of the best: a second search, pruned at that ratio,
//    looks for one (a symmetric room, a featureless corridor have one);
//  - the cells known in both maps agree: a free cell of the robot's map on an obstacle of the
//    reference, or an obstacle of it on reference free space away from any obstacle, is a
//    conflict, and at least "min_agreement" of at least "min_overlap_cells" overlapping cells
//    must not be.
// Deterministic: the same maps give the same result.

#include <cstdint>
#include <string>

#include "core/occupancy_grid.h"
#include "core/pose.h"

namespace vorex {

struct RegistrationParams {
  double search_resolution = 0.1;  // [m] cell of the global search (a multiple of the map's)
  int max_points = 2000;           // the robot map's obstacle cells matched, at most
  int min_points = 60;             // fewer (a robot that has seen too little): not accepted
  double min_score = 0.45;         // [0, 1] the best pose's mean match
  double max_second_ratio = 0.9;   // a distinct hypothesis above this share of the best: ambiguous
  double distinct_translation = 1.0;  // [m]
  double distinct_rotation = 0.35;    // [rad]
  double min_agreement = 0.9;         // [0, 1] of the cells known in both maps
  int64_t min_overlap_cells = 400;
  int64_t max_nodes = 3'000'000;  // branch-and-bound nodes of one search; beyond: not accepted
};

struct RegistrationResult {
  bool accepted = false;
  // Why it was not accepted, naming the check ("ambiguous: ..."); empty when accepted.
  std::string reason;
  // The reference frame <- the robot map's frame: Apply(transform, p_robot) = p_reference. Set
  // to the best pose found whenever the search ran, accepted or not.
  Pose2 transform;
  double score = 0.0;  // [0, 1] the best pose's mean match (at the reference resolution)
  // [0, 1] the best distinct hypothesis' score on the search grid (an upper bound of it when the
  // search ran out of nodes); 0 when none reaches max_second_ratio of the best (the second
  // search is pruned there).
  double second_score = 0.0;
  double best_search_score = 0.0;  // [0, 1] the best pose's on the search grid
  double agreement = 0.0;          // [0, 1]
  int64_t overlap_cells = 0;
  int points = 0;     // obstacle cells matched
  int64_t nodes = 0;  // branch-and-bound nodes taken, both searches
};

// "reference" and "local" may have any geometry and resolution; the search runs at
// max(search_resolution, reference resolution) rounded to a multiple of the reference's.
RegistrationResult RegisterMaps(const OccupancyGrid& reference, const OccupancyGrid& local,
                                const RegistrationParams& params = {});

// Tracks a transform already accepted: the best pose within "translation_window" [m] and
// "rotation_window" [rad] of "initial" at the reference's resolution (no global search, so no
// ambiguity check), then the agreement. "accepted" when there is overlap enough, the maps
// agree (min_agreement) and the score reaches min_score; else "reason" names the check that
// failed. What keeps an estimate up to date as odometry drifts, and what tells that later
// scans contradict it. Its "best_search_score" is the score at "initial" itself.
RegistrationResult RefineRegistration(const OccupancyGrid& reference, const OccupancyGrid& local,
                                      const Pose2& initial, const RegistrationParams& params = {},
                                      double translation_window = 0.3,
                                      double rotation_window = 0.05);

}  // namespace vorex
