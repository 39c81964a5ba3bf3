#include "server/coordinator.h"

#include <gtest/gtest.h>

#include <functional>
#include <memory>
#include <numbers>
#include <stdexcept>

#include "proto/episode_state.pb.h"

namespace vorex {
namespace {

// A 10 m x 6 m map frame at 0.1 m.
CoordinatorConfig Config(const std::string& strategy = "nearest") {
  CoordinatorConfig config;
  config.map_geometry = GridGeometry(0.1, {0.0, 0.0}, {100, 60});
  config.strategy = strategy;
  config.seed = 1;
  return config;
}

// A scan from inside a 4 m x 4 m room whose right wall has a 1 m opening: every beam hits a
// wall at its true distance except those through the opening, which read max range.
LaserScan RoomScan(const Pose2& pose) {
  LaserScan scan;
  scan.angle_min = -std::numbers::pi;
  scan.angle_increment = 2.0 * std::numbers::pi / 720;
  scan.range_min = 0.12;
  scan.range_max = 5.0;
  for (int i = 0; i < 720; ++i) {
    const double a = pose.yaw + scan.AngleOf(i);
    const double c = std::cos(a), s = std::sin(a);
    double r = 5.0;
    // Walls x = 0.5, x = 4.5, y = 0.5, y = 4.5 (the opening: x = 4.5, 2.0 < y < 3.0).
    auto hit = [&](double t) {
      if (t > 0 && t < r) r = t;
    };
    if (c < 0) hit((0.5 - pose.x) / c);
    if (s < 0) hit((0.5 - pose.y) / s);
    if (s > 0) hit((4.5 - pose.y) / s);
    if (c > 0) {
      const double t = (4.5 - pose.x) / c;
      const double y = pose.y + t * s;
      if (!(y > 2.0 && y < 3.0)) hit(t);
    }
    scan.ranges.push_back(static_cast<float>(std::min(r, 5.0)));
  }
  return scan;
}

// A strategy that answers "answer(view)" for every asking robot: a stand-in for a learned
// policy that has gone wrong.
class FixedAnswerStrategy final : public Strategy {
 public:
  explicit FixedAnswerStrategy(std::function<std::optional<Point2>(const RobotView&)> answer)
      : answer_(std::move(answer)) {}
  std::string_view Name() const override { return "fixed"; }
  void Reset(uint64_t) override {}
  std::vector<DecisionRecord> Decide(const DecisionContext& context, Deadline) override {
    std::vector<DecisionRecord> decisions;
    for (const RobotView& view : context.robots) {
      if (view.needs_goal) decisions.push_back(RecordFor(view, answer_(view)));
    }
    return decisions;
  }

 private:
  std::function<std::optional<Point2>(const RobotView&)> answer_;
};

std::optional<Point2> OwnPosition(const RobotView& view) { return view.pose.position(); }

// A coordinator over "strategy" with the default guard, robot 0 at (2.5, 2.5) in the room.
struct GuardedRoom {
  explicit GuardedRoom(std::function<std::optional<Point2>(const RobotView&)> answer,
                       TargetGuard guard = {})
      : coordinator(
            [&] {
              CoordinatorConfig config = Config();
              config.target_guard = guard;
              return config;
            }(),
            std::make_unique<FixedAnswerStrategy>(std::move(answer))) {
    id = coordinator.Register({"robot0", {}, pose});
    coordinator.Observe(id, 0.0, pose, RoomScan(pose));
  }
  std::optional<Point2> Ask(double stamp_s = 0.5) {
    const std::vector<RobotId> ids = {id};
    return coordinator.RequestGoals(ids, stamp_s).at(0).target;
  }

