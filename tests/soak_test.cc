// The soak in short (bench/soak_bench.cc runs the long one): a few robots against one vorexd
// for half a minute, episode after episode. Asserts only what must hold however loaded the
// machine is: no robot sees an error, goals keep coming, the daemon's memory stays far below a
// generous bound, and it exits 0 on SIGTERM. No timing is asserted.

#include <gtest/gtest.h>

#include <chrono>

#include "bench/soak_fleet.h"
#include "sim/world.h"
#include "tests/daemon_process.h"

namespace vorex {
namespace {

TEST(SoakTest, FleetRunsEpisodesForHalfAMinuteWithoutErrorsAndBoundedMemory) {
  testing::TempDir dir("soak-test");
  testing::Daemon daemon(dir.path(), {"--log-level", "warn"});
  const World world = MakeWorld("hall");
  soak::SoakOptions o;
  o.url = daemon.url();
  o.daemon_pid = daemon.process().pid();
  o.robots = 6;
  o.duration = std::chrono::seconds(30);
  o.interval = std::chrono::seconds(10);
  o.rounds_per_episode = 15;  // several episodes in half a minute

  const soak::SoakReport r = soak::RunSoak(world, o);

  EXPECT_EQ(r.errors, 0) << r.first_error << "\n" << daemon.process().Log();
  EXPECT_GE(r.episodes, 2) << "episodes must end and new ones begin";
  ASSERT_GE(r.intervals.size(), 3u);
  for (const soak::SoakInterval& row : r.intervals) {
    EXPECT_GT(row.goals, 0) << "no goal in the interval ending at " << row.end_s << " s";
    ASSERT_GT(row.rss_kb, 0) << "VmRSS of vorexd not readable";
    // vorexd with a 6-robot fleet on the hall world holds tens of MiB; 1 GiB means a leak.
    EXPECT_LT(row.rss_kb, 1024 * 1024) << "at " << row.end_s << " s";
  }
  EXPECT_EQ(daemon.Stop(), 0) << daemon.process().Log();
}

}  // namespace
}  // namespace vorex
