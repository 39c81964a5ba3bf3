#pragma once
// The candidate view of a decision round for the pointer policy (vrptr): for each asking robot,
// up to K frontier goals of MakeExplorationSnapshot, each described by features built from the
// merged map (never the ground truth), in no meaningful order. Robots are observed in ascending
// id order, and a robot's choice is recorded (Choose) before the next robot is observed, so a
// later robot sees the earlier robots' goals of this round. Plain C++: no torch.

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "policy/exploration_snapshot.h"
#include "policy/privileged_view.h"
#include "policy/strategy.h"
#include "policy/utility_strategy.h"

namespace vorex {

// Per candidate, in this order (each roughly in [-1, 3]):
//   0 path cost from the robot / 20 m           1 least path cost from another robot / 20 m
//   2 (own - other's least cost) / 20 m          3 in the robot's geodesic Voronoi cell (0/1)
//   4 visible unknown area / (pi 5^2 m^2)       5 frontier size [m] / 10 m
//   6 cos, 7 sin of the bearing in the robot's frame
//   8 straight-line distance / 20 m            9 distance to the nearest other robot's goal / 10 m
//  10 taken by another robot (0/1)             11 within 2 m of a failed target (0/1)
//  12 utility score (utility_strategy.h)        13 voronoi score (voronoi_strategy.h)
//  14 (path cost - the longest path cost of the goals given this round so far) / 20 m; 0 when
//     none was given yet (in a synchronous round the slowest robot sets the round's length)
//  15 distance to the robot's own past goals / 10 m
inline constexpr int kCandidateFeatures = 16;
// Per robot: the round / 50, the merged map's known share, the candidates / K, the known share
// the robot's last goal added (x 10), the episode time / 600 s, the other robots / 8.
inline constexpr int kRobotFeatures = 6;

struct CandidateOptions {
  int max_candidates = 32;  // K
  UtilityStrategyParams utility;
  double near_failed_radius = 2.0;  // [m], feature 11
};

// One robot's decision problem. Candidate slots are padded to K: slot k < count is real.
struct CandidateObservation {
  RobotId robot;
  size_t robot_index = 0;  // into DecisionContext::robots
  int count = 0;
  std::vector<float> features;        // K * kCandidateFeatures
  std::vector<float> robot_features;  // kRobotFeatures
  std::vector<float> prior;       // K: the utility score, minus 10 when taken (PickBest's order)
  std::vector<float> privileged;  // K: true gain / (pi 5^2) when a PrivilegedView was given
  std::vector<Point2> goals;      // count: the target each slot stands for [m]
  int utility_choice = -1;        // the slot UtilityStrategy would pick; -1 when count == 0
  int voronoi_choice = -1;        // the slot the voronoi rule would pick (in-cell first)
};

class CandidateRound {
 public:
  // "privileged" may be null (always, outside training); it, and the map, costmap and robots
  // "context" refers to, must outlive this object.
  CandidateRound(const DecisionContext& context, const CandidateOptions& options,
                 const PrivilegedView* privileged = nullptr);

  // The indices into context.robots of the robots that ask, ascending id.
  const std::vector<size_t>& asking() const { return asking_; }
  // The observation of robot "robot_index" given the choices made so far this round;
  // "last_gain" is the known share its previous goal added (0 at its first).
  CandidateObservation Observe(size_t robot_index, double last_gain) const;
  // Records that robot "robot_index" goes to "goal" [m].
  void Choose(size_t robot_index, Point2 goal);

 private:
  DecisionContext context_;  // a copy: it refers to the map and robots, which must outlive this
  CandidateOptions options_;
  const PrivilegedView* privileged_;
  ExplorationSnapshot snapshot_;
  std::vector<size_t> asking_;
  std::vector<int> owner_;  // per snapshot candidate: the robot index of its geodesic cell
  mutable std::vector<double> gain_;
  mutable std::vector<double> true_gain_;
  TakenGoals taken_;
  double known_share_ = 0.0;
  double longest_given_ = -1.0;  // [m] path cost of the longest goal given this round; -1: none
};

}  // namespace vorex
