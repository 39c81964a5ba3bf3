// vorexd with DDS Security (issue 13), as a user runs it: a `vorex keys` keystore in the test's
// own directory, a real daemon on its own DDS domain with --dds-enclave, `vorex fleet` with each
// robot's enclave. Covers: a secure robot's episode equals `vorex sim`; participants without
// permissions (none at all, another CA's identity) get no sample of any vorex topic, where the
// same listener without security sees map, goals and scans; two robots with their own
// identities in one episode; a robot's permissions keep it off another robot's topics; Cyclone
// 0.10's one identity per process and domain is refused with its reason.

#include <gtest/gtest.h>

#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <thread>

#include "proto/convert.h"
#include "proto/dds/convert.h"
#include "proto/dds/participant.h"
#include "tests/daemon_process.h"
#include "tests/fleet_json.h"

namespace vorex {
namespace {

namespace fs = std::filesystem;
using testing::Daemon;
using testing::RunCommand;
using testing::TempDir;

std::string LoopbackConfig() {
  return std::string(std::getenv("VOREX_SOURCE_DIR")) + "/deploy/cyclonedds-loopback.xml";
}

nlohmann::json RunJson(const std::string& args) { return testing::RunJson(VOREX_CLI, args); }
using testing::WithoutWall;

void Keys(const std::string& args) {
  const auto [out, code] = RunCommand(std::string(VOREX_CLI) + " keys " + args + " 2>&1");
  ASSERT_EQ(code, 0) << args << "\n" << out;
}

// Readers of the vorex topics a stranger would want, in one participant.
class Listener {
 public:
  Listener(uint32_t domain, const std::string& enclave)
      : participant_(domain, LoopbackConfig(), enclave) {
    const dds::QosPtr map_qos = dds::MapQos();
    const dds::QosPtr session = dds::SessionQos();
    Reader(nav_msgs_msg_dds__OccupancyGrid__desc, dds::kMapTopic, map_qos.get());
    Reader(vorex_msgs_msg_dds__Goal__desc, dds::kGoalTopic, session.get());
    Reader(vorex_msgs_msg_dds__Welcome__desc, dds::kWelcomeTopic, session.get());
    Reader(sensor_msgs_msg_dds__LaserScan__desc, dds::ScanTopic("robot0"), session.get());
  }
  // Samples with data taken so far, per topic.
  std::map<std::string, int> Take() {
    for (auto& [topic, reader] : readers_) {
      for (;;) {
        void* samples[16] = {nullptr};
        dds_sample_info_t infos[16];
        const int n = dds_take(reader, samples, infos, 16, 16);
        if (n <= 0) break;
        for (int i = 0; i < n; ++i) counts_[topic] += infos[i].valid_data ? 1 : 0;
        dds_return_loan(reader, samples, n);
      }
    }
    return counts_;
  }
  int Total() {
    int total = 0;
    for (const auto& [topic, n] : Take()) total += n;
    return total;
  }

 private:
  // Access control may refuse the topic or the reader: then there is none.
  void Reader(const dds_topic_descriptor_t& type, const std::string& topic, const dds_qos_t* qos) {
    try {
      const dds_entity_t reader = dds_create_reader(
          participant_.handle(), dds::MakeTopic(participant_.handle(), type, topic), qos, nullptr);
      if (reader > 0) readers_[topic] = reader;
    } catch (const dds::DdsError&) {
    }
  }
  dds::Participant participant_;
  std::map<std::string, dds_entity_t> readers_;
  std::map<std::string, int> counts_;
};

class DdsSecurityTest : public ::testing::Test {
 protected:
  void SetUp() override {
    Keys("init " + ks().string());
    Keys("robot " + ks().string() + " robot0 robot1 arobot0 brobot0");
    Keys("init " + other().string());
    Keys("robot " + other().string() + " robot0");
  }
  fs::path ks() const { return dir_.path() / "ks"; }
  fs::path other() const { return dir_.path() / "other"; }
  std::vector<std::string> ServerFlags(bool secure = true,
                                       std::vector<std::string> extra = {}) const {
    std::vector<std::string> flags = {"--dds-domain", std::to_string(domain_), "--dds-config",
                                      LoopbackConfig(), "--dds-loopback"};
    flags.insert(flags.end(), extra.begin(), extra.end());
    if (secure)
      flags.insert(flags.end(), {"--dds-enclave", (ks() / "enclaves" / "vorexd").string()});
    return flags;
  }
  // `vorex fleet` on the test's domain; "store": each robot's enclave is store/enclaves/NAME
  // (none: no DDS Security).
  std::string FleetArgs(const std::optional<fs::path>& store, const std::string& more = "") const {
    std::string args = "fleet --server dds://" + std::to_string(domain_) + " --dds-config " +
                       LoopbackConfig() + " --world office --seed 3 --schedule sync " + more;
    if (store) args += " --dds-enclave '" + (*store / "enclaves" / "{robot}").string() + "'";
    return args;
  }

