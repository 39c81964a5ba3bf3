// The ROS 2 messages of an MCAP export: schema texts complete and in the rosbag2 format, CDR in
// the layout of a hand-worked example, and for the types that proto/dds already has, the very
// bytes Cyclone DDS serializes for the samples the DDS layer builds.

#include "proto/ros2_messages.h"

#include <dds/ddsi/ddsi_cdrstream.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "proto/dds/convert.h"
#include "proto/dds/vorex_msgs.h"

namespace vorex::ros2 {
namespace {

using Bytes = std::vector<uint8_t>;

// The XCDR1 body Cyclone writes for "sample" (no encapsulation header).
template <class T>
Bytes CycloneCdr(const T& sample, const dds_topic_descriptor_t& descriptor) {
  dds_ostream_t out;
  dds_ostream_init(&out, 0, 1);
  dds_stream_write(&out, reinterpret_cast<const char*>(&sample), descriptor.m_ops);
  Bytes body(out.m_buffer, out.m_buffer + out.m_index);
  dds_ostream_fini(&out);
  return body;
}

// "cdr" without its encapsulation header, which must be CDR_LE.
Bytes Body(const Bytes& cdr) {
  EXPECT_GE(cdr.size(), 4u);
  EXPECT_EQ(Bytes(cdr.begin(), cdr.begin() + 4), (Bytes{0x00, 0x01, 0x00, 0x00}));
  return Bytes(cdr.begin() + 4, cdr.end());
}

// The names "pkg/Type" that the definitions of "text" use as field types.
std::set<std::string> ComplexFieldTypes(const std::string& text) {
  std::set<std::string> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("MSG: ", 0) == 0 || line.rfind("=====", 0) == 0) continue;
    std::istringstream words(line);
    std::string type;
    if (!(words >> type) || type[0] == '#') continue;
    if (const size_t bracket = type.find('['); bracket != std::string::npos) type.resize(bracket);
    if (type.find('/') != std::string::npos) out.insert(type);
  }
  return out;
}

// The "MSG: pkg/Type" sections of "text", in order.
std::vector<std::string> Sections(const std::string& text) {
  std::vector<std::string> out;
  const std::string delimiter = std::string(80, '=') + "\nMSG: ";
  for (size_t at = text.find(delimiter); at != std::string::npos;
       at = text.find(delimiter, at + 1)) {
    const size_t start = at + delimiter.size();
    out.push_back(text.substr(start, text.find('\n', start) - start));
  }
  return out;
}

TEST(Ros2MessagesTest, EverySchemaDefinesEveryTypeItUsesOnce) {
  for (std::string_view type :
       {kOccupancyGridType, kPoseStampedType, kPathType, kPolygonStampedType, kLaserScanType,
        kTfMessageType, kExplorationMetricsType}) {
    SCOPED_TRACE(std::string(type));
    const std::string text = Ros2MsgDefinition(type);
    const std::vector<std::string> sections = Sections(text);
    const std::set<std::string> defined(sections.begin(), sections.end());
    EXPECT_EQ(defined.size(), sections.size()) << "a type defined twice";
    for (const std::string& used : ComplexFieldTypes(text)) {
      EXPECT_TRUE(defined.count(used)) << used << " used but not defined";
    }
    // The top-level definition comes first, with no delimiter.
    EXPECT_NE(text.rfind("=", 0), 0u);
    EXPECT_FALSE(defined.count(std::string(type.substr(0, type.find('/'))) + "/" +
                               std::string(type.substr(type.rfind('/') + 1))));
  }
  const std::string grid = Ros2MsgDefinition(kOccupancyGridType);
  EXPECT_NE(grid.find("int8[] data\n"), std::string::npos);
  EXPECT_EQ(Sections(grid),
            (std::vector<std::string>{"std_msgs/Header", "builtin_interfaces/Time",
                                      "nav_msgs/MapMetaData", "geometry_msgs/Pose",
                                      "geometry_msgs/Point", "geometry_msgs/Quaternion"}));
}

TEST(Ros2MessagesTest, AnUnknownTypeIsAnErrorNamingIt) {
  try {
    Ros2MsgDefinition("nav_msgs/msg/Odometry");
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("nav_msgs/msg/Odometry"), std::string::npos);
  }
}

TEST(Ros2MessagesTest, TopicsAndFramesFollowTheTopicTable) {
  EXPECT_EQ(PoseTopic("r1"), "/r1/pose");
  EXPECT_EQ(PathTopic("r1"), "/r1/path");
  EXPECT_EQ(GoalPoseTopic("r1"), "/r1/goal_pose");
  EXPECT_EQ(CellTopic("r1"), "/r1/cell");
  EXPECT_EQ(CellGridTopic("r1"), "/r1/cell_grid");
  EXPECT_EQ(ScanTopic("r1"), "/r1/scan");
  EXPECT_EQ(BaseLinkFrame("r1"), "r1/base_link");
}

