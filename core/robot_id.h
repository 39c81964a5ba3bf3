#pragma once
// The id of a robot in the decision service: 0, 1, 2... in order of arrival (the wire carries
// it as an unsigned integer, storage as robots.robot_index). A distinct type, so that an id is
// never mistaken for an index into some array, a count or a step.

#include <compare>
#include <cstddef>
#include <functional>
#include <ostream>
#include <string>

namespace vorex {

struct RobotId {
  constexpr RobotId() = default;
  constexpr explicit RobotId(int id) : value(id) {}

  int value = 0;

  friend constexpr auto operator<=>(RobotId, RobotId) = default;
};

// "7" for RobotId(7): the id as logs, messages and the wire write it.
inline std::string ToString(RobotId id) { return std::to_string(id.value); }
inline std::ostream& operator<<(std::ostream& out, RobotId id) { return out << id.value; }

}  // namespace vorex

template <>
struct std::hash<vorex::RobotId> {
  size_t operator()(vorex::RobotId id) const noexcept { return std::hash<int>{}(id.value); }
};
