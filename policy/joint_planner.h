#pragma once
// The joint round planner: plans a sync round for all asking robots together, on a model of
// the world, rating every joint assignment of their best viewpoints by simulating what the
// robots would see along their paths and at their viewpoints, in the order of time, in a
// round that lasts as long as its slowest robot. Two strategies use it:
// - `joint` (JointStrategy, here): the model is the merged map with unknown space taken as
//   free and see-through (the optimism of every frontier rule), rebuilt at each decision. It
//   sees nothing but the DecisionContext, and vorexd serves it.
// - `planner` (sim/planner_oracle.h): the model is the ground truth; evaluation only.
//
// The model of exploration, on the model grid (kOccupied: a wall; every other value: free):
// - "open": the explorable cells (ExplorableArea of the robots' positions on the model grid)
//   the merged map does not know yet;
// - a robot driving to a viewpoint reveals what a LiDAR of "sensor_range" sees (rays cast on
//   the model grid) from points every "path_sense_spacing" along its path and from the
//   viewpoint;
// - its travel time is a trapezoidal-speed estimate over the path cost on the model's free
//   space inflated by the robot radius plus the planners' safety margin (on a grid of
//   "coarse_size" cells), plus a fixed overhead per goal;
// - a round lasts as long as its slowest robot (the sync schedule); a robot with a goal in
//   progress keeps it for the first round.
//
// Decision: each asking robot's "root_options" best viewpoints by gain per second (the model's
// unknown area seen from the viewpoint per second of travel; candidates: cells the robot's own
// planner may be sent to, known free and traversable (or, unless known_targets_only, unknown
// next to known free), that the model's inflated free space holds). Every joint assignment of them
// (all combinations when at most two robots ask; otherwise one robot at a time, the others held at
// their best so far) is simulated for its round and then "rollout_rounds" more rounds of a base
// policy that plans each round jointly too (the "rollout_options" best viewpoints per robot, now
// any passable explorable cell of the model, the combination with the most area per round second).
// The chosen assignment is the one whose simulated rounds reveal the most area per second, where
// only what the target coverage still needs counts and the time is the time until it is
// reached. Deterministic and seedless.

#include <cstdint>
#include <limits>
#include <memory>
#include <span>
#include <string_view>
#include <vector>

#include "core/occupancy_grid.h"
#include "policy/strategy.h"

namespace vorex {

namespace planner_detail {
class Model;  // a model grid's inflated free space, travel-cost fields, rays (joint_planner.cc)
}  // namespace planner_detail

inline constexpr std::string_view kJointStrategyName = "joint";
// The largest fleet whose rounds `joint` (and the served vrptr) search by simulation.
inline constexpr int kJointMaxSearchRobots = 8;

struct JointPlannerParams {
  double sensor_range = 5.0;        // [m], the LiDAR's range
  int gain_rays = 120;              // rays per gain estimate of a viewpoint
  int claim_rays = 360;             // rays marking what a viewpoint reveals
  int path_claim_rays = 180;        // rays marking what a point of a path reveals
  double path_sense_spacing = 1.0;  // [m] between the sensed points of a path
  double candidate_spacing = 0.5;   // [m], side of a candidate bin
  double coarse_size = 0.2;         // [m], side of a travel-cost cell (at least a map cell)
  double max_speed = 1.0;           // [m/s], the robots' top speed
  double acceleration = 0.3;        // [m/s^2]
  double goal_overhead_s = 2.0;     // [s] per goal: turning on the spot, planning, settling
  double safety_margin = 0.08;      // [m], added to the robot radius (RobotStackParams)
  double min_goal_distance = 0.5;   // [m], no candidate closer to the robot than this
  double min_gain = 0.5;            // [m^2], a viewpoint revealing less is worth no trip
  double option_separation = 1.0;   // [m], the options of a robot lie at least this far apart
  // [m] a ray sees into the model's unknown cells (kModelUnknown) from where it first enters
  // them; infinity: as far as free cells (the ground truth has none). A finite depth makes the
  // optimistic model expect walls in unknown space it has not seen.
  double unknown_depth = std::numeric_limits<double>::infinity();
  // > 0: a ray's unknown depth is this many times the mean free path of the model's known cells
  // in its direction (the metres a ray through known free space travels, on average, before it
  // meets a wall; 36 rays from known free cells 1 m apart, those leaving the known part or the
  // range censored; a direction and its opposite pooled; 18 bins), measured when the model is
  // built: an unknown part of a building is taken to be as open, each way, as the known part.
  // 0: unknown_depth as given.
  double free_path_depth = 0.0;
  // > 0: the model is PredictedWallsModel (policy/wall_prediction.h) of the shipped wall
  // predictor at this threshold: unknown cells just beyond the known space that it thinks
  // walls with at least this probability are walls; a round in which a robot would get no
  // target on that model is planned on the optimistic one, so a guess never ends an
  // exploration. 0: the optimistic model.
  double wall_threshold = 0.0;
  int root_options = 6;          // viewpoints per asking robot considered jointly, >= 1
  int rollout_options = 4;       // viewpoints per robot in a simulated round, >= 1
  int rollout_rounds = 2;        // simulated rounds after the decided one, >= 0
  double target_coverage = 0.9;  // (0, 1], the episode's target
  int field_cache = 256;         // travel-cost fields kept between decisions, >= 1
  // true: the decided round's candidates are only cells IsTargetCell accepts (known free, what
  // the coordinator's target guard lets through); false: unknown cells next to known free
  // space too (the ground truth's planner, whose targets are not guarded).
  bool known_targets_only = false;
  // With proposals (JointPlanner::Plan): the robot's own best options are added to them.
  bool proposals_and_own_options = false;
  // A fleet of more robots than this (asking or not): no simulated search, each asking robot
  // takes its best option after the earlier robots' (the sequential greedy round); 0: no limit.
  int max_search_robots = 0;
};

// The parameters of "NAME[:key=value...]" where NAME is "name" ("planner" or "joint"); keys:
// options (root_options), rollout_options, rounds (rollout_rounds), target (target_coverage),
// path_spacing (path_sense_spacing), coarse (coarse_size), overhead (goal_overhead_s, [s]),
// depth (unknown_depth, [m], >= 0), free_path (free_path_depth, >= 0), walls (wall_threshold,
// [0, 1]). Starts from "defaults".
// Throws std::invalid_argument naming the bad key or value.
JointPlannerParams ParseJointPlannerParams(std::string_view spec, std::string_view name,
                                           JointPlannerParams defaults = {});

// The search itself, on a model grid the caller owns.
class JointPlanner {
 public:
  explicit JointPlanner(JointPlannerParams params);
  ~JointPlanner();
  JointPlanner(const JointPlanner&) = delete;  // its model refers to its params
  JointPlanner& operator=(const JointPlanner&) = delete;