  TempDir dir_{"dds-sec"};
  uint32_t domain_ = testing::LeaseDdsDomain();
};

// One stranger per test (process): Cyclone 0.10 was seen to crash (in its "gc" thread) with an
// unsecured and a secure participant of one domain in one process.
TEST_F(DdsSecurityTest, ASecureRobotExploresAndAParticipantWithoutSecuritySeesNothing) {
  Daemon d(dir_.path(), ServerFlags());
  Listener stranger(domain_, "");
  const nlohmann::json fleet = RunJson(FleetArgs(ks(), "--robots 1"));
  const nlohmann::json sim =
      RunJson("sim --strategy cost --world office --robots 1 --seed 3 --schedule sync");
  EXPECT_EQ(WithoutWall(fleet), WithoutWall(sim));
  EXPECT_TRUE(fleet["success"].get<bool>());
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  EXPECT_EQ(stranger.Total(), 0);
  EXPECT_EQ(d.Stop(), 0) << d.process().Log();
  EXPECT_NE(d.process().Log().find("DDS Security (enclave"), std::string::npos);
}

TEST_F(DdsSecurityTest, AParticipantWithAnotherCasIdentitySeesNothing) {
  Daemon d(dir_.path(), ServerFlags());
  Listener impostor(domain_, (other() / "enclaves" / "robot0").string());
  const nlohmann::json fleet = RunJson(FleetArgs(ks(), "--robots 1"));
  EXPECT_TRUE(fleet["success"].get<bool>());
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  EXPECT_EQ(impostor.Total(), 0);
  EXPECT_EQ(d.Stop(), 0) << d.process().Log();
}

// The control for the test above: without DDS Security the same listener sees the fleet.
TEST_F(DdsSecurityTest, WithoutSecurityTheSameListenerSeesTheMapAndTheGoals) {
  Daemon d(dir_.path(), ServerFlags(false));
  Listener stranger(domain_, "");
  const nlohmann::json fleet = RunJson(FleetArgs(std::nullopt, "--robots 1"));
  EXPECT_TRUE(fleet["success"].get<bool>());
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const std::map<std::string, int> seen = stranger.Take();
  EXPECT_GT(seen.at(dds::kMapTopic), 0);
  EXPECT_GT(seen.at(dds::kGoalTopic), 0);
  EXPECT_GT(seen.at(dds::ScanTopic("robot0")), 0);
  EXPECT_EQ(d.Stop(), 0);
}

TEST_F(DdsSecurityTest, TwoRobotsWithTheirOwnIdentitiesShareOneSecureEpisode) {
  Daemon d(dir_.path(), ServerFlags());
  std::pair<std::string, int> a, b;
  std::thread first([&] {
    a = RunCommand(std::string(VOREX_CLI) + " " +
                   FleetArgs(ks(), "--robots 1 --fleet-size 2 --name-prefix a --json"));
  });
  b = RunCommand(std::string(VOREX_CLI) + " " +
                 FleetArgs(ks(), "--robots 1 --fleet-size 2 --name-prefix b --json"));
  first.join();
  EXPECT_EQ(a.second, 0) << a.first;
  EXPECT_EQ(b.second, 0) << b.first;
  EXPECT_EQ(d.Stop(), 0);
  const std::string log = d.process().Log();
  EXPECT_NE(log.find("\"arobot0\" joined episode 1"), std::string::npos) << log;
  EXPECT_NE(log.find("\"brobot0\" joined episode 1"), std::string::npos) << log;
}

TEST_F(DdsSecurityTest, AFleetWithAnotherKeystoresIdentityFindsNoServer) {
  Daemon d(dir_.path(), ServerFlags());
  const auto [out, code] = RunCommand(std::string(VOREX_CLI) + " " +
                                      FleetArgs(other(), "--robots 1 --timeout 5") + " 2>&1");
  EXPECT_NE(code, 0) << out;
  EXPECT_NE(out.find("no vorexd found"), std::string::npos) << out;
}

TEST_F(DdsSecurityTest, ARobotsPermissionsKeepItOffAnotherRobotsTopics) {
  dds::Participant robot0(domain_, LoopbackConfig(), (ks() / "enclaves" / "robot0").string());
  const dds::QosPtr qos = dds::SessionQos();
  // Whether access control lets robot0 write "topic".
  const auto may_write = [&](const std::string& topic) {
    try {
      return dds_create_writer(
                 robot0.handle(),
                 dds::MakeTopic(robot0.handle(), sensor_msgs_msg_dds__LaserScan__desc, topic),
                 qos.get(), nullptr) > 0;
    } catch (const dds::DdsError&) {
      return false;
    }
  };
  EXPECT_TRUE(may_write(dds::ScanTopic("robot0")));
  EXPECT_FALSE(may_write(dds::ScanTopic("robot1")));
}

TEST_F(DdsSecurityTest, ARobotsPermissionsAllowAnOdomRobotsTopics) {
  // Protocol version 2's odom robot (a Hello without start pose) says OdomHello_ and reads
  // OdomGoal_ and MapAlignment_.
  dds::Participant robot0(domain_, LoopbackConfig(), (ks() / "enclaves" / "robot0").string());
  const dds::QosPtr qos = dds::SessionQos();
  const dds_entity_t p = robot0.handle();
  EXPECT_GT(dds_create_writer(
                p, dds::MakeTopic(p, vorex_msgs_msg_dds__OdomHello__desc, dds::kOdomHelloTopic),
                qos.get(), nullptr),
            0);
  EXPECT_GT(dds_create_reader(
                p, dds::MakeTopic(p, vorex_msgs_msg_dds__OdomGoal__desc, dds::kOdomGoalTopic),
                qos.get(), nullptr),
            0);
  EXPECT_GT(dds_create_reader(
                p, dds::MakeTopic(p, vorex_msgs_msg_dds__MapAlignment__desc, dds::kAlignmentTopic),
                qos.get(), nullptr),
            0);
}

TEST_F(DdsSecurityTest, ASecondIdentityInOneProcessIsRefusedWithTheReason) {
  dds::Participant robot0(domain_, LoopbackConfig(), (ks() / "enclaves" / "robot0").string());
  try {
    dds::Participant robot1(domain_, LoopbackConfig(), (ks() / "enclaves" / "robot1").string());
    ADD_FAILURE() << "a second identity was accepted";
  } catch (const dds::DdsError& e) {
    EXPECT_NE(std::string(e.what()).find("one identity per process"), std::string::npos)
        << e.what();
  }
  // The same enclave again is fine.
  EXPECT_NO_THROW(
      dds::Participant(domain_, LoopbackConfig(), (ks() / "enclaves" / "robot0").string()));
  const auto [out, code] =
      RunCommand(std::string(VOREX_CLI) + " " + FleetArgs(ks(), "--robots 2") + " 2>&1");
  EXPECT_EQ(code, 2) << out;
  EXPECT_NE(out.find("one robot per process with DDS Security"), std::string::npos) << out;
}

TEST_F(DdsSecurityTest, AHelloWithAnotherRobotsNameIsRefused) {
  Daemon d(dir_.path(), ServerFlags(true, {"--hello-timeout", "60"}));
  // robot0's identity says Hello as robot1 on the shared session topic; it cannot have
  // robot1's scan and pose writers (its permissions), so the server never admits the name.
  dds::Participant robot0(domain_, LoopbackConfig(), (ks() / "enclaves" / "robot0").string());
  const dds::QosPtr qos = dds::SessionQos();
  const dds_entity_t writer = dds_create_writer(
      robot0.handle(),
      dds::MakeTopic(robot0.handle(), vorex_msgs_msg_dds__Hello__desc, dds::kHelloTopic), qos.get(),
      nullptr);
  ASSERT_GT(writer, 0);
  wire::HelloInfo info;
  info.robot_name = "robot1";
  info.map_hint = GridGeometry(0.1, {-10.0, -10.0}, {200, 200});
  const auto hello = dds::ToDds(wire::ToWire(info), 1, true);
  bool refused = false;
  for (int i = 0; i < 300 && !refused; ++i) {  // written until the server has matched it
    if (i % 10 == 0) dds_write(writer, &hello.msg);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    refused = d.process().Log().find("authentication refused: hello.robot_name: \"robot1\"") !=
              std::string::npos;
  }
  EXPECT_TRUE(refused) << d.process().Log();
  EXPECT_EQ(d.process().Log().find("\"robot1\" joined"), std::string::npos) << d.process().Log();
}

}  // namespace
}  // namespace vorex
