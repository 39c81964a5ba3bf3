#include "core/robot_id.h"

#include <gtest/gtest.h>

#include <sstream>
#include <type_traits>
#include <unordered_set>

namespace vorex {
namespace {

TEST(RobotIdTest, IsNotAnInt) {
  static_assert(!std::is_convertible_v<int, RobotId>, "an int is no robot id");
  static_assert(!std::is_convertible_v<RobotId, int>, "a robot id is no int");
  EXPECT_EQ(RobotId().value, 0);
  EXPECT_EQ(RobotId(7).value, 7);
}

TEST(RobotIdTest, ComparesByValue) {
  EXPECT_EQ(RobotId(3), RobotId(3));
  EXPECT_NE(RobotId(3), RobotId(4));
  EXPECT_LT(RobotId(3), RobotId(4));
  EXPECT_GT(RobotId(10), RobotId(9));
}

TEST(RobotIdTest, HashesAndPrintsAsItsValue) {
  const std::unordered_set<RobotId> ids = {RobotId(1), RobotId(2), RobotId(1)};
  EXPECT_EQ(ids.size(), 2u);
  EXPECT_EQ(ToString(RobotId(12)), "12");
  std::ostringstream out;
  out << RobotId(5);
  EXPECT_EQ(out.str(), "5");
}

}  // namespace
}  // namespace vorex
