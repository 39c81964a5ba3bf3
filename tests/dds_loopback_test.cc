// Which DDS robots a server without a fleet token admits: the real DecisionHub behind a
// DdsTransport, robots as processes of their own (this binary again, one test each), since a
// participant in the server's own process is not what the check is about. No --dds-loopback
// (DdsTransportOptions::peers_are_loopback) anywhere: the server must tell from the locators
// each robot's participant announced.
//
// - The operator's own loopback-only Cyclone configuration, given as CYCLONEDDS_URI to the
//   server and the robot alike: the robot announces only 127.0.0.1 and is admitted.
// - A robot announcing a network address is refused with BAD_TOKEN. Its address must not be
//   one on a real network, so this runs in a network namespace of its own (unshare -n, which
//   needs root; skipped where it is not allowed), in which 198.18.0.7 is an address of lo:
//   traffic to it never leaves the namespace.

#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "client/dds_link.h"
#include "proto/convert.h"
#include "server/dds_transport.h"
#include "server/decision_hub.h"
#include "tests/dds_domain.h"
#include "tests/dds_test_support.h"

extern char** environ;

namespace vorex {
namespace {

using namespace std::chrono_literals;
using testing::HubThread;

// The address the robot of the namespace test announces (RFC 2544's benchmark range).
constexpr const char* kNamespaceAddress = "198.18.0.7";

std::string SelfPath() { return std::filesystem::read_symlink("/proc/self/exe").string(); }

// Runs "argv" with this environment plus "extra" (NAME=value); its exit code, or -1.
int RunProcess(const std::vector<std::string>& argv, const std::vector<std::string>& extra) {
  std::vector<std::string> env_strings = extra;
  for (char** e = environ; *e != nullptr; ++e) env_strings.emplace_back(*e);
  std::vector<char*> env;
  for (std::string& s : env_strings) env.push_back(s.data());
  env.push_back(nullptr);
  std::vector<std::string> args = argv;
  std::vector<char*> a;
  for (std::string& s : args) a.push_back(s.data());
  a.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawnp(&pid, a[0], nullptr, nullptr, a.data(), env.data()) != 0) return -1;
  int status = 0;
  if (waitpid(pid, &status, 0) != pid) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// A vorexd without a token, DDS only, on "domain", its Cyclone configuration from
// CYCLONEDDS_URI. Then a robot process says Hello without a token; whether it got "expect"
// ("welcome" or an Error code's name) is its exit code.
void ServeARobotProcess(const std::string& expect) {
  const uint32_t domain = testing::LeaseDdsDomain();
  HubConfig config;  // no fleet token: loopback robots only
  DecisionHub hub(config, nullptr, std::nullopt);
  HubThread hub_thread;
  DdsTransportOptions options;  // no cyclone_config, no peers_are_loopback
  auto transport = std::make_unique<DdsTransport>(
      hub, domain, options, [&](std::function<void()> f) { hub_thread.Post(std::move(f)); });
  const int code = RunProcess(
      {SelfPath(), "--gtest_filter=DdsLoopbackRobotProcess.SaysHelloWithoutAToken"},
      {"VOREX_DDS_TEST_ROBOT=loop" + std::to_string(getpid()),
       "VOREX_DDS_TEST_DOMAIN=" + std::to_string(domain), "VOREX_DDS_TEST_EXPECT=" + expect});
  EXPECT_EQ(code, 0) << "the robot process did not get " << expect;
  transport.reset();
}

TEST(DdsLoopbackTest, ARobotOnTheOperatorsLoopbackConfigurationIsAdmittedWithoutAToken) {
  const std::string uri = std::string("file://") + VOREX_CYCLONE_LOOPBACK;
  ASSERT_EQ(setenv("CYCLONEDDS_URI", uri.c_str(), 1), 0);  // for the robot process too
  ServeARobotProcess("welcome");
}

// The namespace test's inside: a Cyclone configuration on kNamespaceAddress for the server
// and the robot. Skipped unless run by the test below.
TEST(DdsLoopbackTest, InsideANetworkNamespaceARobotOnANetworkAddressIsRefused) {
  const char* dir = std::getenv("VOREX_DDS_TEST_NETNS_DIR");
  if (dir == nullptr)
    GTEST_SKIP() << "run by ARobotAnnouncingANetworkAddressIsRefusedWithoutAToken";
  const std::filesystem::path config = std::filesystem::path(dir) / "cyclonedds-netns.xml";
  std::ofstream(config) << R"(<CycloneDDS xmlns="https://cdds.io/config"><Domain Id="any">
  <General><Interfaces><NetworkInterface address=")"
                        << kNamespaceAddress << R"("/></Interfaces>
  <AllowMulticast>false</AllowMulticast></General>
  <Discovery><ParticipantIndex>auto</ParticipantIndex><Peers><Peer address=")"
                        << kNamespaceAddress << R"("/></Peers></Discovery></Domain></CycloneDDS>)";
  const std::string uri = "file://" + config.string();
  ASSERT_EQ(setenv("CYCLONEDDS_URI", uri.c_str(), 1), 0);
  ServeARobotProcess("BAD_TOKEN");
}

TEST(DdsLoopbackTest, ARobotAnnouncingANetworkAddressIsRefusedWithoutAToken) {
  const std::string setup =
      std::string("ip link set lo up && ip addr add ") + kNamespaceAddress + "/32 dev lo";
  if (RunProcess({"unshare", "-n", "--", "sh", "-c", setup}, {}) != 0) {
    GTEST_SKIP() << "needs a network namespace of its own (unshare -n and ip, as root)";
  }
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("vorex-netns-" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const int code = RunProcess(
      {"unshare", "-n", "--", "sh", "-c", setup + " && exec \"$0\" \"$1\"", SelfPath(),
       "--gtest_filter=DdsLoopbackTest.InsideANetworkNamespaceARobotOnANetworkAddressIsRefused"},
      {"VOREX_DDS_TEST_NETNS_DIR=" + dir.string()});
  std::filesystem::remove_all(dir);
  EXPECT_EQ(code, 0);
}

// The robot process of the tests above; skipped when run on its own.
TEST(DdsLoopbackRobotProcess, SaysHelloWithoutAToken) {
  const char* robot = std::getenv("VOREX_DDS_TEST_ROBOT");
  const char* domain = std::getenv("VOREX_DDS_TEST_DOMAIN");
  const char* expect = std::getenv("VOREX_DDS_TEST_EXPECT");
  if (robot == nullptr || domain == nullptr || expect == nullptr) {
    GTEST_SKIP() << "run by the DdsLoopbackTest tests";
  }
  DdsLinkOptions options;  // CYCLONEDDS_URI, as the server
  options.discovery_timeout = 60s;
  std::unique_ptr<RobotLink> link = MakeDdsLink(static_cast<uint32_t>(std::atoi(domain)), options);
  wire::HelloInfo hello;
  hello.robot_name = robot;
  hello.fleet_size = 1;
  wire::ClientMessage m;
  *m.mutable_hello() = wire::ToWire(hello);
  link->Send(m);
  const std::optional<wire::ServerMessage> reply = link->Receive(60s);
  ASSERT_TRUE(reply.has_value());
  if (std::string(expect) == "welcome") {
    EXPECT_TRUE(reply->has_welcome()) << reply->DebugString();
  } else {
    ASSERT_TRUE(reply->has_error()) << reply->DebugString();
    EXPECT_EQ(wire::Error::Code_Name(reply->error().code()), expect) << reply->DebugString();
  }
}

}  // namespace
}  // namespace vorex
