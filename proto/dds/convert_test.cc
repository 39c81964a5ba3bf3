#include "proto/dds/convert.h"

#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstddef>
#include <limits>
#include <numbers>
#include <random>
#include <utility>
#include <vector>

#include "proto/convert.h"
#include "proto/dds/vorex_msgs_v1.h"
#include "proto/framing.h"
#include "proto/wire_samples.h"

namespace vorex::dds {
namespace {

using google::protobuf::util::MessageDifferencer;
namespace samples = wire::testing;

// Sets every field of "message" (and of the messages in it, and two elements of every
// repeated field) to a value that is not its default, so that a field added to vorex.proto
// and not to the IDL fails the round trips below.
void FillEveryField(google::protobuf::Message* message) {
  using google::protobuf::FieldDescriptor;
  const google::protobuf::Descriptor* d = message->GetDescriptor();
  const google::protobuf::Reflection* r = message->GetReflection();
  for (int i = 0; i < d->field_count(); ++i) {
    const FieldDescriptor* f = d->field(i);
    const int n = f->is_repeated() ? 2 : 1;
    for (int k = 0; k < n; ++k) {
      const bool rep = f->is_repeated();
      switch (f->cpp_type()) {
        case FieldDescriptor::CPPTYPE_INT32:
          rep ? r->AddInt32(message, f, 3) : r->SetInt32(message, f, 3);
          break;
        case FieldDescriptor::CPPTYPE_INT64:
          rep ? r->AddInt64(message, f, 3) : r->SetInt64(message, f, 3);
          break;
        case FieldDescriptor::CPPTYPE_UINT32:
          rep ? r->AddUInt32(message, f, 3) : r->SetUInt32(message, f, 3);
          break;
        case FieldDescriptor::CPPTYPE_UINT64:
          rep ? r->AddUInt64(message, f, 3) : r->SetUInt64(message, f, 3);
          break;
        case FieldDescriptor::CPPTYPE_DOUBLE:
          rep ? r->AddDouble(message, f, 2.5) : r->SetDouble(message, f, 2.5);
          break;
        case FieldDescriptor::CPPTYPE_FLOAT:
          rep ? r->AddFloat(message, f, 1.5f) : r->SetFloat(message, f, 1.5f);
          break;
        case FieldDescriptor::CPPTYPE_BOOL:
          rep ? r->AddBool(message, f, true) : r->SetBool(message, f, true);
          break;
        case FieldDescriptor::CPPTYPE_STRING:
          rep ? r->AddString(message, f, "x") : r->SetString(message, f, "x");
          break;
        case FieldDescriptor::CPPTYPE_ENUM: {
          const int value = f->enum_type()->value(f->enum_type()->value_count() - 1)->number();
          rep ? r->AddEnumValue(message, f, value) : r->SetEnumValue(message, f, value);
          break;
        }
        case FieldDescriptor::CPPTYPE_MESSAGE:
          FillEveryField(rep ? r->AddMessage(message, f) : r->MutableMessage(message, f));
          break;
      }
    }
  }
}

wire::LidarSpec Declared(const wire::ClientMessage& hello) { return hello.hello().spec().lidar(); }

TEST(DdsConvertTest, HelloRoundTripsEveryField) {
  wire::ClientMessage hello = samples::SampleHello();
  hello.mutable_hello()->set_fleet_size(4);
  hello.mutable_hello()->set_episode_seed(77);
  wire::MapGeometry* hint = hello.mutable_hello()->mutable_map_hint();
  hint->set_resolution(0.05);
  hint->mutable_origin()->set_x(-3.5);
  hint->mutable_origin()->set_y(2.25);
  hint->set_width(400);
  hint->set_height(300);
  const Sample<HelloMsg> sample = ToDds(hello.hello(), 1, true);
  EXPECT_EQ(sample.msg.seq, 1u);
  EXPECT_TRUE(sample.msg.await_discovery);
  EXPECT_TRUE(MessageDifferencer::Equals(FromDds(sample.msg), hello));
}

TEST(DdsConvertTest, EveryFieldOfEveryMessageCrossesDds) {
  const Address to{"robot0", Guid{9}, 1};
  const Order order{2, 3};
  auto check = [](const google::protobuf::Message& sent, const google::protobuf::Message& got) {
    EXPECT_TRUE(MessageDifferencer::Equals(sent, got))
        << "sent " << sent.ShortDebugString() << "\n got " << got.ShortDebugString();
  };
  wire::ClientMessage m;
  FillEveryField(m.mutable_hello());
  check(m, FromDds(ToDds(m.hello(), 1, true).msg));
  m.mutable_hello()->clear_start_pose();  // an odom robot's
  check(m, FromDds(OdomHello(m.hello(), 1, true).msg));
  FillEveryField(m.mutable_goal_request());
  check(m, FromDds(ToDds(m.goal_request(), "r", order).msg));
  FillEveryField(m.mutable_goal_outcome());
  check(m, FromDds(ToDds(m.goal_outcome(), "r", order).msg));
  FillEveryField(m.mutable_report());
  check(m, FromDds(ToDds(m.report(), "r", order).msg));
  FillEveryField(m.mutable_bye());
  check(m, FromDds(ToDds(m.bye(), "r", order).msg));
  wire::Observation o;
  FillEveryField(&o);
  o.mutable_pose()->set_yaw(0.5);  // a quaternion's yaw is in [-pi, pi]
  const ObservationSamples samples = ToDds(o, "r");
  check(o, FromDds(samples.scan.msg, samples.pose.msg, o.robot_id(), std::nullopt));

  wire::ServerMessage s;
  FillEveryField(s.mutable_welcome());
  check(s, FromDds(ToDds(s.welcome(), to).msg));
  // An odom robot's Goal (OdomGoal_): every field, with a target and without.
  FillEveryField(s.mutable_goal());
  check(s, FromDds(OdomGoal(s.goal(), to).msg));
  s.mutable_goal()->clear_target();
  s.mutable_goal()->clear_odom_target();
  check(s, FromDds(OdomGoal(s.goal(), to).msg));
  // Goal_, version 1's type, for robots with a start pose: their goals are in "map" and have
  // no odom target (vorex.proto), and a Goal with a target carries no reason (it has none)
  // and, over Goal_, no cell kind.
  FillEveryField(s.mutable_goal());
  s.mutable_goal()->clear_no_target_reason();
  s.mutable_goal()->clear_cell_kind();
  s.mutable_goal()->clear_frame();
  s.mutable_goal()->clear_odom_target();
  check(s, FromDds(ToDds(s.goal(), to).msg));
  s.mutable_goal()->clear_target();
  s.mutable_goal()->set_no_target_reason(wire::Goal::OUT_OF_TIME);
  s.mutable_goal()->set_cell_kind(wire::Goal::GEODESIC);
  check(s, FromDds(ToDds(s.goal(), to).msg));
  FillEveryField(s.mutable_alignment());
  check(s, FromDds(ToDds(s.alignment(), to).msg));
  s.mutable_alignment()->set_aligned(false);
  s.mutable_alignment()->clear_map_from_odom();
  check(s, FromDds(ToDds(s.alignment(), to).msg));
  FillEveryField(s.mutable_error());
  // request_id answers an operator's command, and operators speak TCP only: DDS's Error_ stays
  // version 1's type and does not carry it.
  s.mutable_error()->clear_request_id();
  check(s, FromDds(ToDds(s.error(), to).msg));
  FillEveryField(s.mutable_bye());
  check(s, FromDds(ToDds(s.bye(), to).msg));
}

// Goal_ is version 1's type, member for member: a robot built against the old messages
// matches it and is served unchanged (a member more would make a final type it does not match).
struct GoalVersion1 {
  char* robot_name;
  uint8_t participant_guid[16];
  uint32_t seq;
  uint32_t robot_id;
  uint32_t step;
  bool has_target;
  geometry_msgs_msg_dds__Pose2D_ target;
  dds_sequence_vorex_msgs_msg_dds__Point2_ cell;
};
static_assert(sizeof(GoalVersion1) == sizeof(GoalMsg));
static_assert(offsetof(GoalVersion1, cell) == offsetof(GoalMsg, cell));
static_assert(sizeof(vorex_msgs_v1_msg_dds__Goal_) == sizeof(GoalMsg));
static_assert(sizeof(vorex_msgs_v1_msg_dds__Hello_) == sizeof(HelloMsg));
static_assert(offsetof(vorex_msgs_v1_msg_dds__Hello_, await_discovery) ==
              offsetof(HelloMsg, await_discovery));

// The XTypes minimal TypeIdentifier (EK_MINIMAL, then the 14-byte hash of the minimal
// TypeObject, which holds the members' types and name hashes but no type name) in the
// TypeInformation Cyclone announces for the type of "descriptor": what a peer's type must equal
// (or be assignable to) for its endpoints to match. Empty when the descriptor has none.
std::vector<uint8_t> MinimalTypeId(const dds_topic_descriptor_t& descriptor) {
  // TypeInformation (XCDR2, appendable): DHEADER, EMHEADER of "minimal" with NEXTINT, DHEADER
  // of TypeIdentifierWithDependencies, DHEADER of TypeIdentifierWithSize, TypeIdentifier.
  constexpr size_t kAt = 20, kSize = 15;
  constexpr uint8_t kEkMinimal = 0xf1;
  const dds_type_meta_ser& info = descriptor.type_information;
  if (info.data == nullptr || info.sz < kAt + kSize || info.data[kAt] != kEkMinimal) return {};
  return std::vector<uint8_t>(info.data + kAt, info.data + kAt + kSize);
}

TEST(DdsConvertTest, TheTypesOfVersion1RobotsAreUnchanged) {
  // Every type a version-1 robot uses against the frozen copy of version 1's
  // (testdata/vorex_msgs_v1.idl): the same minimal type, so an old robot's endpoints still
  // match and its samples mean what they meant. Version 2 adds types on topics of their own.
  const std::vector<std::pair<const dds_topic_descriptor_t*, const dds_topic_descriptor_t*>> pairs =
      {
          {&vorex_msgs_msg_dds__Hello__desc, &vorex_msgs_v1_msg_dds__Hello__desc},
          {&vorex_msgs_msg_dds__GoalRequest__desc, &vorex_msgs_v1_msg_dds__GoalRequest__desc},
          {&vorex_msgs_msg_dds__GoalOutcome__desc, &vorex_msgs_v1_msg_dds__GoalOutcome__desc},
          {&vorex_msgs_msg_dds__EpisodeReport__desc, &vorex_msgs_v1_msg_dds__EpisodeReport__desc},
          {&vorex_msgs_msg_dds__Bye__desc, &vorex_msgs_v1_msg_dds__Bye__desc},
          {&vorex_msgs_msg_dds__Welcome__desc, &vorex_msgs_v1_msg_dds__Welcome__desc},
          {&vorex_msgs_msg_dds__Goal__desc, &vorex_msgs_v1_msg_dds__Goal__desc},
          {&vorex_msgs_msg_dds__Error__desc, &vorex_msgs_v1_msg_dds__Error__desc},
          {&vorex_msgs_msg_dds__ServerBye__desc, &vorex_msgs_v1_msg_dds__ServerBye__desc},
      };
  for (const auto& [now, v1] : pairs) {
    const std::vector<uint8_t> id = MinimalTypeId(*now);
    ASSERT_FALSE(id.empty()) << now->m_typename << ": no type information";
    EXPECT_EQ(id, MinimalTypeId(*v1)) << now->m_typename << " is not version 1's type";
    EXPECT_EQ(now->m_size, v1->m_size) << now->m_typename;
  }
  // The check can tell types apart: a type with a member more (OdomGoal_ is Goal_ and five
  // members) is another minimal type.
  EXPECT_NE(MinimalTypeId(vorex_msgs_msg_dds__OdomGoal__desc),
            MinimalTypeId(vorex_msgs_msg_dds__Goal__desc));
  EXPECT_NE(MinimalTypeId(vorex_msgs_msg_dds__OdomHello__desc),
            MinimalTypeId(vorex_msgs_msg_dds__Hello__desc));
}

TEST(DdsConvertTest, AnOdomRobotsHelloHasNoStartPoseAndItsPosesAreInItsOdomFrame) {
  wire::ClientMessage hello = samples::SampleHello();
  ASSERT_TRUE(hello.hello().has_start_pose());
  const Sample<OdomHelloMsg> sample = OdomHello(hello.hello(), 1, true);
  EXPECT_EQ(sample.msg.seq, 1u);
  EXPECT_TRUE(sample.msg.await_discovery);
  const wire::ClientMessage back = FromDds(sample.msg);
  EXPECT_FALSE(back.hello().has_start_pose());
  hello.mutable_hello()->clear_start_pose();
  EXPECT_TRUE(MessageDifferencer::Equals(back, hello)) << back.DebugString();

  const wire::ClientMessage observation = samples::SampleObservation();
  const ObservationSamples s = ToDds(observation.observation(), "robot0", OdomFrame("robot0"));
  EXPECT_STREQ(s.pose.msg.header.frame_id, "robot0/odom");
  EXPECT_STREQ(s.scan.msg.header.frame_id, "robot0/base_link");
}

TEST(DdsConvertTest, AnOdomRobotsNavGoalIsItsOdomTargetInItsOdomFrame) {
  wire::Goal goal;
  goal.set_robot_id(1);
  goal.mutable_target()->set_x(2.0);
  goal.mutable_target()->set_yaw(-0.5);
  goal.set_frame(wire::Goal::ODOM);
  *goal.mutable_odom_target() = goal.target();
  const Sample<PoseStampedMsg> odom = GoalPose(goal, "robot1");
  EXPECT_STREQ(odom.msg.header.frame_id, "robot1/odom");
  EXPECT_EQ(odom.msg.pose.position.x, 2.0);
  EXPECT_EQ(QuaternionToYaw(odom.msg.pose.orientation), -0.5);
  // Aligned: the target is in "map", Nav2's goal still the odom target in its odom frame.
  goal.set_frame(wire::Goal::MAP);
  goal.mutable_target()->set_x(7.0);
  goal.mutable_target()->set_yaw(1.0);
  const Sample<PoseStampedMsg> aligned = GoalPose(goal, "robot1");
  EXPECT_STREQ(aligned.msg.header.frame_id, "robot1/odom");
  EXPECT_EQ(aligned.msg.pose.position.x, 2.0);
  EXPECT_EQ(QuaternionToYaw(aligned.msg.pose.orientation), -0.5);
  // A robot with a start pose: the target, in "map".
  const wire::Goal odom_target = goal;
  goal.clear_odom_target();
  const Sample<PoseStampedMsg> map = GoalPose(goal, "robot1");
  EXPECT_STREQ(map.msg.header.frame_id, "map");
  EXPECT_EQ(map.msg.pose.position.x, 7.0);
  goal = odom_target;

  const Sample<OdomGoalMsg> sample = OdomGoal(goal, Address{"robot1", Guid{7}, 3});
  EXPECT_TRUE(AddressedTo(sample.msg.robot_name, sample.msg.participant_guid, "robot1", Guid{7}));
  EXPECT_EQ(sample.msg.seq, 3u);
  EXPECT_EQ(sample.msg.frame, 0u);
  EXPECT_TRUE(sample.msg.has_odom_target);
  const wire::Decoded<wire::GoalInfo> info = wire::FromWire(FromDds(sample.msg).goal());
  ASSERT_TRUE(info.ok()) << info.error().ToString();
  EXPECT_EQ(info.value().frame, GoalFrame::kMap);
  ASSERT_TRUE(info.value().odom_target.has_value());
  EXPECT_EQ(info.value().odom_target->x, 2.0);
}

TEST(DdsConvertTest, AnAlignmentIsTheTfFromMapToTheRobotsOdomFrame) {
  wire::MapAlignment alignment;
  alignment.set_robot_id(2);
  alignment.set_aligned(true);
  alignment.mutable_map_from_odom()->set_x(3.25);
  alignment.mutable_map_from_odom()->set_y(-1.5);
  alignment.mutable_map_from_odom()->set_yaw(std::numbers::pi / 2);
  alignment.set_score(0.75);
  alignment.set_stamp_s(12.5);
  const Sample<TFMessageMsg> tf = MapToOdomTf(alignment, "robot2");
  ASSERT_EQ(tf.msg.transforms._length, 1u);
  const TransformStampedMsg& t = tf.msg.transforms._buffer[0];
  EXPECT_STREQ(t.header.frame_id, "map");
  EXPECT_STREQ(t.child_frame_id, "robot2/odom");
  EXPECT_EQ(t.header.stamp.sec, 12);
  EXPECT_EQ(t.header.stamp.nanosec, 500000000u);
  EXPECT_EQ(t.transform.translation.x, 3.25);
  EXPECT_EQ(t.transform.translation.y, -1.5);
  EXPECT_EQ(t.transform.translation.z, 0.0);
  EXPECT_EQ(t.transform.rotation.x, 0.0);
  EXPECT_EQ(t.transform.rotation.y, 0.0);
  EXPECT_NEAR(t.transform.rotation.z, std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(t.transform.rotation.w, std::sqrt(0.5), 1e-15);
  EXPECT_EQ(QuaternionToYaw(t.transform.rotation), std::numbers::pi / 2);
}

TEST(DdsConvertTest, AGoalWithoutTargetCarriesItsReasonWhereOlderPeersIgnoreIt) {
  wire::Goal goal;
  goal.set_robot_id(2);
  goal.set_step(7);
  goal.set_no_target_reason(wire::Goal::NO_FRONTIER);
  const Sample<GoalMsg> sample = ToDds(goal, Address{"robot2", Guid{1}, 4});
  // What a version-1 peer reads: no target, no cell (it ignores "target").
  EXPECT_FALSE(sample.msg.has_target);
  EXPECT_EQ(sample.msg.cell._length, 0u);
  EXPECT_EQ(sample.msg.target.x, 2.0);  // NO_FRONTIER
  EXPECT_EQ(sample.msg.target.y, 0.0);  // CELL_KIND_NONE
  const wire::ServerMessage back = FromDds(sample.msg);
  EXPECT_EQ(back.goal().no_target_reason(), wire::Goal::NO_FRONTIER);
  EXPECT_EQ(wire::FromWire(back.goal()).value().no_target, NoTargetReason::kNoFrontier);
}

TEST(DdsConvertTest, AnOlderServersGoalWithoutTargetReadsAsNoFrontier) {
  GoalMsg old{};
  old.robot_id = 1;
  old.step = 3;
  old.has_target = false;  // "target" all zeros, as a version-1 server sends it
  const wire::ServerMessage m = FromDds(old);
  EXPECT_EQ(m.goal().no_target_reason(), wire::Goal::NO_TARGET_REASON_UNSPECIFIED);
  EXPECT_EQ(m.goal().cell_kind(), wire::Goal::CELL_KIND_NONE);
  EXPECT_EQ(wire::FromWire(m.goal()).value().no_target, NoTargetReason::kNoFrontier);
  // Garbage where the reason would be is no reason either.
  old.target.x = 2.5;
  EXPECT_EQ(FromDds(old).goal().no_target_reason(), wire::Goal::NO_TARGET_REASON_UNSPECIFIED);
  old.target.x = 99.0;
  EXPECT_EQ(FromDds(old).goal().no_target_reason(), wire::Goal::NO_TARGET_REASON_UNSPECIFIED);
}

TEST(DdsConvertTest, HelloWithoutMapHintHasNone) {
  const wire::ClientMessage hello = samples::SampleHello();
  ASSERT_FALSE(hello.hello().has_map_hint());
  EXPECT_FALSE(FromDds(ToDds(hello.hello(), 1, false).msg).hello().has_map_hint());
}

TEST(DdsConvertTest, SessionMessagesRoundTripWithTheirOrder) {
  const Order order{5, 12};
  const wire::ClientMessage request = samples::SampleGoalRequest();
  const Sample<GoalRequestMsg> r = ToDds(request.goal_request(), "robot0", order);
  EXPECT_STREQ(r.msg.robot_name, "robot0");
  EXPECT_EQ(r.msg.seq, 5u);
  EXPECT_EQ(r.msg.observations_before, 12u);
  EXPECT_TRUE(MessageDifferencer::Equals(FromDds(r.msg), request));

  const wire::ClientMessage outcome = samples::SampleGoalOutcome();
  EXPECT_TRUE(
      MessageDifferencer::Equals(FromDds(ToDds(outcome.goal_outcome(), "r", order).msg), outcome));
  const wire::ClientMessage bye = samples::SampleClientBye();
  EXPECT_TRUE(MessageDifferencer::Equals(FromDds(ToDds(bye.bye(), "r", order).msg), bye));

  wire::ClientMessage report;
  wire::EpisodeReport* rep = report.mutable_report();
  rep->set_robot_id(1);
  rep->set_end(wire::EpisodeReport::STALLED);
  rep->set_steps(31);
  rep->set_time_s(123.25);
  rep->set_true_coverage(0.875);
  rep->set_overlap(0.125);
  rep->set_path_m(42.5);
  EXPECT_TRUE(MessageDifferencer::Equals(FromDds(ToDds(report.report(), "r", order).msg), report));
}

TEST(DdsConvertTest, UnknownEnumValuesReachTheServerAsSent) {
  wire::GoalOutcome outcome;
  Sample<GoalOutcomeMsg> s = ToDds(outcome, "r", {});
  s.msg.status = 77;
  EXPECT_EQ(static_cast<int>(FromDds(s.msg).goal_outcome().status()), 77);
}

TEST(DdsConvertTest, ObservationRoundTripsRangesAndPoseExactly) {
  const wire::ClientMessage hello = samples::SampleHello();
  const wire::ClientMessage observation = samples::SampleObservation();
  const ObservationSamples s = ToDds(observation.observation(), "robot0");
  EXPECT_STREQ(s.scan.msg.header.frame_id, "robot0/base_link");
  EXPECT_STREQ(s.pose.msg.header.frame_id, "map");
  EXPECT_TRUE(SameTime(s.scan.msg.header.stamp, s.pose.msg.header.stamp));
  const wire::Observation back = FromDds(s.scan.msg, s.pose.msg, 3, Declared(hello));
  // 12.75 s is a whole number of nanoseconds, and the sample's scan matches its Hello's LiDAR.
  EXPECT_TRUE(MessageDifferencer::Equals(back, observation.observation())) << back.DebugString();
}

TEST(DdsConvertTest, ScanFloatsNotMatchingTheDeclaredLidarKeepTheirFloatValue) {
  const wire::ClientMessage observation = samples::SampleObservation();
  const ObservationSamples s = ToDds(observation.observation(), "robot0");
  wire::LidarSpec other;
  other.set_beams(720);
  other.set_angle_min(0.0);
  other.set_range_min(0.5);
  other.set_range_max(3.5);
  const wire::Observation back = FromDds(s.scan.msg, s.pose.msg, 3, other);
  EXPECT_EQ(back.scan().angle_min(), static_cast<float>(-std::numbers::pi));
  EXPECT_EQ(back.scan().range_min(), static_cast<float>(0.12));
  EXPECT_EQ(back.scan().ranges_size(), 8);
}

TEST(DdsConvertTest, NanPoseAndWrongLengthScanPassThroughUnchecked) {
  wire::ClientMessage observation = samples::SampleObservation();
  observation.mutable_observation()->mutable_pose()->set_x(std::nan(""));
  observation.mutable_observation()->mutable_pose()->set_yaw(std::nan(""));
  observation.mutable_observation()->mutable_scan()->add_ranges(1.0f);
  const ObservationSamples s = ToDds(observation.observation(), "robot0");
  const wire::Observation back = FromDds(s.scan.msg, s.pose.msg, 3, std::nullopt);
  EXPECT_TRUE(std::isnan(back.pose().x()));
  EXPECT_TRUE(std::isnan(back.pose().yaw()));
  EXPECT_EQ(back.scan().ranges_size(), 9);
}

TEST(DdsConvertTest, Rep117RangesOfARos2DriverReachTheServerAndAreAccepted) {
  // A ROS 2 LiDAR driver's scan (REP-117): +Inf no return, -Inf too close, NaN invalid.
  constexpr float kInf = std::numeric_limits<float>::infinity();
  wire::ClientMessage observation = samples::SampleObservation();
  wire::LaserScan* scan = observation.mutable_observation()->mutable_scan();
  scan->set_ranges(0, kInf);
  scan->set_ranges(4, -kInf);
  scan->set_ranges(7, std::numeric_limits<float>::quiet_NaN());
  const ObservationSamples s = ToDds(observation.observation(), "robot0");
  EXPECT_EQ(s.scan.msg.ranges._buffer[0], kInf);
  EXPECT_EQ(s.scan.msg.ranges._buffer[4], -kInf);
  EXPECT_TRUE(std::isnan(s.scan.msg.ranges._buffer[7]));
  const wire::Observation back =
      FromDds(s.scan.msg, s.pose.msg, 0, Declared(samples::SampleHello()));
  const wire::Decoded<wire::ObservationInfo> checked = wire::FromWire(back, 8);
  ASSERT_TRUE(checked.ok()) << checked.error().ToString();
  const std::vector<float>& ranges = checked.value().scan.ranges;
  EXPECT_EQ(ranges[0], kInf);
  EXPECT_EQ(ranges[4], -kInf);
  EXPECT_TRUE(std::isnan(ranges[7]));
  EXPECT_EQ(ranges[1], scan->ranges(1));
}

TEST(DdsConvertTest, StampsRoundToTheNanosecondAndNonFiniteStampsReadAsNan) {
  EXPECT_EQ(FromTime(ToTime(12.75)), 12.75);
  EXPECT_EQ(FromTime(ToTime(-1.5)), -1.5);
  EXPECT_NEAR(FromTime(ToTime(0.1 + 0.2)), 0.3, 1e-9);
  const TimeMsg t = ToTime(1.9999999999);
  EXPECT_EQ(t.sec, 2);
  EXPECT_EQ(t.nanosec, 0u);
  EXPECT_TRUE(std::isnan(FromTime(ToTime(std::nan("")))));
  EXPECT_TRUE(std::isnan(FromTime(ToTime(INFINITY))));
  EXPECT_TRUE(std::isnan(FromTime(ToTime(1e12))));
}

TEST(DdsConvertTest, YawsComeBackBitIdenticalThroughTheQuaternion) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> yaw(-std::numbers::pi, std::numbers::pi);
  int exact = 0;
  constexpr int kYaws = 20000;
  for (int i = 0; i < kYaws; ++i) {
    const double y = yaw(rng);
    if (QuaternionToYaw(YawToQuaternion(y)) == y) ++exact;
  }
  EXPECT_EQ(exact, kYaws);
  for (double y :
       {0.0, -std::numbers::pi, std::numbers::pi / 2, -std::numbers::pi / 2, 1e-300, -0.5, 3.0}) {
    EXPECT_EQ(QuaternionToYaw(YawToQuaternion(y)), y) << y;
  }
}

TEST(DdsConvertTest, YawOfAGeneralQuaternionIsItsEulerYaw) {
  // 90 degrees about x, then 0.5 rad about z: yaw 0.5.
  const double c = std::cos(0.25), s = std::sin(0.25), r = std::sqrt(0.5);
  const QuaternionMsg q{c * r, s * r, s * r, c * r};
  EXPECT_NEAR(QuaternionToYaw(q), 0.5, 1e-12);
}

TEST(DdsConvertTest, ServerMessagesRoundTripWithTheirAddress) {
  const Address to{"robot0", Guid{1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16}, 9};
  wire::ServerMessage welcome;
  wire::Welcome* w = welcome.mutable_welcome();
  w->set_robot_id(2);
  w->set_run_id(10);
  w->set_episode_id(11);
  w->set_protocol_version(1);
  w->mutable_map()->set_resolution(0.05);
  w->mutable_map()->mutable_origin()->set_x(-1);
  w->mutable_map()->set_width(10);
  w->mutable_map()->set_height(20);
  w->set_max_frame_bytes(65536);
  w->set_silence_timeout_s(5.5);
  w->set_strategy("vrmatd3");
  const Sample<WelcomeMsg> ws = ToDds(welcome.welcome(), to);
  EXPECT_TRUE(AddressedTo(ws.msg.robot_name, ws.msg.participant_guid, "robot0", to.participant));
  EXPECT_FALSE(AddressedTo(ws.msg.robot_name, ws.msg.participant_guid, "robot1", to.participant));
  EXPECT_FALSE(AddressedTo(ws.msg.robot_name, ws.msg.participant_guid, "robot0", Guid{}));
  EXPECT_EQ(ws.msg.seq, 9u);
  EXPECT_TRUE(MessageDifferencer::Equals(FromDds(ws.msg), welcome));

  wire::ServerMessage goal;
  wire::Goal* g = goal.mutable_goal();
  g->set_robot_id(2);
  g->set_step(3);
  g->mutable_target()->set_x(1.25);
  g->mutable_target()->set_y(-2.5);
  g->mutable_target()->set_yaw(0.75);
  for (auto [x, y] : {std::pair{0.0, 0.0}, {1.0, 0.0}, {0.5, 1.0}}) {
    wire::Point2* p = g->add_cell();
    p->set_x(x);
    p->set_y(y);
  }
  EXPECT_TRUE(MessageDifferencer::Equals(FromDds(ToDds(goal.goal(), to).msg), goal));
  const Sample<PoseStampedMsg> pose = GoalPose(goal.goal(), "robot0");
  EXPECT_STREQ(pose.msg.header.frame_id, "map");
  EXPECT_EQ(pose.msg.pose.position.x, 1.25);
  EXPECT_EQ(QuaternionToYaw(pose.msg.pose.orientation), 0.75);

  wire::ServerMessage no_target;
  no_target.mutable_goal()->set_robot_id(2);
  no_target.mutable_goal()->set_step(4);
  EXPECT_FALSE(FromDds(ToDds(no_target.goal(), to).msg).goal().has_target());

  const wire::ServerMessage error =
      wire::MakeError(wire::Error::BAD_VALUE, "observation.pose.x: is NaN");
  EXPECT_TRUE(MessageDifferencer::Equals(FromDds(ToDds(error.error(), to).msg), error));
  wire::ServerMessage bye;
  bye.mutable_bye()->set_reason("episode finished");
  EXPECT_TRUE(MessageDifferencer::Equals(FromDds(ToDds(bye.bye(), to).msg), bye));
}

TEST(DdsConvertTest, MapIsAnOccupancyGridInFrameMap) {
  OccupancyGrid grid(GridGeometry(0.25, {-1.0, 2.0}, {3, 2}),
                     std::vector<int8_t>{-1, 0, 100, 0, 0, 50});
  const Sample<OccupancyGridMsg> s = ToDds(grid, 7.5);
  EXPECT_STREQ(s.msg.header.frame_id, "map");
  EXPECT_EQ(s.msg.header.stamp.sec, 7);
  EXPECT_EQ(s.msg.info.width, 3u);
  EXPECT_EQ(s.msg.info.origin.orientation.w, 1.0);
  const std::optional<OccupancyGrid> back = FromDds(s.msg);
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->data(), grid.data());
  EXPECT_EQ(back->geometry().origin().x, -1.0);
  EXPECT_EQ(back->geometry().resolution(), 0.25);
}

TEST(DdsConvertTest, TheOperatorsMessagesCrossDdsFieldForField) {
  using google::protobuf::util::MessageDifferencer;
  wire::OperatorCommand command;
  command.set_request_id(0xFFFFFFFFFFFFull);
  command.set_action(wire::OperatorCommand::SET_TARGET_COVERAGE);
  command.set_robot("robot7");
  command.set_target_coverage(0.875);
  const OperatorCommandInfo back = FromDds(ToDds(command, "boss", "ros2").msg);
  EXPECT_TRUE(MessageDifferencer::Equals(back.command, command)) << back.command.DebugString();
  EXPECT_EQ(back.token, "boss");
  EXPECT_EQ(back.client_name, "ros2");

  wire::FleetEvent event;
  event.set_kind(wire::FleetEvent::GOAL_GIVEN);
  event.set_stamp_s(12.5);
  event.set_episode_id(42);
  event.set_robot_id(3);
  event.set_robot_name("robot3");
  event.set_step(9);
  event.mutable_goal()->set_x(1.25);
  event.mutable_goal()->set_y(-2.5);
  event.mutable_goal()->set_yaw(0.5);
  event.set_no_target_reason(wire::Goal::RETURNED_HOME);
  event.set_outcome(wire::GoalOutcome::BLOCKED);
  event.set_end_reason("returned_home");
  event.set_known_share(0.625);
  event.set_detail("home");
  const wire::FleetEvent event_back = FromDds(ToDds(event).msg);
  EXPECT_TRUE(MessageDifferencer::Equals(event_back, event)) << event_back.DebugString();
  event.clear_goal();
  EXPECT_FALSE(FromDds(ToDds(event).msg).has_goal());

  const Guid to{1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16};
  wire::ServerMessage ack;
  ack.mutable_command_ack()->set_request_id(5);
  ack.mutable_command_ack()->set_message("episode 3 paused");
  const Sample<CommandAnswerMsg> ack_sample = ToDds(ack, 5, to);
  EXPECT_TRUE(AddressedTo(ack_sample.msg, to));
  EXPECT_TRUE(MessageDifferencer::Equals(FromDds(ack_sample.msg), ack));
  wire::ServerMessage refused = wire::MakeError(wire::Error::BAD_COMMAND, "command.robot: no");
  refused.mutable_error()->set_request_id(6);
  const Sample<CommandAnswerMsg> error_sample = ToDds(refused, 6, to);
  EXPECT_EQ(error_sample.msg.error_code, static_cast<uint32_t>(wire::Error::BAD_COMMAND));
  EXPECT_TRUE(MessageDifferencer::Equals(FromDds(error_sample.msg), refused));
  Guid other = to;
  other[0] = 99;
  EXPECT_FALSE(AddressedTo(ack_sample.msg, other));
}

}  // namespace
}  // namespace vorex::dds
