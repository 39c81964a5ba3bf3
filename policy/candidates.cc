#include "policy/candidates.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "core/coverage.h"
#include "core/thread_pool.h"
#include "policy/voronoi_strategy.h"

namespace vorex {
namespace {

constexpr double kDiscArea = M_PI * 5.0 * 5.0;  // [m^2], a 5 m LiDAR's disc
constexpr double kPathScale = 20.0;             // [m]
constexpr double kPathCap = 3.0;                // scaled; unreachable or far

float Scaled(double value, double scale, double cap) {
  if (!std::isfinite(value)) return static_cast<float>(cap);
  return static_cast<float>(std::min(value / scale, cap));
}

// Every robot's field, each grown only as far as the candidates the round reads (see the
// constructor): the same costs as completed fields, without settling the cells beyond the
// farthest candidate.
SnapshotOptions AllRobotFields() {
  SnapshotOptions options;
  options.fields_for_all_robots = true;
  options.complete_fields = false;
  return options;
}

}  // namespace

CandidateRound::CandidateRound(const DecisionContext& context, const CandidateOptions& options,
                               const PrivilegedView* privileged)
    : context_(context),
      options_(options),
      privileged_(privileged),
      snapshot_(MakeExplorationSnapshot(context, AllRobotFields())),
      taken_(context) {
  for (size_t r = 0; r < context.robots.size(); ++r) {
    if (context.robots[r].needs_goal) asking_.push_back(r);
  }
  const size_t n = snapshot_.candidates.size();
  // The round reads every robot's cost to every candidate (the cell owners below, features 0-2,
  // Choose): grow each field that far now, one robot per work item on the round's pool, so
  // that the reads below and in Observe find the cells settled. How far a field has grown
  // changes none of its costs.
  if (n > 0) {
    ThreadPool::Shared().ParallelFor(snapshot_.robots.size(), [&](size_t r) {
      const RobotField& robot = snapshot_.robots[r];
      if (!robot.computed()) return;
      for (const FrontierCandidate& c : snapshot_.candidates) robot.PathCost(c.goal_cell);
    });
  }
  owner_.resize(n);
  for (size_t i = 0; i < n; ++i) {
    owner_[i] = static_cast<int>(CellOwnerOf(snapshot_, snapshot_.candidates[i]));
  }
  gain_.assign(n, -1.0);
  true_gain_.assign(n, -1.0);
  known_share_ = KnownShare(context.map);
}

CandidateObservation CandidateRound::Observe(size_t r, double last_gain) const {
  const int K = options_.max_candidates;
  const RobotView& view = context_.robots[r];
  const CandidateRatings ratings =
      RateCandidates(context_, snapshot_, r, taken_, options_.utility, gain_);
  const size_t n = snapshot_.candidates.size();

  // The voronoi rule's scores and choice (voronoi_strategy.h, unit weights).
  double max_gain = 0.0;
  for (size_t i = 0; i < n; ++i) {
    if (ratings.eligible[i]) max_gain = std::max(max_gain, ratings.gain[i]);
  }
  const std::vector<double> distance_n = NormalizeMinMax(ratings.distance, ratings.eligible, 0.0);
  std::vector<double> voronoi(n, 0.0);
  std::vector<char> in_cell(n, 0);
  for (size_t i = 0; i < n; ++i) {
    if (!ratings.eligible[i]) continue;
    voronoi[i] = (max_gain > 0.0 ? ratings.gain[i] / max_gain : 0.0) - distance_n[i];
    in_cell[i] = owner_[i] == static_cast<int>(r) && !ratings.taken[i];
  }
  const std::vector<char> none_taken(n, 0);
  std::optional<size_t> voronoi_pick = PickBest(voronoi, in_cell, none_taken);
  if (!voronoi_pick) voronoi_pick = PickBest(voronoi, ratings.eligible, ratings.taken);

  // The slots: eligible candidates untaken first, by utility, ties to the lower index (so
  // slot 0 is PickBest's choice); the voronoi pick is kept when it falls beyond K.
  std::vector<size_t> order;
  for (size_t i = 0; i < n; ++i) {
    if (ratings.eligible[i]) order.push_back(i);
  }
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    if (ratings.taken[a] != ratings.taken[b]) return ratings.taken[a] < ratings.taken[b];
    return ratings.utility[a] > ratings.utility[b];
  });
  if (static_cast<int>(order.size()) > K) {
    const auto it = std::find(order.begin(), order.end(), *voronoi_pick);
    if (it - order.begin() >= K) order[static_cast<size_t>(K - 1)] = *voronoi_pick;
    order.resize(static_cast<size_t>(K));
  }

  CandidateObservation obs;
  obs.robot = view.id;
  obs.robot_index = r;
  obs.count = static_cast<int>(order.size());
  obs.features.assign(static_cast<size_t>(K * kCandidateFeatures), 0.0f);
  obs.prior.assign(static_cast<size_t>(K), 0.0f);
  obs.privileged.assign(static_cast<size_t>(K), 0.0f);
  const std::vector<Point2> others = taken_.GoalsOfOthers(view.id);
  const Point2 position = view.pose.position();
  for (int k = 0; k < obs.count; ++k) {
    const size_t i = order[static_cast<size_t>(k)];
    const FrontierCandidate& c = snapshot_.candidates[i];
    double other_cost = std::numeric_limits<double>::infinity();
    for (size_t o = 0; o < snapshot_.robots.size(); ++o) {
      if (o != r) other_cost = std::min(other_cost, snapshot_.robots[o].PathCost(c.goal_cell));
    }
    const double own_cost = ratings.distance[i];
    const Point2 delta = c.goal - position;
    const double bearing = std::atan2(delta.y, delta.x) - view.pose.yaw;
    double goal_distance = std::numeric_limits<double>::infinity();
    for (const Point2 g : others) goal_distance = std::min(goal_distance, Distance(c.goal, g));
    double past_distance = std::numeric_limits<double>::infinity();
    for (const Point2 g : view.past_goals)
      past_distance = std::min(past_distance, Distance(c.goal, g));
    const double frontier_m =
        context_.map.geometry().LengthOf(snapshot_.frontiers[c.frontier_index].size());
    float* f = &obs.features[static_cast<size_t>(k * kCandidateFeatures)];
    f[0] = Scaled(own_cost, kPathScale, kPathCap);
    f[1] = Scaled(other_cost, kPathScale, kPathCap);
    f[2] = std::isfinite(other_cost)
               ? static_cast<float>(std::clamp((own_cost - other_cost) / kPathScale, -3.0, 3.0))
               : -1.0f;
    f[3] = owner_[i] == static_cast<int>(r) ? 1.0f : 0.0f;
    f[4] = static_cast<float>(ratings.gain[i] / kDiscArea);
    f[5] = Scaled(frontier_m, 10.0, 3.0);
    f[6] = static_cast<float>(std::cos(bearing));
    f[7] = static_cast<float>(std::sin(bearing));
    f[8] = Scaled(Norm(delta), kPathScale, kPathCap);
    f[9] = Scaled(goal_distance, 10.0, 2.0);
    f[10] = ratings.taken[i] ? 1.0f : 0.0f;
    f[11] = NearFailedTarget(context_, c.goal, options_.near_failed_radius) ? 1.0f : 0.0f;
    f[12] = static_cast<float>(ratings.utility[i]);
    f[13] = static_cast<float>(voronoi[i]);
    f[14] =
        longest_given_ < 0.0 || !std::isfinite(own_cost)
            ? 0.0f
            : static_cast<float>(std::clamp((own_cost - longest_given_) / kPathScale, -3.0, 3.0));
    f[15] = Scaled(past_distance, 10.0, 2.0);
    obs.prior[static_cast<size_t>(k)] =
        static_cast<float>(ratings.utility[i] - (ratings.taken[i] ? 10.0 : 0.0));
    if (privileged_ != nullptr) {
      if (true_gain_[i] < 0.0) {
        true_gain_[i] = privileged_->TrueGain(context_.map, c.goal, options_.utility.sensor_range);
      }
      obs.privileged[static_cast<size_t>(k)] = static_cast<float>(true_gain_[i] / kDiscArea);
    }
    obs.goals.push_back(c.goal);
    if (i == *voronoi_pick) obs.voronoi_choice = k;
  }
  if (obs.count > 0) obs.utility_choice = 0;
  obs.robot_features = {
      static_cast<float>(context_.step / 50.0),
      static_cast<float>(known_share_),
      static_cast<float>(obs.count) / static_cast<float>(K),
      static_cast<float>(std::clamp(10.0 * last_gain, -1.0, 3.0)),
      static_cast<float>(std::min(context_.time_s / 600.0, 5.0)),
      static_cast<float>(context_.robots.size() - 1) / 8.0f,
  };
  return obs;
}

void CandidateRound::Choose(size_t robot_index, Point2 goal) {
  taken_.Add(context_.robots[robot_index].id, goal);
  if (const auto cell = context_.map.geometry().CellOf(goal)) {
    const double cost = snapshot_.robots[robot_index].PathCost(*cell);
    if (std::isfinite(cost)) longest_given_ = std::max(longest_given_, cost);
  }
}

}  // namespace vorex
