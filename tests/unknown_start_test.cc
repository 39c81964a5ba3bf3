// Robots whose start poses nobody knows (issue 14), against a real vorexd: a simulated fleet
// with --unknown-start says Hello without start poses (protocol version 2's odom robots) and
// reports its poses in its own odometry frames; the server aligns the robots by map
// registration, sends each its MapAlignment, and the fleet reaches the target coverage, over
// TCP and over DDS, with every estimate within 0.1 m and 2 degrees of the truth and the very
// episode `vorex sim --unknown-start` runs in process. Version-1 robots are still served.

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "client/robot_client.h"
#include "client/tcp_link.h"
#include "proto/convert.h"
#include "tests/daemon_process.h"
#include "tests/dds_domain.h"
#include "tests/fleet_json.h"

namespace vorex {
namespace {

using testing::Daemon;
using testing::RunJson;
using testing::TempDir;
using testing::WithoutWall;

std::string LoopbackConfig() {
  return std::string(std::getenv("VOREX_SOURCE_DIR")) + "/deploy/cyclonedds-loopback.xml";
}

// Three robots up to 10 m apart in the office's rooms (seed 3: all three are aligned).
const std::string kEpisode =
    "--world office --robots 3 --seed 3 --unknown-start --start-spread 10 --schedule sync";

void ExpectAlignedAndRight(const nlohmann::json& episode) {
  EXPECT_TRUE(episode["success"].get<bool>()) << episode.dump();
  ASSERT_EQ(episode["alignment"].size(), 3u) << episode.dump();
  for (const nlohmann::json& robot : episode["alignment"]) {
    EXPECT_TRUE(robot["aligned_at_end"].get<bool>()) << robot.dump();
    EXPECT_EQ(robot["wrong"].get<int>(), 0) << robot.dump();
    EXPECT_LE(robot["error_m"].get<double>(), 0.1) << robot.dump();
    EXPECT_LE(robot["error_deg"].get<double>(), 2.0) << robot.dump();
  }
  // robot0 defines "map"; the others are aligned only once their maps register.
  EXPECT_EQ(episode["alignment"][0]["aligned_s"].get<double>(), 0.0);
  EXPECT_GT(episode["alignment"][1]["aligned_s"].get<double>(), 0.0);
}

TEST(UnknownStartTest, AFleetOverTcpIsAlignedAndExploresAsInProcess) {
  TempDir dir("unknown-start-tcp");
  Daemon d(dir.path(), {"--strategy", "cost"});
  const nlohmann::json fleet = RunJson(VOREX_CLI, "fleet --server " + d.url() + " " + kEpisode);
  const nlohmann::json sim = RunJson(VOREX_CLI, "sim --strategy cost " + kEpisode);
  ExpectAlignedAndRight(fleet);
  EXPECT_EQ(WithoutWall(fleet), WithoutWall(sim));
  EXPECT_EQ(d.Stop(), 0) << d.process().Log();
  EXPECT_NE(d.process().Log().find("robot 1 (robot1) aligned: map -> odom"), std::string::npos)
      << d.process().Log();
}

TEST(UnknownStartTest, MoreConfirmationsAlignLaterOnTheServerAsInProcess) {
  // Each robot waits for two more registrations to find its match: later, and the same on the
  // server as in process.
  TempDir dir("unknown-start-confirm");
  Daemon d(dir.path(), {"--strategy", "cost", "--alignment-confirmations", "3"});
  const nlohmann::json fleet = RunJson(VOREX_CLI, "fleet --server " + d.url() + " " + kEpisode);
  const nlohmann::json sim =
      RunJson(VOREX_CLI, "sim --strategy cost --confirmations 3 " + kEpisode);
  const nlohmann::json once = RunJson(VOREX_CLI, "sim --strategy cost " + kEpisode);
  EXPECT_EQ(WithoutWall(fleet), WithoutWall(sim));
  EXPECT_EQ(d.Stop(), 0) << d.process().Log();
  for (const int robot : {1, 2}) {
    const nlohmann::json& later = sim["alignment"][robot];
    const nlohmann::json& first = once["alignment"][robot];
    ASSERT_TRUE(first["aligned_s"].is_number()) << once.dump();
    ASSERT_TRUE(later["aligned_s"].is_number()) << sim.dump();
    EXPECT_GT(later["aligned_s"].get<double>(), first["aligned_s"].get<double>()) << robot;
  }
}

TEST(UnknownStartTest, AFleetOverDdsIsAlignedAndExploresAsInProcess) {
  TempDir dir("unknown-start-dds");
  const std::string domain = std::to_string(testing::LeaseDdsDomain());
  Daemon d(dir.path(), {"--strategy", "cost", "--dds-domain", domain, "--dds-config",
                        LoopbackConfig(), "--dds-loopback"});
  const nlohmann::json fleet =
      RunJson(VOREX_CLI, "fleet --server dds://" + domain + " --dds-config " + LoopbackConfig() +
                             " " + kEpisode);
  const nlohmann::json sim = RunJson(VOREX_CLI, "sim --strategy cost " + kEpisode);
  ExpectAlignedAndRight(fleet);
  EXPECT_EQ(WithoutWall(fleet), WithoutWall(sim));
  EXPECT_EQ(d.Stop(), 0) << d.process().Log();
}

wire::HelloInfo HelloOf(uint32_t version, bool with_start) {
  wire::HelloInfo hello;
  hello.protocol_version = version;
  hello.robot_name = "robot0";
  if (with_start) hello.start_pose = Pose2{1.0, 1.0, 0.0};
  hello.map_hint = GridGeometry(0.1, {-10.0, -10.0}, {200, 200});
  return hello;
}

TEST(UnknownStartTest, AVersion1RobotIsServedAsBeforeAndMustStateItsStartPose) {
  TempDir dir("unknown-start-v1");
  Daemon d(dir.path(), {"--strategy", "nearest"});
  {
    RobotClient client(MakeTcpLink("127.0.0.1", d.port()), std::chrono::seconds(30));
    const wire::WelcomeInfo welcome = client.Hello(HelloOf(1, true));
    EXPECT_EQ(welcome.protocol_version, 1u);
    client.Bye("done");
  }
  RobotClient client(MakeTcpLink("127.0.0.1", d.port()), std::chrono::seconds(30));
  try {
    client.Hello(HelloOf(1, false));
    ADD_FAILURE() << "a version-1 Hello without start pose was welcomed";
  } catch (const ServerError& e) {
    EXPECT_EQ(e.code, wire::Error::BAD_VALUE);
    EXPECT_NE(std::string(e.what()).find("hello.start_pose"), std::string::npos) << e.what();
  }
  EXPECT_EQ(d.Stop(), 0) << d.process().Log();
}

}  // namespace
}  // namespace vorex
