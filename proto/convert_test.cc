#include "proto/convert.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <string>

#include "proto/framing.h"
#include "proto/wire_samples.h"

namespace vorex::wire {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

vorex::RobotSpec SampleSpec() {
  vorex::RobotSpec spec;
  spec.radius = 0.2;
  spec.max_linear_speed = 0.5;
  spec.lidar.beams = 8;
  spec.lidar.range_noise_stddev = 0.02;
  return spec;
}

vorex::LaserScan SampleScan() {
  vorex::LaserScan scan;
  scan.angle_min = -std::numbers::pi;
  scan.angle_increment = 2.0 * std::numbers::pi / 8;
  scan.range_min = 0.12;
  scan.range_max = 5.0;
  scan.ranges = {0.5f, 1.0f, 5.0f, 0.0f, 2.5f, 3.25f, 4.0f, 0.125f};
  return scan;
}

// Sends "message" through a frame and back, as a peer would receive it.
template <class Message>
Message ThroughAFrame(const Message& message) {
  FrameDecoder decoder;
  decoder.Feed(EncodeFrame(message));
  const FrameResult frame = decoder.Next();
  EXPECT_EQ(frame.status, FrameStatus::kFrame);
  Message out;
  EXPECT_TRUE(out.ParseFromArray(frame.body.data(), static_cast<int>(frame.body.size())));
  return out;
}

void ExpectSpecEq(const vorex::RobotSpec& a, const vorex::RobotSpec& b) {
  EXPECT_EQ(a.radius, b.radius);
  EXPECT_EQ(a.max_linear_speed, b.max_linear_speed);
  EXPECT_EQ(a.max_linear_accel, b.max_linear_accel);
  EXPECT_EQ(a.max_angular_speed, b.max_angular_speed);
  EXPECT_EQ(a.max_angular_accel, b.max_angular_accel);
  EXPECT_EQ(a.lidar.beams, b.lidar.beams);
  EXPECT_EQ(a.lidar.angle_min, b.lidar.angle_min);
  EXPECT_EQ(a.lidar.range_min, b.lidar.range_min);
  EXPECT_EQ(a.lidar.range_max, b.lidar.range_max);
  EXPECT_EQ(a.lidar.range_noise_stddev, b.lidar.range_noise_stddev);
}

void ExpectScanEq(const vorex::LaserScan& a, const vorex::LaserScan& b) {
  EXPECT_EQ(a.angle_min, b.angle_min);
  EXPECT_EQ(a.angle_increment, b.angle_increment);
  EXPECT_EQ(a.range_min, b.range_min);
  EXPECT_EQ(a.range_max, b.range_max);
  EXPECT_EQ(a.ranges, b.ranges);
}

// ---------------------------------------------------------------------------------------
// Round trips.

TEST(ConvertTest, HelloRoundTrips) {
  const HelloInfo in{kProtocolVersion,
                     "token",
                     "robot_7",
                     SampleSpec(),
                     vorex::Pose2{1.0, -2.0, 0.75},
                     3,
                     GridGeometry(0.05, {-10.0, -7.5}, {400, 300}),
                     9};
  const Decoded<HelloInfo> out = FromWire(ThroughAFrame(ToWire(in)));
  ASSERT_TRUE(out.ok()) << out.error().ToString();
  EXPECT_EQ(out.value().protocol_version, in.protocol_version);
  EXPECT_EQ(out.value().fleet_token, in.fleet_token);
  EXPECT_EQ(out.value().robot_name, in.robot_name);
  ExpectSpecEq(out.value().spec, in.spec);
  EXPECT_EQ(out.value().start_pose, in.start_pose);
  EXPECT_EQ(out.value().fleet_size, 3u);
  EXPECT_EQ(out.value().episode_seed, 9u);
  ASSERT_TRUE(out.value().map_hint.has_value());
  EXPECT_EQ(out.value().map_hint->size().width, 400);
}

TEST(ConvertTest, HelloWithABadMapHintNamesIt) {
  Hello hello =
      ToWire(HelloInfo{kProtocolVersion, "", "robot0", SampleSpec(), vorex::Pose2{}, 0, {}, 0});
  hello.mutable_map_hint()->set_resolution(-1.0);
  const Decoded<HelloInfo> out = FromWire(hello);
  ASSERT_FALSE(out.ok());
  EXPECT_EQ(out.error().field.rfind("hello.map_hint", 0), 0u) << out.error().ToString();
}

TEST(ConvertTest, HelloOfEitherVersionIsAccepted) {
  // Version 2 added the operator's messages only: a version-1 robot's Hello is as good.
  for (const uint32_t version : {kMinProtocolVersion, kProtocolVersion}) {
    Hello hello = ToWire(HelloInfo{version, "", "robot0", SampleSpec(), vorex::Pose2{}, 0, {}, 0});
    const Decoded<HelloInfo> out = FromWire(hello);
    ASSERT_TRUE(out.ok()) << out.error().ToString();
    EXPECT_EQ(out.value().protocol_version, version);
  }
}

TEST(ConvertTest, DefaultSpecRoundTrips) {
  const Decoded<vorex::RobotSpec> out = FromWire(ToWire(vorex::RobotSpec()), "spec");
  ASSERT_TRUE(out.ok()) << out.error().ToString();
  ExpectSpecEq(out.value(), vorex::RobotSpec());
  EXPECT_EQ(out.value().lidar.angle_increment(), vorex::RobotSpec().lidar.angle_increment());
}

TEST(ConvertTest, WelcomeRoundTrips) {
  const WelcomeInfo in{
      RobotId(4), 42,   7,     kProtocolVersion, GridGeometry(0.05, {-10.0, -7.5}, {400, 300}),
      65536,      10.0, "cost"};
  const Decoded<WelcomeInfo> out = FromWire(ThroughAFrame(ToWire(in)));
  ASSERT_TRUE(out.ok()) << out.error().ToString();
  EXPECT_EQ(out.value().robot, RobotId(4));
  EXPECT_EQ(out.value().run_id, 42u);
  EXPECT_EQ(out.value().episode_id, 7u);
  EXPECT_EQ(out.value().strategy, "cost");
  EXPECT_EQ(out.value().protocol_version, kProtocolVersion);
  EXPECT_EQ(out.value().map.resolution(), 0.05);
  EXPECT_EQ(out.value().map.origin(), (vorex::Point2{-10.0, -7.5}));
  EXPECT_EQ(out.value().map.size(), (GridSize{400, 300}));
  EXPECT_EQ(out.value().max_frame_bytes, 65536u);
  EXPECT_EQ(out.value().silence_timeout_s, 10.0);
}

TEST(ConvertTest, ObservationRoundTrips) {
  const ObservationInfo in{RobotId(2), 12.5, {3.0, 4.0, -2.5}, SampleScan()};
  const Decoded<ObservationInfo> out = FromWire(ThroughAFrame(ToWire(in)), 8);
  ASSERT_TRUE(out.ok()) << out.error().ToString();
  EXPECT_EQ(out.value().robot, RobotId(2));
  EXPECT_EQ(out.value().stamp_s, 12.5);
  EXPECT_EQ(out.value().pose, in.pose);
  ExpectScanEq(out.value().scan, in.scan);
}

TEST(ConvertTest, GoalRequestRoundTrips) {
  const Decoded<GoalRequestInfo> out =
      FromWire(ThroughAFrame(ToWire(GoalRequestInfo{RobotId(5), 3.25})));
  ASSERT_TRUE(out.ok()) << out.error().ToString();
  EXPECT_EQ(out.value().robot, RobotId(5));
  EXPECT_EQ(out.value().stamp_s, 3.25);
}

TEST(ConvertTest, GoalWithTargetAndCellRoundTrips) {
  const GoalInfo in{RobotId(1), 6, vorex::Pose2{2.0, 3.0, 1.0}, {{0, 0}, {4, 0}, {4, 4}, {0, 4}}};
  const Decoded<GoalInfo> out = FromWire(ThroughAFrame(ToWire(in)));
  ASSERT_TRUE(out.ok()) << out.error().ToString();
  EXPECT_EQ(out.value().robot, RobotId(1));
  EXPECT_EQ(out.value().step, 6);
  EXPECT_EQ(out.value().target, in.target);
  EXPECT_EQ(out.value().cell, in.cell);
}

TEST(ConvertTest, GoalWithoutTargetRoundTrips) {
  const Goal wire = ToWire(GoalInfo{RobotId(0), 9, std::nullopt, {}});
  EXPECT_FALSE(wire.has_target());
  const Decoded<GoalInfo> out = FromWire(ThroughAFrame(wire));
  ASSERT_TRUE(out.ok()) << out.error().ToString();
  EXPECT_EQ(out.value().step, 9);
  EXPECT_FALSE(out.value().target.has_value());
  EXPECT_TRUE(out.value().cell.empty());
}

TEST(ConvertTest, EveryNoTargetReasonAndCellKindCrossesTheWire) {
  for (const NoTargetReason reason :
       {NoTargetReason::kDone, NoTargetReason::kNoFrontier, NoTargetReason::kOutOfTime,
        NoTargetReason::kPaused, NoTargetReason::kStopped, NoTargetReason::kOutOfService,
        NoTargetReason::kReturnedHome}) {
    GoalInfo in{RobotId(1), 4, std::nullopt, {}};
    in.no_target = reason;
    in.cell_kind = CellKind::kGeodesic;
    const Decoded<GoalInfo> out = FromWire(ThroughAFrame(ToWire(in)));
    ASSERT_TRUE(out.ok()) << out.error().ToString();
    EXPECT_EQ(out.value().no_target, reason) << vorex::ToString(reason);
    EXPECT_EQ(out.value().cell_kind, CellKind::kGeodesic);
  }
  // A Goal with a target has no reason, whatever the caller left in the field.
  GoalInfo with{RobotId(1), 5, vorex::Pose2{1.0, 2.0, 0.0}, {}};
  with.no_target = NoTargetReason::kDone;
  EXPECT_EQ(ToWire(with).no_target_reason(), Goal::NO_TARGET_REASON_UNSPECIFIED);
  EXPECT_EQ(FromWire(ToWire(with)).value().no_target, NoTargetReason::kNone);
}

TEST(ConvertTest, ATargetlessGoalFromAnOlderOrNewerServerReadsAsNoFrontier) {
  Goal older;  // no reason: what a server before the field sends
  older.set_step(3);
  EXPECT_EQ(FromWire(older).value().no_target, NoTargetReason::kNoFrontier);
  Goal newer;  // a reason this build does not know
  newer.set_step(3);
  newer.set_no_target_reason(static_cast<Goal::NoTargetReason>(42));
  newer.set_cell_kind(static_cast<Goal::CellKind>(42));
  EXPECT_EQ(FromWire(ThroughAFrame(newer)).value().no_target, NoTargetReason::kNoFrontier);
  EXPECT_EQ(FromWire(ThroughAFrame(newer)).value().cell_kind, CellKind::kNone);
}

TEST(ConvertTest, EveryFinalGoalStatusRoundTrips) {
  for (GoalStatus s : {GoalStatus::kReached, GoalStatus::kUnreachable, GoalStatus::kBlocked,
                       GoalStatus::kTimedOut}) {
    const Decoded<OutcomeInfo> out =
        FromWire(ThroughAFrame(ToWire(OutcomeInfo{RobotId(3), s, 8.0})));
    ASSERT_TRUE(out.ok()) << out.error().ToString();
    EXPECT_EQ(out.value().status, s) << ToString(s);
    EXPECT_EQ(out.value().robot, RobotId(3));
    EXPECT_EQ(out.value().stamp_s, 8.0);
  }
  EXPECT_EQ(ToWire(GoalStatus::kActive), GoalOutcome::STATUS_UNSPECIFIED);
}

TEST(ConvertTest, SampleMessagesDecode) {
  EXPECT_TRUE(FromWire(testing::SampleHello().hello()).ok());
  EXPECT_TRUE(FromWire(testing::SampleObservation().observation(), 8).ok());
  EXPECT_TRUE(FromWire(testing::SampleGoalRequest().goal_request()).ok());
  EXPECT_TRUE(FromWire(testing::SampleGoalOutcome().goal_outcome()).ok());
  EXPECT_TRUE(FromWire(testing::SampleWelcome().welcome()).ok());
  EXPECT_TRUE(FromWire(testing::SampleGoal().goal()).ok());
  EXPECT_TRUE(FromWire(testing::SampleGoalWithoutTarget().goal()).ok());
}

TEST(ConvertTest, WrapsAYawOutsideMinusPiToPi) {
  Pose2 wire;
  wire.set_yaw(3.0 * std::numbers::pi / 2.0);
  const Decoded<vorex::Pose2> out = FromWire(wire, "pose");
  ASSERT_TRUE(out.ok());
  EXPECT_NEAR(out.value().yaw, -std::numbers::pi / 2.0, 1e-12);
  wire.set_yaw(std::numbers::pi);
  EXPECT_NEAR(FromWire(wire, "pose").value().yaw, -std::numbers::pi, 1e-12);
}

// ---------------------------------------------------------------------------------------
// Validation: each bad field is named.

template <class T>
std::string FieldOf(const Decoded<T>& decoded) {
  return decoded.ok() ? "(accepted)" : decoded.error().field;
}

struct HelloCase {
  const char* name;
  std::function<void(Hello&)> spoil;
  const char* field;
};

TEST(ConvertValidationTest, HelloNamesTheBadField) {
  const std::vector<HelloCase> cases = {
      {"no version", [](Hello& h) { h.set_protocol_version(0); }, "hello.protocol_version"},
      {"later version", [](Hello& h) { h.set_protocol_version(3); }, "hello.protocol_version"},
      {"no name", [](Hello& h) { h.clear_robot_name(); }, "hello.robot_name"},
      {"name with space", [](Hello& h) { h.set_robot_name("robot 0"); }, "hello.robot_name"},
      {"name with digit first", [](Hello& h) { h.set_robot_name("0robot"); }, "hello.robot_name"},
      {"name too long", [](Hello& h) { h.set_robot_name(std::string(65, 'r')); },
       "hello.robot_name"},
      {"no spec", [](Hello& h) { h.clear_spec(); }, "hello.spec"},
      {"zero radius", [](Hello& h) { h.mutable_spec()->set_radius(0.0); }, "hello.spec.radius"},
      {"NaN speed", [](Hello& h) { h.mutable_spec()->set_max_linear_speed(kNaN); },
       "hello.spec.max_linear_speed"},
      {"negative accel", [](Hello& h) { h.mutable_spec()->set_max_angular_accel(-1.0); },
       "hello.spec.max_angular_accel"},
      {"no lidar", [](Hello& h) { h.mutable_spec()->clear_lidar(); }, "hello.spec.lidar"},
      {"zero beams", [](Hello& h) { h.mutable_spec()->mutable_lidar()->set_beams(0); },
       "hello.spec.lidar.beams"},
      {"too many beams",
       [](Hello& h) { h.mutable_spec()->mutable_lidar()->set_beams(kMaxBeams + 1); },
       "hello.spec.lidar.beams"},
      {"range_max below range_min",
       [](Hello& h) { h.mutable_spec()->mutable_lidar()->set_range_max(0.1); },
       "hello.spec.lidar.range_max"},
      {"infinite angle_min",
       [](Hello& h) { h.mutable_spec()->mutable_lidar()->set_angle_min(kInf); },
       "hello.spec.lidar.angle_min"},
      {"negative noise",
       [](Hello& h) { h.mutable_spec()->mutable_lidar()->set_range_noise_stddev(-0.1); },
       "hello.spec.lidar.range_noise_stddev"},
      {"no start pose", [](Hello& h) { h.clear_start_pose(); }, "hello.start_pose"},
      {"NaN start x", [](Hello& h) { h.mutable_start_pose()->set_x(kNaN); }, "hello.start_pose.x"},
      {"infinite start yaw", [](Hello& h) { h.mutable_start_pose()->set_yaw(-kInf); },
       "hello.start_pose.yaw"},
  };
  for (const HelloCase& c : cases) {
    Hello hello = testing::SampleHello().hello();
    c.spoil(hello);
    EXPECT_EQ(FieldOf(FromWire(hello)), c.field) << c.name;
  }
}

struct ObservationCase {
  const char* name;
  std::function<void(Observation&)> spoil;
  const char* field;
};

TEST(ConvertValidationTest, ObservationNamesTheBadField) {
  const std::vector<ObservationCase> cases = {
      {"NaN stamp", [](Observation& o) { o.set_stamp_s(kNaN); }, "observation.stamp_s"},
      {"no pose", [](Observation& o) { o.clear_pose(); }, "observation.pose"},
      {"NaN x", [](Observation& o) { o.mutable_pose()->set_x(kNaN); }, "observation.pose.x"},
      {"infinite y", [](Observation& o) { o.mutable_pose()->set_y(kInf); }, "observation.pose.y"},
      {"NaN yaw", [](Observation& o) { o.mutable_pose()->set_yaw(kNaN); }, "observation.pose.yaw"},
      {"no scan", [](Observation& o) { o.clear_scan(); }, "observation.scan"},
      {"zero increment", [](Observation& o) { o.mutable_scan()->set_angle_increment(0.0); },
       "observation.scan.angle_increment"},
      {"NaN angle_min", [](Observation& o) { o.mutable_scan()->set_angle_min(kNaN); },
       "observation.scan.angle_min"},
      {"negative range_min", [](Observation& o) { o.mutable_scan()->set_range_min(-1.0); },
       "observation.scan.range_min"},
      {"infinite range_max", [](Observation& o) { o.mutable_scan()->set_range_max(kInf); },
       "observation.scan.range_max"},
      {"one range short", [](Observation& o) { o.mutable_scan()->mutable_ranges()->RemoveLast(); },
       "observation.scan.ranges"},
      {"one range long", [](Observation& o) { o.mutable_scan()->add_ranges(1.0f); },
       "observation.scan.ranges"},
      {"negative range", [](Observation& o) { o.mutable_scan()->set_ranges(7, -0.5f); },
       "observation.scan.ranges[7]"},
      {"smallest negative range",
       [](Observation& o) {
         o.mutable_scan()->set_ranges(3, -std::numeric_limits<float>::denorm_min());
       },
       "observation.scan.ranges[3]"},
  };
  for (const ObservationCase& c : cases) {
    Observation observation = testing::SampleObservation().observation();
    c.spoil(observation);
    EXPECT_EQ(FieldOf(FromWire(observation, 8)), c.field) << c.name;
  }
}

TEST(ConvertValidationTest, Rep117RangesAreAcceptedAndKeptAsTheyAre) {
  // What ROS 2 LiDAR drivers publish (REP-117): +Inf for no return within range, -Inf for an
  // object too close, NaN for an invalid reading.
  constexpr float kPlusInf = std::numeric_limits<float>::infinity();
  constexpr float kNaNf = std::numeric_limits<float>::quiet_NaN();
  Observation observation = testing::SampleObservation().observation();
  observation.mutable_scan()->set_ranges(0, kPlusInf);
  observation.mutable_scan()->set_ranges(1, -kPlusInf);
  observation.mutable_scan()->set_ranges(2, kNaNf);
  const Decoded<ObservationInfo> out = FromWire(observation, 8);
  ASSERT_TRUE(out.ok()) << out.error().ToString();
  const std::vector<float>& ranges = out.value().scan.ranges;
  ASSERT_EQ(ranges.size(), 8u);
  EXPECT_EQ(ranges[0], kPlusInf);
  EXPECT_EQ(ranges[1], -kPlusInf);
  EXPECT_TRUE(std::isnan(ranges[2]));
  for (int i = 3; i < 8; ++i) EXPECT_EQ(ranges[i], observation.scan().ranges(i)) << i;
}

TEST(ConvertValidationTest, WrongScanLengthSaysBothCounts) {
  const Decoded<ObservationInfo> out = FromWire(testing::SampleObservation().observation(), 720);
  ASSERT_FALSE(out.ok());
  EXPECT_EQ(out.error().ToString(),
            "observation.scan.ranges: has 8 ranges, the robot declared 720 beams");
}

TEST(ConvertValidationTest, NaNSaysNaN) {
  Observation o = testing::SampleObservation().observation();
  o.mutable_pose()->set_x(kNaN);
  EXPECT_EQ(FromWire(o, 8).error().ToString(), "observation.pose.x: is NaN");
  o.mutable_pose()->set_x(kInf);
  EXPECT_EQ(FromWire(o, 8).error().ToString(), "observation.pose.x: is infinite");
}

TEST(ConvertValidationTest, MapGeometryNamesTheBadField) {
  const auto field_with = [](const std::function<void(MapGeometry&)>& spoil) {
    MapGeometry g = testing::SampleWelcome().welcome().map();
    spoil(g);
    return FieldOf(FromWire(g, "welcome.map"));
  };
  EXPECT_EQ(field_with([](MapGeometry& g) { g.set_resolution(0.0); }), "welcome.map.resolution");
  EXPECT_EQ(field_with([](MapGeometry& g) { g.set_resolution(-0.05); }), "welcome.map.resolution");
  EXPECT_EQ(field_with([](MapGeometry& g) { g.set_resolution(kNaN); }), "welcome.map.resolution");
  EXPECT_EQ(field_with([](MapGeometry& g) { g.clear_origin(); }), "welcome.map.origin");
  EXPECT_EQ(field_with([](MapGeometry& g) { g.mutable_origin()->set_y(kInf); }),
            "welcome.map.origin.y");
  EXPECT_EQ(field_with([](MapGeometry& g) { g.set_width(0); }), "welcome.map.width");
  EXPECT_EQ(field_with([](MapGeometry& g) { g.set_height(0); }), "welcome.map.height");
  EXPECT_EQ(field_with([](MapGeometry& g) {
              g.set_width(1u << 15);
              g.set_height(1u << 15);
            }),
            "welcome.map");
}

// Found by fuzz/convert_fuzzer: sides near 2^32 overflowed the cell count in int64 (undefined
// behaviour; in release a negative count that passed the limit and opened a "-1x-1" map).
TEST(ConvertValidationTest, TheLargestSidesAreRefusedNotOverflowed) {
  MapGeometry g = testing::SampleWelcome().welcome().map();
  g.set_width(0xFFFFFFFFu);
  g.set_height(0xFFFFFFFFu);
  const Decoded<GridGeometry> out = FromWire(g, "hello.map_hint");
  ASSERT_FALSE(out.ok());
  EXPECT_EQ(out.error().field, "hello.map_hint");
  EXPECT_NE(out.error().ToString().find("18446744065119617025"), std::string::npos)
      << out.error().ToString();
}

TEST(ConvertValidationTest, NegativeResolutionIsExplained) {
  MapGeometry g = testing::SampleWelcome().welcome().map();
  g.set_resolution(-0.05);
  EXPECT_EQ(FromWire(g, "welcome.map").error().ToString(),
            "welcome.map.resolution: must be > 0, got -0.05");
}

TEST(ConvertValidationTest, WelcomeNamesTheBadField) {
  Welcome w = testing::SampleWelcome().welcome();
  w.clear_map();
  EXPECT_EQ(FieldOf(FromWire(w)), "welcome.map");
  w = testing::SampleWelcome().welcome();
  w.set_protocol_version(0);
  EXPECT_EQ(FieldOf(FromWire(w)), "welcome.protocol_version");
  w = testing::SampleWelcome().welcome();
  w.set_robot_id(0x80000000u);
  EXPECT_EQ(FieldOf(FromWire(w)), "welcome.robot_id");
  w = testing::SampleWelcome().welcome();
  w.set_silence_timeout_s(-1.0);
  EXPECT_EQ(FieldOf(FromWire(w)), "welcome.silence_timeout_s");
}

TEST(ConvertValidationTest, OutcomeRejectsMissingAndUnknownStatus) {
  GoalOutcome o = testing::SampleGoalOutcome().goal_outcome();
  o.set_status(GoalOutcome::STATUS_UNSPECIFIED);
  EXPECT_EQ(FromWire(o).error().ToString(), "goal_outcome.status: missing");
  o.set_status(static_cast<GoalOutcome::Status>(42));  // a proto3 enum keeps unknown values
  EXPECT_EQ(FromWire(o).error().ToString(), "goal_outcome.status: unknown value 42");
  o = testing::SampleGoalOutcome().goal_outcome();
  o.set_stamp_s(kInf);
  EXPECT_EQ(FieldOf(FromWire(o)), "goal_outcome.stamp_s");
}

TEST(ConvertValidationTest, UnknownStatusFromTheWireIsRejected) {
  // Status 42 as a later version's client would send it: field 2, varint 42.
  GoalOutcome o;
  ASSERT_TRUE(o.ParseFromString(std::string("\x08\x01\x10\x2a", 4)));
  EXPECT_EQ(FieldOf(FromWire(o)), "goal_outcome.status");
}

TEST(ConvertValidationTest, GoalRequestNamesTheBadField) {
  GoalRequest r = testing::SampleGoalRequest().goal_request();
  r.set_stamp_s(kNaN);
  EXPECT_EQ(FieldOf(FromWire(r)), "goal_request.stamp_s");
  r = testing::SampleGoalRequest().goal_request();
  r.set_robot_id(0xffffffffu);
  EXPECT_EQ(FieldOf(FromWire(r)), "goal_request.robot_id");
}

TEST(ConvertValidationTest, GoalNamesTheBadField) {
  Goal g = testing::SampleGoal().goal();
  g.mutable_target()->set_yaw(kNaN);
  EXPECT_EQ(FieldOf(FromWire(g)), "goal.target.yaw");
  g = testing::SampleGoal().goal();
  g.mutable_cell(1)->set_x(kInf);
  EXPECT_EQ(FieldOf(FromWire(g)), "goal.cell[1].x");
  g = testing::SampleGoal().goal();
  g.mutable_cell()->DeleteSubrange(2, 2);
  EXPECT_EQ(FieldOf(FromWire(g)), "goal.cell");
  g = testing::SampleGoal().goal();
  g.set_step(0x80000000u);
  EXPECT_EQ(FieldOf(FromWire(g)), "goal.step");
}

}  // namespace
}  // namespace vorex::wire
