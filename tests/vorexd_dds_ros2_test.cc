// A real vorexd and a ROS 2 robot whose LiDAR driver publishes its scan best effort (rclcpp's
// SensorDataQoS), written as plain DDS samples on the documented topics: without
// --dds-best-effort-scans the daemon says why the scans cannot be read (its log, and an Error
// to the robot); with it the robot is served. Each daemon on a DDS domain of its own.

#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <limits>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "proto/convert.h"
#include "proto/dds/convert.h"
#include "proto/dds/participant.h"
#include "tests/daemon_process.h"
#include "tests/dds_domain.h"
#include "tests/dds_test_support.h"

namespace vorex {
namespace {

using namespace std::chrono_literals;
using testing::Daemon;
using testing::TempDir;
using testing::WaitMatched;

std::string LoopbackConfig() {
  return std::string(std::getenv("VOREX_SOURCE_DIR")) + "/deploy/cyclonedds-loopback.xml";
}

// A ROS 2 robot: vorex_msgs on the vorex topics (reliable), its scan best effort.
class BestEffortRobot {
 public:
  BestEffortRobot(uint32_t domain, std::string name)
      : participant_(domain, "file://" + LoopbackConfig()), name_(std::move(name)) {
    const dds_entity_t p = participant_.handle();
    const dds::QosPtr qos = dds::SessionQos();
    dds::QosPtr sensor(dds_create_qos());
    dds_qset_reliability(sensor.get(), DDS_RELIABILITY_BEST_EFFORT, 0);
    dds_qset_history(sensor.get(), DDS_HISTORY_KEEP_LAST, 5);
    auto topic = [&](const dds_topic_descriptor_t& d, const std::string& t) {
      return dds::MakeTopic(p, d, t);
    };
    hello_ = dds_create_writer(p, topic(vorex_msgs_msg_dds__Hello__desc, dds::kHelloTopic),
                               qos.get(), nullptr);
    request_ =
        dds_create_writer(p, topic(vorex_msgs_msg_dds__GoalRequest__desc, dds::kGoalRequestTopic),
                          qos.get(), nullptr);
    scan_ = dds_create_writer(p, topic(sensor_msgs_msg_dds__LaserScan__desc, dds::ScanTopic(name_)),
                              sensor.get(), nullptr);
    pose_ =
        dds_create_writer(p, topic(geometry_msgs_msg_dds__PoseStamped__desc, dds::PoseTopic(name_)),
                          qos.get(), nullptr);
    welcome_ = dds_create_reader(p, topic(vorex_msgs_msg_dds__Welcome__desc, dds::kWelcomeTopic),
                                 qos.get(), nullptr);
    goal_ = dds_create_reader(p, topic(vorex_msgs_msg_dds__Goal__desc, dds::kGoalTopic), qos.get(),
                              nullptr);
    error_ = dds_create_reader(p, topic(vorex_msgs_msg_dds__Error__desc, dds::kErrorTopic),
                               qos.get(), nullptr);
  }

  // Says Hello; the robot id from the Welcome, or nullopt.
  std::optional<uint32_t> Join() {
    if (!WaitMatched(hello_, true) || !WaitMatched(welcome_, false)) return std::nullopt;
    wire::HelloInfo h;
    h.robot_name = name_;
    h.fleet_size = 1;
    const dds::Sample<dds::HelloMsg> hello = dds::ToDds(wire::ToWire(h), 0, false);
    if (dds_write(hello_, &hello.msg) != DDS_RETCODE_OK) return std::nullopt;
    const std::optional<wire::ServerMessage> welcome = Take<dds::WelcomeMsg>(welcome_);
    if (!welcome || !welcome->has_welcome()) return std::nullopt;
    return welcome->welcome().robot_id();
  }

