#pragma once
// Test support for the DDS tests: the hub's thread for a DdsTransport, and waiting for DDS
// matches and for a server message addressed to a robot. Waits have generous deadlines and
// fail only when something never happens.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "proto/dds/convert.h"
#include "proto/dds/participant.h"

namespace vorex::testing {

inline constexpr std::chrono::milliseconds kDdsWait{20000};

// The hub's thread: runs posted functions one at a time, in order, until destroyed (then it
// runs what is still queued first). DdsTransport's "post" is Post.
class HubThread {
 public:
  HubThread() : thread_([this] { Run(); }) {}
  ~HubThread() {
    {
      std::lock_guard lock(mutex_);
      done_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }
  HubThread(const HubThread&) = delete;
  HubThread& operator=(const HubThread&) = delete;

  void Post(std::function<void()> f) {
    {
      std::lock_guard lock(mutex_);
      queue_.push_back(std::move(f));
    }
    cv_.notify_all();
  }

 private:
  void Run() {
    std::unique_lock lock(mutex_);
    for (;;) {
      cv_.wait(lock, [&] { return done_ || !queue_.empty(); });
      if (queue_.empty()) return;  // done, and everything posted has run
      std::function<void()> f = std::move(queue_.front());
      queue_.pop_front();
      lock.unlock();
      f();
      lock.lock();
    }
  }

  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<std::function<void()>> queue_;
  bool done_ = false;
  std::thread thread_;  // last: starts after the rest is built
};

// Waits until "endpoint" (a writer when "is_writer") is matched with at least one remote
// endpoint; false after kDdsWait.
inline bool WaitMatched(dds_entity_t endpoint, bool is_writer) {
  const auto deadline = std::chrono::steady_clock::now() + kDdsWait;
  while (dds::MatchedCount(endpoint, is_writer) == 0) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

// Waits until "reader" has a sample of type Msg addressed to (robot, participant); its wire
// form (the last such sample of the batch it came in), or nullopt after "timeout".
template <class Msg>
std::optional<wire::ServerMessage> TakeAddressed(dds_entity_t reader, const std::string& robot,
                                                 const dds::Guid& participant,
                                                 std::chrono::milliseconds timeout = kDdsWait) {
  std::optional<wire::ServerMessage> got;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!got && std::chrono::steady_clock::now() < deadline) {
    dds::TakeAll<Msg>(reader, [&](const Msg& m, const dds_sample_info_t& info) {
      if (info.valid_data &&
          dds::AddressedTo(m.robot_name, m.participant_guid, robot, participant)) {
        got = dds::FromDds(m);
      }
    });
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return got;
}

// A GoalRequest of "robot" at "stamp_s".
inline wire::ClientMessage GoalRequest(uint32_t robot, double stamp_s) {
  wire::ClientMessage m;
  m.mutable_goal_request()->set_robot_id(robot);
  m.mutable_goal_request()->set_stamp_s(stamp_s);
  return m;
}

}  // namespace vorex::testing
