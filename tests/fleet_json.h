#pragma once
// Test support: `vorex` commands that print JSON (`vorex fleet --json`, `vorex sim --json`), and
// their episode lines compared without what differs between runs (wall time, the server).

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "tests/daemon_process.h"

namespace vorex::testing {

// The first JSON line of `VOREX_CLI args --json` (a test failure when it exits non-zero).
inline nlohmann::json RunJson(const std::string& cli, const std::string& args) {
  const auto [out, code] = RunCommand(cli + " " + args + " --json");
  EXPECT_EQ(code, 0) << args << "\n" << out;
  return nlohmann::json::parse(out.substr(0, out.find('\n')));
}

// An episode's JSON without wall_s and server: what a fleet and `vorex sim` share.
inline nlohmann::json WithoutWall(nlohmann::json j) {
  j.erase("wall_s");
  j.erase("server");
  return j;
}

}  // namespace vorex::testing