  // An observation (no return on any beam: +Inf, as REP-117 drivers say it), then a goal request,
  // until a Goal with a target comes (best effort may drop a scan, the first ones too, sent before
  // the server's reader knew the writer); the last Goal, or nullopt.
  std::optional<wire::ServerMessage> AskForAGoal(uint32_t robot) {
    std::optional<wire::ServerMessage> last;
    for (int attempt = 0; attempt < 20; ++attempt) {
      wire::ObservationInfo o;
      o.robot = RobotId(static_cast<int>(robot));
      o.stamp_s = 1.0 + attempt;
      const RobotSpec spec;
      o.scan.angle_min = spec.lidar.angle_min;
      o.scan.angle_increment = spec.lidar.angle_increment();
      o.scan.range_min = spec.lidar.range_min;
      o.scan.range_max = spec.lidar.range_max;
      o.scan.ranges.assign(static_cast<size_t>(spec.lidar.beams),
                           std::numeric_limits<float>::infinity());
      const dds::ObservationSamples s = dds::ToDds(wire::ToWire(o), name_);
      if (dds_write(scan_, &s.scan.msg) != DDS_RETCODE_OK) return std::nullopt;
      if (dds_write(pose_, &s.pose.msg) != DDS_RETCODE_OK) return std::nullopt;
      const dds::Sample<dds::GoalRequestMsg> request =
          dds::ToDds(wire::ToWire(wire::GoalRequestInfo{o.robot, o.stamp_s + 0.5}), name_, {});
      if (dds_write(request_, &request.msg) != DDS_RETCODE_OK) return std::nullopt;
      if (std::optional<wire::ServerMessage> goal = Take<dds::GoalMsg>(goal_, 2s)) {
        if (goal->has_goal() && goal->goal().has_target()) return goal;
        last = goal;
      }
    }
    return last;
  }

  std::optional<wire::ServerMessage> TakeError() { return Take<dds::ErrorMsg>(error_); }
  dds_entity_t scan_writer() const { return scan_; }

 private:
  template <class Msg>
  std::optional<wire::ServerMessage> Take(dds_entity_t reader,
                                          std::chrono::milliseconds timeout = testing::kDdsWait) {
    return testing::TakeAddressed<Msg>(reader, name_, participant_.guid(), timeout);
  }

  dds::Participant participant_;
  std::string name_;
  dds_entity_t hello_ = 0, request_ = 0, scan_ = 0, pose_ = 0, welcome_ = 0, goal_ = 0, error_ = 0;
};

std::vector<std::string> DdsFlags(uint32_t domain) {
  return {"--dds-domain", std::to_string(domain), "--dds-config", LoopbackConfig(),
          "--dds-loopback"};
}

TEST(VorexdDdsRos2Test, ABestEffortScanWithoutTheFlagIsLoggedAndTheRobotRefused) {
  TempDir dir("dds-qos");
  const uint32_t domain = testing::LeaseDdsDomain();
  Daemon d(dir.path(), DdsFlags(domain));
  BestEffortRobot robot(domain, "lidar" + std::to_string(getpid()));
  ASSERT_TRUE(robot.Join().has_value()) << d.process().Log();
  const std::optional<wire::ServerMessage> error = robot.TakeError();
  ASSERT_TRUE(error && error->has_error()) << d.process().Log();
  EXPECT_EQ(error->error().code(), wire::Error::BAD_VALUE);
  EXPECT_NE(error->error().message().find("--dds-best-effort-scans"), std::string::npos)
      << error->error().message();
  EXPECT_EQ(d.Stop(), 0);
  const std::string log = d.process().Log();
  EXPECT_NE(log.find("rt/lidar" + std::to_string(getpid()) +
                     "/scan: a writer's QoS is incompatible with the server's reader (RELIABILITY"),
            std::string::npos)
      << log;
}

TEST(VorexdDdsRos2Test, WithDdsBestEffortScansABestEffortScanIsRead) {
  TempDir dir("dds-best-effort");
  const uint32_t domain = testing::LeaseDdsDomain();
  std::vector<std::string> flags = DdsFlags(domain);
  flags.push_back("--dds-best-effort-scans");
  Daemon d(dir.path(), flags);
  BestEffortRobot robot(domain, "lidar" + std::to_string(getpid()));
  const std::optional<uint32_t> id = robot.Join();
  ASSERT_TRUE(id.has_value()) << d.process().Log();
  ASSERT_TRUE(WaitMatched(robot.scan_writer(), true));  // matched: the reader is best effort
  const std::optional<wire::ServerMessage> goal = robot.AskForAGoal(*id);
  ASSERT_TRUE(goal && goal->has_goal()) << d.process().Log();
  EXPECT_TRUE(goal->goal().has_target()) << goal->DebugString();
  EXPECT_EQ(d.Stop(), 0);
  EXPECT_EQ(d.process().Log().find("QoS is incompatible"), std::string::npos);
  EXPECT_NE(d.process().Log().find("best-effort scans"), std::string::npos);
}

}  // namespace
}  // namespace vorex
