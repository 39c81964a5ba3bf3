#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <stdexcept>

#include "policy/strategy.h"

namespace vorex {
namespace {

TEST(StrategyFactoryTest, MakesEveryListedStrategyUnderItsName) {
  for (const std::string& name : StrategyNames()) {
    const auto strategy = MakeStrategy(name);
    ASSERT_NE(strategy, nullptr) << name;
    EXPECT_EQ(strategy->Name(), name);
  }
}

TEST(StrategyFactoryTest, ThrowsNamingTheUnknownStrategyAndTheKnownOnes) {
  try {
    MakeStrategy("teleport");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("teleport"));
    for (const std::string& name : StrategyNames()) {
      EXPECT_THAT(e.what(), ::testing::HasSubstr(name));
    }
  }
}

}  // namespace
}  // namespace vorex