  Pose2 pose{2.5, 2.5, 0.0};
  Coordinator coordinator;
  RobotId id;
};

TEST(CoordinatorTest, ReplacesATargetAtTheRobotsOwnPositionByTheFallbacksAnswer) {
  GuardedRoom room(OwnPosition);
  const std::optional<Point2> target = room.Ask();
  ASSERT_TRUE(target.has_value());
  EXPECT_GE(Distance(*target, room.pose.position()), 0.3);
  EXPECT_GT(target->x, 3.5);  // nearest's frontier, beyond the opening
  const AnsweredDecision& record = room.coordinator.decisions().back();
  EXPECT_EQ(record.rejected, TargetRejection::kTooClose);
  EXPECT_EQ(record.strategy_target, std::optional<Point2>(room.pose.position()));
  EXPECT_TRUE(record.from_fallback);
  EXPECT_EQ(record.target, target);
}

TEST(CoordinatorTest, ReplacesTheTooCloseTargetsOfSeveralRobotsInOneRound) {
  GuardedRoom room(OwnPosition);
  const Pose2 second{1.5, 1.5, 0.0};
  const RobotId other = room.coordinator.Register({"robot1", {}, second});
  room.coordinator.Observe(other, 0.0, second, RoomScan(second));
  const std::vector<RobotId> ids = {room.id, other};
  const auto replies = room.coordinator.RequestGoals(ids, 0.5);
  ASSERT_EQ(replies.size(), 2u);
  const Pose2 poses[2] = {room.pose, second};
  for (size_t k = 0; k < 2; ++k) {
    ASSERT_TRUE(replies[k].target.has_value()) << "robot " << k;
    EXPECT_GE(Distance(*replies[k].target, poses[k].position()), 0.3) << "robot " << k;
    const AnsweredDecision& record = room.coordinator.decisions()[k];
    EXPECT_EQ(record.rejected, TargetRejection::kTooClose);
    EXPECT_TRUE(record.from_fallback);
  }
}

TEST(CoordinatorTest, WithoutAFallbackAnswersNoTargetForATooCloseOne) {
  TargetGuard guard;
  guard.fallback.clear();
  GuardedRoom room([](const RobotView& v) { return v.pose.position() + Point2{0.2, 0.1}; }, guard);
  EXPECT_EQ(room.Ask(), std::nullopt);
  EXPECT_EQ(room.coordinator.decisions().back().rejected, TargetRejection::kTooClose);
  EXPECT_FALSE(room.coordinator.decisions().back().from_fallback);
}

TEST(CoordinatorTest, NeverSendsATargetInUnknownSpaceOrInAWall) {
  for (const Point2 bad : {Point2{1.5, 5.5},      // unknown: outside the room, never seen
                           Point2{0.45, 2.5},     // the left wall (x = 0.5)
                           Point2{-3.0, 2.0}}) {  // outside the map
    GuardedRoom room([bad](const RobotView&) { return bad; });
    const std::optional<Point2> target = room.Ask();
    ASSERT_TRUE(target.has_value());
    EXPECT_GT(target->x, 3.5);
    EXPECT_EQ(room.coordinator.decisions().back().rejected, TargetRejection::kNotKnownFree)
        << bad.x << ", " << bad.y;
  }
}

TEST(CoordinatorTest, NeverSendsATargetTheRobotCannotReach) {
  // A second robot in a closed ring of walls at (8.5, 3), 0.6 m round: known free space that
  // the first robot's scans never connect to its room.
  GuardedRoom room([](const RobotView& v) -> std::optional<Point2> {
    if (v.id == RobotId(0)) return Point2{8.5, 3.3};
    return std::nullopt;
  });
  const Pose2 island{8.5, 3.0, 0.0};
  const RobotId other = room.coordinator.Register({"robot1", {}, island});
  LaserScan ring = RoomScan(island);
  for (float& r : ring.ranges) r = 0.6f;
  room.coordinator.Observe(other, 0.0, island, ring);
  const std::optional<Point2> target = room.Ask();
  EXPECT_EQ(room.coordinator.decisions().back().rejected, TargetRejection::kUnreachable);
  ASSERT_TRUE(target.has_value());
  EXPECT_GT(target->x, 3.5);
  EXPECT_LT(target->x, 7.8);  // the fallback's frontier in the first robot's own space
}

TEST(CoordinatorTest, GuardsAStrategyMadeByNameByDefault) {
  RegisterStrategy("test-stay", [](const StrategyOptions&) {
    return std::make_unique<FixedAnswerStrategy>(OwnPosition);
  });
  Coordinator c(Config("test-stay"));
  const Pose2 pose{2.5, 2.5, 0.0};
  const RobotId id = c.Register({"robot0", {}, pose});
  c.Observe(id, 0.0, pose, RoomScan(pose));
  const std::vector<RobotId> ids = {id};
  const auto replies = c.RequestGoals(ids, 0.5);
  ASSERT_TRUE(replies[0].target.has_value());
  EXPECT_GE(Distance(*replies[0].target, pose.position()), 0.3);
}

TEST(CoordinatorTest, LeavesAStrategyTheCallerMadeUnguardedUnlessTold) {
  // The trainer's strategy must see its own actions' consequences.
  Coordinator c(Config(), std::make_unique<FixedAnswerStrategy>(OwnPosition));
  const Pose2 pose{2.5, 2.5, 0.0};
  const RobotId id = c.Register({"robot0", {}, pose});
  c.Observe(id, 0.0, pose, RoomScan(pose));
  const std::vector<RobotId> ids = {id};
  EXPECT_EQ(c.RequestGoals(ids, 0.5)[0].target, std::optional<Point2>(pose.position()));
  EXPECT_EQ(c.decisions().back().rejected, TargetRejection::kNone);
}

TEST(CoordinatorTest, RejectsAnUnknownStrategyByName) {
  EXPECT_THROW(Coordinator(Config("magic")), std::invalid_argument);
}

TEST(CoordinatorTest, AssignsIdsInOrderOfArrival) {
  Coordinator c(Config());
  EXPECT_EQ(c.Register({"a", {}, Pose2{1.0, 1.0, 0.0}}), RobotId(0));
  EXPECT_EQ(c.Register({"b", {}, Pose2{2.0, 1.0, 0.0}}), RobotId(1));
}

TEST(CoordinatorTest, SendsTheRobotTowardsTheOpeningItsScanRevealed) {
  Coordinator c(Config());
  const Pose2 pose{2.5, 2.5, 0.0};
  const RobotId id = c.Register({"robot0", {}, pose});
  c.Observe(id, 0.0, pose, RoomScan(pose));
  const std::vector<RobotId> ids = {id};
  const auto replies = c.RequestGoals(ids, 0.5);
  ASSERT_EQ(replies.size(), 1u);
  ASSERT_TRUE(replies[0].target.has_value());
  EXPECT_EQ(replies[0].step, 1);
  // The only frontiers are beyond the opening in the right wall.
  EXPECT_GT(replies[0].target->x, 3.5);
  EXPECT_EQ(c.step(), 1);
  ASSERT_EQ(c.decisions().size(), 1u);
  EXPECT_EQ(c.decisions()[0].outcome, GoalStatus::kActive);
  c.ReportOutcome(id, GoalStatus::kReached, 5.0);
  EXPECT_EQ(c.decisions()[0].outcome, GoalStatus::kReached);
}

TEST(CoordinatorTest, NeverSendsARobotBackToATargetThatFailed) {
  Coordinator c(Config());
  const Pose2 pose{2.5, 2.5, 0.0};
  const RobotId id = c.Register({"robot0", {}, pose});
  c.Observe(id, 0.0, pose, RoomScan(pose));
  const std::vector<RobotId> ids = {id};
  const auto first = c.RequestGoals(ids, 0.5);
  ASSERT_TRUE(first[0].target.has_value());
  c.ReportOutcome(id, GoalStatus::kUnreachable, 1.0);
  const auto second = c.RequestGoals(ids, 1.5);
  if (second[0].target) {
    EXPECT_GT(Distance(*second[0].target, *first[0].target), 0.5);
  }
  EXPECT_EQ(c.decisions().size(), 2u);
}

TEST(CoordinatorTest, AnUnknownRobotIdIsAnError) {
  Coordinator c(Config());
  const std::vector<RobotId> ids = {RobotId(7)};
  EXPECT_THROW(c.RequestGoals(ids, 0.0), std::out_of_range);
  EXPECT_THROW(c.ReportOutcome(RobotId(7), GoalStatus::kReached, 0.0), std::out_of_range);
}

TEST(CoordinatorTest, ARobotThatLeftIsNoLongerConsidered) {
  Coordinator c(Config());
  const Pose2 a{2.5, 2.5, 0.0}, b{2.0, 1.5, 0.0};
  const RobotId ra = c.Register({"a", {}, a});
  const RobotId rb = c.Register({"b", {}, b});
  c.Observe(ra, 0.0, a, RoomScan(a));
  c.Observe(rb, 0.0, b, RoomScan(b));
  c.Leave(rb);
  const std::vector<RobotId> ids = {ra};
  const auto replies = c.RequestGoals(ids, 1.0);
  ASSERT_EQ(replies.size(), 1u);
  EXPECT_TRUE(replies[0].target.has_value());
}

TEST(CoordinatorTest, ARobotOutOfServiceIsLeftOutOfTheDecisionsUntilRestored) {
  std::vector<RobotId> seen;  // the robots the strategy's last decision saw
  class Recording final : public Strategy {
   public:
    explicit Recording(std::vector<RobotId>& seen) : seen_(seen) {}
    std::string_view Name() const override { return "recording"; }
    void Reset(uint64_t) override {}
    std::vector<DecisionRecord> Decide(const DecisionContext& context, Deadline) override {
      seen_.clear();
      for (const RobotView& view : context.robots) seen_.push_back(view.id);
      return {};
    }

   private:
    std::vector<RobotId>& seen_;
  };
  Coordinator c(Config(), std::make_unique<Recording>(seen));
  const RobotId ra = c.Register({"a", {}, Pose2{2.5, 2.5, 0.0}});
  const RobotId rb = c.Register({"b", {}, Pose2{2.0, 1.5, 0.0}});
  const std::vector<RobotId> ids = {ra};
  c.SetInService(rb, false);
  c.RequestGoals(ids, 1.0);
  EXPECT_EQ(seen, std::vector<RobotId>{ra});
  c.SetInService(rb, true);
  c.RequestGoals(ids, 2.0);
  EXPECT_EQ(seen, (std::vector<RobotId>{ra, rb}));
  EXPECT_THROW(c.SetInService(RobotId(9), false), std::out_of_range);
}

TEST(CoordinatorTest, ATargetCoverageSetLaterAnswersDone) {
  Coordinator c(Config());
  const Pose2 pose{2.5, 2.5, 0.0};
  const RobotId id = c.Register({"robot0", {}, pose});
  c.Observe(id, 0.0, pose, RoomScan(pose));
  const std::vector<RobotId> ids = {id};
  EXPECT_TRUE(c.RequestGoals(ids, 0.5)[0].target.has_value());
  c.SetDoneKnownShare(0.0);
  const auto replies = c.RequestGoals(ids, 1.0);
  EXPECT_FALSE(replies[0].target.has_value());
  EXPECT_EQ(replies[0].no_target, NoTargetReason::kDone);
}

// Every no-target reason the coordinator gives, each in its situation.

TEST(CoordinatorTest, AnswersDoneOnceTheMapReachedTheTargetCoverage) {
  CoordinatorConfig config = Config();
  config.done_known_share = 0.0;  // any map has reached it
  Coordinator c(config);
  const Pose2 pose{2.5, 2.5, 0.0};
  const RobotId id = c.Register({"robot0", {}, pose});
  c.Observe(id, 0.0, pose, RoomScan(pose));
  const std::vector<RobotId> ids = {id};
  const auto replies = c.RequestGoals(ids, 0.5);
  ASSERT_EQ(replies.size(), 1u);
  EXPECT_FALSE(replies[0].target.has_value());
  EXPECT_EQ(replies[0].no_target, NoTargetReason::kDone);
  EXPECT_EQ(c.decisions().back().no_target, NoTargetReason::kDone);
  EXPECT_EQ(c.decisions().back().pose, pose);
}

TEST(CoordinatorTest, AnswersNoFrontierWhenTheStrategyHasNothingForTheRobot) {
  Coordinator c(Config(), std::make_unique<FixedAnswerStrategy>(
                              [](const RobotView&) { return std::optional<Point2>(); }));
  const Pose2 pose{2.5, 2.5, 0.0};
  const RobotId id = c.Register({"robot0", {}, pose});
  c.Observe(id, 0.0, pose, RoomScan(pose));
  const std::vector<RobotId> ids = {id};
  const auto replies = c.RequestGoals(ids, 0.5);
  EXPECT_FALSE(replies[0].target.has_value());
  EXPECT_EQ(replies[0].no_target, NoTargetReason::kNoFrontier);
  EXPECT_FALSE(c.decisions().back().out_of_time);
}

TEST(CoordinatorTest, AnswersNoFrontierWhenTheGuardRefusesAndNoFallbackPasses) {
  GuardedRoom room(OwnPosition, TargetGuard{0.3, true, ""});
  EXPECT_FALSE(room.Ask().has_value());
  const AnsweredDecision& record = room.coordinator.decisions().back();
  EXPECT_EQ(record.no_target, NoTargetReason::kNoFrontier);
  EXPECT_EQ(record.rejected, TargetRejection::kTooClose);
}

TEST(CoordinatorTest, AnswersOutOfTimeWhenTheBudgetIsSpentAndCountsTheRound) {
  CoordinatorConfig config = Config("nearest");
  config.decision_budget = std::chrono::nanoseconds(1);  // spent before the strategy looks
  Coordinator c(config);
  const Pose2 a{2.5, 2.5, 0.0}, b{2.0, 1.5, 0.0};
  const RobotId ra = c.Register({"a", {}, a});
  const RobotId rb = c.Register({"b", {}, b});
  c.Observe(ra, 0.0, a, RoomScan(a));
  c.Observe(rb, 0.0, b, RoomScan(b));
  const std::vector<RobotId> ids = {ra, rb};
  const auto replies = c.RequestGoals(ids, 0.5);
  ASSERT_EQ(replies.size(), 2u);
  for (const GoalReply& reply : replies) {
    EXPECT_FALSE(reply.target.has_value());
    EXPECT_EQ(reply.no_target, NoTargetReason::kOutOfTime);
  }
  EXPECT_TRUE(c.decisions().back().out_of_time);
  EXPECT_EQ(c.out_of_time_rounds(), 1);
  // Without a budget the same fleet is decided.
  Coordinator unbounded(Config("nearest"));
  unbounded.Register({"a", {}, a});
  unbounded.Register({"b", {}, b});
  unbounded.Observe(ra, 0.0, a, RoomScan(a));
  unbounded.Observe(rb, 0.0, b, RoomScan(b));
  EXPECT_TRUE(unbounded.RequestGoals(ids, 0.5)[0].target.has_value());
  EXPECT_EQ(unbounded.out_of_time_rounds(), 0);
}

TEST(CoordinatorTest, KeepsTheStrategysRecordWithItsGeodesicCellAndTheOutcomeStamp) {
  Coordinator c(Config("voronoi"));
  const Pose2 pose{2.5, 2.5, 0.0};
  const RobotId id = c.Register({"robot0", {}, pose});
  c.Observe(id, 0.0, pose, RoomScan(pose));
  const std::vector<RobotId> ids = {id};
  const auto replies = c.RequestGoals(ids, 0.5);
  ASSERT_TRUE(replies[0].target.has_value());
  const AnsweredDecision& record = c.decisions().back();
  EXPECT_EQ(record.robot, id);
  EXPECT_EQ(record.target, replies[0].target);
  EXPECT_EQ(record.no_target, NoTargetReason::kNone);
  EXPECT_EQ(record.pose, pose);
  EXPECT_EQ(record.cell.kind, CellKind::kGeodesic);
  // A lone robot owns every candidate, its target's among them.
  EXPECT_TRUE(record.cell.Contains(*c.merged_map().geometry().CellOf(*record.target)));
  c.ReportOutcome(id, GoalStatus::kReached, 4.25);
  EXPECT_EQ(c.decisions().back().outcome_stamp_s, std::optional<double>(4.25));
}

TEST(CoordinatorTest, AStrategyWithoutACellLeavesTheRecordsCellNone) {
  Coordinator c(Config("nearest"));
  const Pose2 pose{2.5, 2.5, 0.0};
  const RobotId id = c.Register({"robot0", {}, pose});
  c.Observe(id, 0.0, pose, RoomScan(pose));
  const std::vector<RobotId> ids = {id};
  c.RequestGoals(ids, 0.5);
  EXPECT_EQ(c.decisions().back().cell, DecisionCell{});
}

// Witnesses (AlignmentParams::witness_scans): robot0 (start pose known) looks from (1, 3); the
// odom robot stood still at its odom origin. Under an estimate that puts it 2 m away at a
// bearing of 0.5 rad from robot0, a scan whose beams ran on to range_max there saw through it
// ("unseen"); one whose beams ended on it saw it ("seen"). A LiDAR that numbers its beams clockwise
// says the same; a scan stamped far from any of its poses, or one that did not look that way, says
// nothing.
LaserScan WitnessScan(float ahead, double angle_min = -std::numbers::pi,
                      double increment = 2.0 * std::numbers::pi / 720, int beams = 720) {
  LaserScan scan;
  scan.angle_min = angle_min;
  scan.angle_increment = increment;
  scan.range_min = 0.12;
  scan.range_max = 5.0;
  for (int i = 0; i < beams; ++i) {
    const double a = NormalizeAngle(scan.AngleOf(i));
    // "ahead" around the bearing 0.5 rad, 1 m elsewhere (a wall)
    scan.ranges.push_back(std::abs(a - 0.5) < 0.3 ? ahead : 1.0f);
  }
  return scan;
}

TEST(CoordinatorTest, WitnessesSayWhetherTheyCouldHaveSeenAnOdomRobotThere) {
  Coordinator c(Config());
  const RobotId seer = c.Register({"seer", RobotSpec{}, Pose2{1.0, 3.0, 0.0}});
  const RobotId odom = c.Register({"odom", RobotSpec{}, std::nullopt});
  // map <- odom: the odom robot 2 m from robot0 at a bearing of 0.5 rad
  const Pose2 in_front{1.0 + 2.0 * std::cos(0.5), 3.0 + 2.0 * std::sin(0.5), 0.0};
  const Pose2 aside{3.0, 5.5, 0.0};  // ... or at (3, 5.5), where robot0 did not look
  for (const double t : {1.0, 2.0, 3.0}) c.Observe(odom, t, Pose2{}, RoomScan(Pose2{}));
  EXPECT_EQ(c.witnesses(odom, in_front).unseen, 0);  // no witness yet

  c.Observe(seer, 1.0, Pose2{1.0, 3.0, 0.0}, WitnessScan(5.0f));
  c.Observe(seer, 1.5, Pose2{1.0, 3.0, 0.0}, WitnessScan(4.0f));
  EXPECT_EQ(c.witnesses(odom, in_front).unseen, 2);
  EXPECT_EQ(c.witnesses(odom, in_front).seen, 0);
  EXPECT_EQ(c.witnesses(odom, aside).unseen, 0);

  // Beams that end on its disc (2 m ahead, its near side at 1.9 m) saw it; one place, however
  // many scans, since it stood still.
  c.Observe(seer, 2.0, Pose2{1.0, 3.0, 0.0}, WitnessScan(1.92f));
  c.Observe(seer, 2.5, Pose2{1.0, 3.0, 0.0}, WitnessScan(1.95f));
  EXPECT_EQ(c.witnesses(odom, in_front).seen, 1);
  EXPECT_EQ(c.witnesses(odom, in_front).unseen, 2);
  // Beams stopped short by something nearer say nothing of it.
  c.Observe(seer, 2.8, Pose2{1.0, 3.0, 0.0}, WitnessScan(1.2f));
  EXPECT_EQ(c.witnesses(odom, in_front).unseen, 2);

  // Clockwise beam order (angle_min +pi, negative increment): the same beams, the same word.
  c.Observe(seer, 3.0, Pose2{1.0, 3.0, 0.0},
            WitnessScan(5.0f, std::numbers::pi, -2.0 * std::numbers::pi / 720));
  EXPECT_EQ(c.witnesses(odom, in_front).unseen, 3);
  // A scan that looked backwards only (a 90-degree field of view around -x) says nothing.
  // (A beam order mixed up would read there: the bearing -0.5 rad holds 1 m walls.)
  c.Observe(seer, 3.0, Pose2{1.0, 3.0, 0.0},
            WitnessScan(5.0f, 0.75 * std::numbers::pi, std::numbers::pi / 360, 180));
  EXPECT_EQ(c.witnesses(odom, in_front).unseen, 3);
  // Stamped long after the odom robot's last pose: nothing is known of where it was then.
  c.Observe(seer, 10.0, Pose2{1.0, 3.0, 0.0}, WitnessScan(5.0f));
  EXPECT_EQ(c.witnesses(odom, in_front).unseen, 3);

  // Not an odom robot, or unknown.
  EXPECT_EQ(c.witnesses(seer, in_front).unseen, 0);
  EXPECT_THROW(c.witnesses(RobotId(99), in_front), std::out_of_range);
}

// With witness_scans 0 no scan is kept as a witness.
TEST(CoordinatorTest, NoWitnessesWhenTheCheckIsOff) {
  CoordinatorConfig config = Config();
  config.alignment.witness_scans = 0;
  Coordinator c(config);
  const RobotId seer = c.Register({"seer", RobotSpec{}, Pose2{1.0, 3.0, 0.0}});
  const RobotId odom = c.Register({"odom", RobotSpec{}, std::nullopt});
  c.Observe(odom, 1.0, Pose2{}, RoomScan(Pose2{}));
  c.Observe(seer, 1.0, Pose2{1.0, 3.0, 0.0}, WitnessScan(5.0f));
  c.Observe(seer, 1.0, Pose2{1.0, 3.0, 0.0}, WitnessScan(5.0f));
  EXPECT_EQ(c.witnesses(odom, Pose2{3.0, 3.0, 0.0}).unseen, 0);
}

// A checkpoint's map (SaveMap) restores the merged map cell for cell, in the byte-plane form
// vorexd writes and in the plain form of checkpoints written before it; a plane blob that is
// not 4 bytes per cell is refused.
TEST(CoordinatorTest, ACheckpointedMapRestoresCellForCellInEitherForm) {
  Coordinator saved(Config());
  const RobotId id = saved.Register({"robot0", RobotSpec{}, Pose2{2.5, 2.5, 0.0}});
  saved.Observe(id, 0.0, Pose2{2.5, 2.5, 0.0}, RoomScan(Pose2{2.5, 2.5, 0.0}));
  saved.Observe(id, 0.5, Pose2{3.0, 2.0, 0.3}, RoomScan(Pose2{3.0, 2.0, 0.3}));
  state::CoordinatorState state;
  saved.SaveState(state);
  state::LogOddsCells planes;
  saved.SaveMap(planes);
  EXPECT_EQ(planes.log_odds_size(), 0);
  EXPECT_EQ(planes.log_odds_planes().size(), 4u * 100 * 60);

  const auto restored = [&](const state::LogOddsCells& cells) {
    auto c = std::make_unique<Coordinator>(Config());
    c->RestoreState(state, &cells);
    return c;
  };
  EXPECT_EQ(restored(planes)->merged_map().log_odds(), saved.merged_map().log_odds());
  EXPECT_EQ(restored(planes)->merged_map().observed(), saved.merged_map().observed());
  EXPECT_EQ(restored(planes)->merged_map().CountFree(), saved.merged_map().CountFree());

  state::LogOddsCells plain = planes;
  plain.clear_log_odds_planes();
  for (float l : saved.merged_map().log_odds()) plain.add_log_odds(l);
  EXPECT_EQ(restored(plain)->merged_map().log_odds(), saved.merged_map().log_odds());

  state::LogOddsCells torn = planes;
  torn.mutable_log_odds_planes()->pop_back();
  EXPECT_THROW(restored(torn), std::invalid_argument);
}

}  // namespace
}  // namespace vorex
