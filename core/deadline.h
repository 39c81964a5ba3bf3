#pragma once
// A point in (steady) wall-clock time after which a long computation gives up with a status.

#include <chrono>

namespace vorex {

class Deadline {
 public:
  using Clock = std::chrono::steady_clock;

  // A deadline that never passes.
  static Deadline Never() { return Deadline(Clock::time_point::max()); }
  static Deadline In(std::chrono::nanoseconds budget) { return Deadline(Clock::now() + budget); }

  bool Expired() const { return at_ != Clock::time_point::max() && Clock::now() >= at_; }

 private:
  explicit Deadline(Clock::time_point at) : at_(at) {}
  Clock::time_point at_;
};

}  // namespace vorex