TEST(Ros2MessagesTest, TimeOfNsSplitsSecondsAndNanoseconds) {
  const Time t = TimeOfNs(12'000'000'345ull);
  EXPECT_EQ(t.sec, 12);
  EXPECT_EQ(t.nanosec, 345u);
}

TEST(Ros2MessagesTest, CdrAlignsRelativeToTheEncapsulationHeader) {
  // ExplorationMetrics{header {stamp {1, 2}, "ab"}, step 3, coverage 0.5, overlap 0.25}:
  // sec @0, nanosec @4, frame_id length @8 = 3, "ab\0" @12..14, pad to 16, step @16, pad to 24,
  // coverage @24, overlap @32.
  const Bytes cdr = EncodeExplorationMetrics({{1, 2}, "ab"}, {3, 0.5, 0.25});
  Bytes expected = {0x00, 0x01, 0x00, 0x00, 1, 0, 0, 0, 2, 0, 0, 0, 3, 0,
                    0,    0,    'a',  'b',  0, 0, 3, 0, 0, 0, 0, 0, 0, 0};
  auto f64 = [&expected](double v) {
    uint8_t b[8];
    std::memcpy(b, &v, 8);
    expected.insert(expected.end(), b, b + 8);
  };
  f64(0.5);
  f64(0.25);
  EXPECT_EQ(cdr, expected);
}

TEST(Ros2MessagesTest, YawToQuaternionIsAPlanarRotationWithNonNegativeW) {
  for (double yaw : {0.0, 0.5, -2.0, 3.1, -std::numbers::pi}) {
    const Quaternion q = YawToQuaternion(yaw);
    EXPECT_EQ(q.x, 0.0);
    EXPECT_EQ(q.y, 0.0);
    EXPECT_GE(q.w, 0.0);
    EXPECT_NEAR(q.z * q.z + q.w * q.w, 1.0, 1e-15);
    EXPECT_NEAR(std::remainder(2.0 * std::atan2(q.z, q.w) - yaw, 2.0 * std::numbers::pi), 0.0,
                1e-12);
  }
}

TEST(Ros2MessagesTest, OccupancyGridIsTheCdrOfTheDdsLayersMap) {
  const GridGeometry geometry(0.05, {-3.5, 2.25}, {7, 3});
  std::vector<int8_t> data(21);
  for (size_t i = 0; i < data.size(); ++i)
    data[i] = i % 3 == 0 ? kUnknown : i % 3 == 1 ? kFree : kOccupied;
  const OccupancyGrid map(geometry, data);
  const auto sample = dds::ToDds(map, 12.25);
  EXPECT_EQ(Body(EncodeOccupancyGrid({TimeOfNs(12'250'000'000ull), "map"}, map)),
            CycloneCdr(sample.msg, nav_msgs_msg_dds__OccupancyGrid__desc));
}

TEST(Ros2MessagesTest, LaserScanAndPoseAreTheCdrOfTheDdsLayersObservation) {
  wire::Observation observation;
  observation.set_robot_id(1);
  observation.set_stamp_s(3.5);
  observation.mutable_pose()->set_x(1.25);
  observation.mutable_pose()->set_y(-0.75);
  observation.mutable_pose()->set_yaw(2.0);
  wire::LaserScan* scan = observation.mutable_scan();
  scan->set_angle_min(-std::numbers::pi);
  scan->set_angle_increment(2.0 * std::numbers::pi / 5.0);
  scan->set_range_min(0.12);
  scan->set_range_max(5.0);
  for (float r : {1.0f, 2.5f, 5.0f, 0.3f, 4.75f}) scan->add_ranges(r);
  const dds::ObservationSamples samples = dds::ToDds(observation, "r1");

  LaserScan ours;
  ours.angle_min = scan->angle_min();
  ours.angle_increment = scan->angle_increment();
  ours.range_min = scan->range_min();
  ours.range_max = scan->range_max();
  ours.ranges.assign(scan->ranges().begin(), scan->ranges().end());
  const Header header{TimeOfNs(3'500'000'000ull), BaseLinkFrame("r1")};
  EXPECT_EQ(Body(EncodeLaserScan(header, ours)),
            CycloneCdr(samples.scan.msg, sensor_msgs_msg_dds__LaserScan__desc));

  const dds::QuaternionMsg q = dds::YawToQuaternion(2.0);
  const PoseStamped pose{{header.stamp, "map"}, {1.25, -0.75, 0.0, {q.x, q.y, q.z, q.w}}};
  EXPECT_EQ(Body(EncodePoseStamped(pose)),
            CycloneCdr(samples.pose.msg, geometry_msgs_msg_dds__PoseStamped__desc));
  // Our own quaternion for the yaw is the DDS layer's within rounding.
  const Quaternion ours_q = YawToQuaternion(2.0);
  EXPECT_NEAR(ours_q.z, q.z, 1e-15);
  EXPECT_NEAR(ours_q.w, q.w, 1e-15);
}

TEST(Ros2MessagesTest, ExplorationMetricsIsTheCdrOfTheIdlType) {
  vorex_msgs_msg_dds__ExplorationMetrics_ sample{};
  sample.header.stamp.sec = 7;
  sample.header.stamp.nanosec = 250'000'000;
  std::string frame = "map";
  sample.header.frame_id = frame.data();
  sample.step = 12;
  sample.coverage = 0.625;
  sample.overlap = 0.125;
  EXPECT_EQ(Body(EncodeExplorationMetrics({TimeOfNs(7'250'000'000ull), "map"},
                                          {.step = 12, .coverage = 0.625, .overlap = 0.125})),
            CycloneCdr(sample, vorex_msgs_msg_dds__ExplorationMetrics__desc));
}

TEST(Ros2MessagesTest, TfMessageIsTheCdrOfTheDdsLayersMapToOdomTransform) {
  // An odom robot's alignment as the DDS layer publishes it on rt/tf, and the same transform
  // as this file's encoder (the MCAP export's /tf) writes it: the same bytes.
  wire::MapAlignment alignment;
  alignment.set_aligned(true);
  alignment.mutable_map_from_odom()->set_x(3.25);
  alignment.mutable_map_from_odom()->set_y(-1.5);
  alignment.mutable_map_from_odom()->set_yaw(0.75);
  alignment.set_stamp_s(12.5);
  const auto sample = dds::MapToOdomTf(alignment, "r1");
  const dds::QuaternionMsg q = dds::YawToQuaternion(0.75);
  TransformStamped t;
  t.header = {TimeOfNs(12'500'000'000ull), "map"};
  t.child_frame_id = "r1/odom";
  t.x = 3.25;
  t.y = -1.5;
  t.rotation = {q.x, q.y, q.z, q.w};
  EXPECT_EQ(Body(EncodeTfMessage(std::vector<TransformStamped>{t})),
            CycloneCdr(sample.msg, tf2_msgs_msg_dds__TFMessage__desc));
}

// The fields (type and name, comments dropped) of a .msg text, up to its first "===" line.
std::vector<std::string> MsgFields(const std::string& text) {
  std::vector<std::string> fields;
  std::stringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (line.starts_with("===")) break;
    line = line.substr(0, line.find('#'));
    std::stringstream words(line);
    std::string type, name;
    if (words >> type >> name) fields.push_back(type + " " + name);
  }
  return fields;
}

TEST(Ros2MessagesTest, TheMetricsSchemaIsTheRos2PackagesMsg) {
  const char* root = std::getenv("VOREX_SOURCE_DIR");
  ASSERT_NE(root, nullptr) << "ctest sets VOREX_SOURCE_DIR";
  std::ifstream file(std::filesystem::path(root) / "proto/dds/ros2/vorex_msgs/msg" /
                     "ExplorationMetrics.msg");
  ASSERT_TRUE(file) << "proto/dds/ros2/vorex_msgs/msg/ExplorationMetrics.msg";
  const std::string msg((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  const std::vector<std::string> fields = MsgFields(msg);
  EXPECT_EQ(fields.size(), 4u);
  EXPECT_EQ(MsgFields(Ros2MsgDefinition(kExplorationMetricsType)), fields);
}

TEST(Ros2MessagesTest, PathPolygonAndTfNestTheirElements) {
  // Path with one pose: header "map" (stamp 0), count 1, then a whole PoseStamped body.
  PoseStamped p;
  p.header.stamp = {4, 5};
  p.header.frame_id = "map";
  p.pose = PoseOf({1.0, 2.0, 0.0});
  const Bytes path = Body(EncodePath({{0, 0}, "map"}, std::vector<PoseStamped>{p}));
  const Bytes pose = Body(EncodePoseStamped(p));
  // stamp @0..7, frame_id @8..15, count @16; the element's stamp and frame_id @20..35, then its
  // float64s align to 40: the same 16 bytes as the PoseStamped's own first 16.
  ASSERT_GE(path.size(), 20u);
  EXPECT_EQ(path[16], 1);
  EXPECT_EQ(Bytes(path.begin() + 20, path.begin() + 36), Bytes(pose.begin(), pose.begin() + 16));

  const Bytes polygon =
      Body(EncodePolygonStamped({{0, 0}, "map"}, std::vector<Point2>{{1.0, 2.0}, {3.0, 4.0}}));
  ASSERT_EQ(polygon.size(), 20u + 2 * 12);
  float x = 0;
  std::memcpy(&x, polygon.data() + 20 + 12, 4);
  EXPECT_EQ(x, 3.0f);

  TransformStamped t;
  t.header = {{1, 0}, "map"};
  t.child_frame_id = "r1/base_link";
  t.x = 1.5;
  const Bytes tf = Body(EncodeTfMessage(std::vector<TransformStamped>{t}));
  // count @0, stamp @4..11, frame_id @12..19, child_frame_id @20..36, pad to 40, x @40.
  ASSERT_EQ(tf.size(), 40u + 7 * 8);
  double tx = 0;
  std::memcpy(&tx, tf.data() + 40, 8);
  EXPECT_EQ(tx, 1.5);
  double w = 0;
  std::memcpy(&w, tf.data() + 40 + 6 * 8, 8);
  EXPECT_EQ(w, 1.0);
}

}  // namespace
}  // namespace vorex::ros2
