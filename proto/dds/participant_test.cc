#include "proto/dds/participant.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <string>
#include <vector>

#include "tests/dds_domain.h"

namespace vorex::dds {
namespace {

Locator V4(uint8_t a, uint8_t b, uint8_t c, uint8_t d, int32_t kind = 1) {
  Locator l;
  l.kind = kind;
  l.port = 7410;
  l.address[12] = a;
  l.address[13] = b;
  l.address[14] = c;
  l.address[15] = d;
  return l;
}

Locator V6(std::vector<uint8_t> bytes, int32_t kind = 2) {
  Locator l;
  l.kind = kind;
  for (size_t i = 0; i < bytes.size() && i < 16; ++i) l.address[i] = bytes[i];
  return l;
}

TEST(DdsLocatorTest, LoopbackAddressesAreLoopback) {
  EXPECT_TRUE(IsLoopback(V4(127, 0, 0, 1)));
  EXPECT_TRUE(IsLoopback(V4(127, 12, 3, 4)));
  EXPECT_TRUE(IsLoopback(V4(127, 0, 0, 1, /*TCPv4*/ 4)));
  EXPECT_TRUE(IsLoopback(V6({0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1})));
  EXPECT_TRUE(IsLoopback(V6({0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0xff, 0xff, 127, 0, 0, 1})));
  EXPECT_TRUE(IsLoopback(V6({0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1}, /*TCPv6*/ 8)));
  Locator shared_memory;
  shared_memory.kind = 16;
  EXPECT_TRUE(IsLoopback(shared_memory));
}

TEST(DdsLocatorTest, NetworkAndMulticastAddressesAreNot) {
  EXPECT_FALSE(IsLoopback(V4(192, 168, 1, 20)));
  EXPECT_FALSE(IsLoopback(V4(10, 0, 0, 127)));
  EXPECT_FALSE(IsLoopback(V4(239, 255, 0, 1)));  // SPDP multicast
  EXPECT_FALSE(IsLoopback(V4(0, 0, 0, 0)));
  EXPECT_FALSE(IsLoopback(V6({0xfe, 0x80, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1})));
  EXPECT_FALSE(IsLoopback(V6({0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0xff, 0xff, 10, 0, 0, 1})));
  EXPECT_FALSE(IsLoopback(V6({0xff, 0x02, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1})));
  EXPECT_FALSE(IsLoopback(V4(127, 0, 0, 1, /*raw Ethernet*/ 0x8000)));
}

TEST(DdsLocatorTest, APeerIsLoopbackOnlyWhenEveryLocatorIs) {
  EXPECT_EQ(HostOfLocators({V4(127, 0, 0, 1), V4(127, 0, 0, 1)}), PeerHost::kLoopback);
  EXPECT_EQ(HostOfLocators({V4(127, 0, 0, 1), V4(192, 168, 1, 20)}), PeerHost::kElsewhere);
  EXPECT_EQ(HostOfLocators({V4(127, 0, 0, 1), V4(239, 255, 0, 1)}), PeerHost::kElsewhere);
  EXPECT_EQ(HostOfLocators({}), PeerHost::kElsewhere);
}

// The key the server counts failed DDS authentication by: where the peer runs, not what it
// calls its robot, so a token guesser cannot start afresh with each new robot name.
TEST(DdsLocatorTest, APeerIsNamedByItsUnicastAddresses) {
  EXPECT_EQ(AddressOfLocators({V4(192, 168, 1, 20), V4(239, 255, 0, 1), V4(127, 0, 0, 1),
                               V4(10, 0, 0, 7), V4(192, 168, 1, 20)}),
            "10.0.0.7,192.168.1.20");
  EXPECT_EQ(AddressOfLocators({V6({0xfe, 0x80, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1})}),
            "fe80:0:0:0:0:0:0:1");
  EXPECT_EQ(AddressOfLocators({V4(127, 0, 0, 1), V4(127, 0, 0, 1)}), "loopback");
  EXPECT_EQ(AddressOfLocators({V4(239, 255, 0, 1)}), "no unicast locator");
  EXPECT_EQ(AddressOfLocators({}), "no locator");
}

TEST(DdsLocatorTest, AParticipantOfThisProcessIsThisProcessAndAnUnknownGuidUnknown) {
  const std::string config =
      std::string("file://") + std::getenv("VOREX_SOURCE_DIR") + "/deploy/cyclonedds-loopback.xml";
  const uint32_t domain = vorex::testing::LeaseDdsDomain();
  Participant a(domain, config), b(domain, config);
  EXPECT_EQ(a.PeerHostOf(b.guid()), PeerHost::kThisProcess);
  Guid unknown{};
  unknown[0] = 0x42;
  EXPECT_EQ(a.PeerHostOf(unknown), PeerHost::kUnknown);
}

}  // namespace
}  // namespace vorex::dds