  // Drops the model and its caches.
  void Reset();
  // The records of the asking robots of "context" planned on "model" (the geometry of
  // context.map; it must stay alive and unchanged until the next call or Reset). With
  // "same_model" the model built from an earlier call's grid is reused, when there is one for
  // robots of this radius (its travel-cost fields stay cached: for a grid that does not
  // change, such as the truth); without it the model is rebuilt. A robot gets no target (nullopt)
  // when no reachable viewpoint reveals min_gain. Checks "deadline" once, before the search.
  // "proposals", when given, holds one list of targets [m] per asking robot (in the order of
  // context.robots): that robot's options are these (those the model reaches), and, with
  // proposals_and_own_options or when none is reachable, its own best options as well.
  std::vector<DecisionRecord> Plan(const OccupancyGrid& model, bool same_model,
                                   const DecisionContext& context, Deadline deadline,
                                   std::span<const std::vector<Point2>> proposals = {});

  // Decisions so far and the joint assignments they simulated (for tests and profiles).
  int64_t decisions() const { return decisions_; }
  int64_t assignments_simulated() const { return assignments_simulated_; }

 private:
  JointPlannerParams params_;
  std::unique_ptr<planner_detail::Model> model_;
  int64_t decisions_ = 0;
  int64_t assignments_simulated_ = 0;
};

// The value of an unknown cell of the merged map in the model grid: free (every value but
// kOccupied is), and marked so that unknown_depth can apply to it.
inline constexpr int8_t kModelUnknown = 1;

// The model grid `joint` plans on: kOccupied where "map" is occupied (value above the
// free threshold, OccupancyGrid::IsFree false and not unknown), kModelUnknown where it is
// unknown, kFree everywhere else.
OccupancyGrid OptimisticModel(const OccupancyGrid& map);

class WallPredictor;
// The model `joint` plans on: OptimisticModel, or with "wall_threshold" > 0 the predicted walls
// of "predictor" (ShippedWallPredictor() is loaded into it when it is empty). Throws
// std::runtime_error when the shipped predictor cannot be loaded.
OccupancyGrid ModelOf(const OccupancyGrid& map, double wall_threshold,
                      std::shared_ptr<const WallPredictor>& predictor);

// `joint`: the joint round planner on the merged map (OptimisticModel), rebuilt at each
// decision. Defaults differ from the planner oracle's in three places: no simulated rounds
// after the decided one (rollout_rounds 0), which measured better on the belief than 2; known
// free targets only (known_targets_only), as the coordinator's target guard requires; and no
// simulated search in fleets of more than 8 robots (max_search_robots): every simulation plays
// every robot's path, so a round's search costs robots^2 simulated paths.
class JointStrategy final : public Strategy {
 public:
  static JointPlannerParams DefaultParams();
  explicit JointStrategy(JointPlannerParams params = DefaultParams());
  std::string_view Name() const override { return kJointStrategyName; }
  void Reset(uint64_t seed) override;
  std::vector<DecisionRecord> Decide(const DecisionContext& context, Deadline deadline) override;

 private:
  JointPlannerParams params_;
  JointPlanner planner_;
  OccupancyGrid model_;
  std::shared_ptr<const WallPredictor> walls_;
};

}  // namespace vorex
