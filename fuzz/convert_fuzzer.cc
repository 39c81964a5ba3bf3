// libFuzzer target: proto/convert.h, the checks of every field a peer sends (FromWire) and the
// encoding back (ToWire).
//
// Input: one frame body (seeds: the serialized sample messages of proto/wire_samples.h). It is
// parsed as a ClientMessage, as the server does, and as a ServerMessage, as a robot does; the
// message it holds goes through FromWire. Whatever FromWire accepts must encode (ToWire) into a
// message that FromWire accepts again and that encodes to the same bytes: a value the server
// took from a peer is a value it can send and store.

#include <google/protobuf/stubs/logging.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>

#include "fuzz/fuzz_check.h"
#include "proto/convert.h"
#include "proto/framing.h"

namespace {

namespace wire = vorex::wire;

template <class Decoded>
void CheckError(const Decoded& decoded) {
  if (decoded.ok()) return;
  // One clear error naming the bad input: a field path and a reason.
  VOREX_FUZZ_CHECK(!decoded.error().field.empty(), "an error without a field");
  VOREX_FUZZ_CHECK(!decoded.error().reason.empty(), "an error without a reason");
}

// FromWire(ToWire(value)) accepts and keeps "value": the encodings of both are the same bytes.
template <class Info, class Decode>
void CheckRoundTrip(const Info& value, Decode decode) {
  const auto first = wire::ToWire(value);
  const auto again = decode(first);
  if (!again.ok()) {
    std::fprintf(stderr, "re-decoding failed: %s\n", again.error().ToString().c_str());
  }
  VOREX_FUZZ_CHECK(again.ok(), "FromWire refused what ToWire made of a value it accepted");
  VOREX_FUZZ_CHECK(wire::ToWire(again.value()).SerializeAsString() == first.SerializeAsString(),
                   "a value changed through ToWire and FromWire");
}

void FuzzClient(const wire::ClientMessage& m) {
  switch (m.message_case()) {
    case wire::ClientMessage::kHello: {
      const auto hello = wire::FromWire(m.hello());
      CheckError(hello);
      if (hello.ok()) {
        CheckRoundTrip(hello.value(), [](const wire::Hello& h) { return wire::FromWire(h); });
      }
      break;
    }
    case wire::ClientMessage::kObservation: {
      // The server checks the scan against the beams the Hello declared: try the count the
      // scan has (every range is checked) and one it does not have.
      const int beams = m.observation().scan().ranges_size();
      for (const int expected : {beams, beams + 1}) {
        const auto observation = wire::FromWire(m.observation(), expected);
        CheckError(observation);
        if (observation.ok()) {
          VOREX_FUZZ_CHECK(expected == beams, "a scan of the wrong length was accepted");
          CheckRoundTrip(observation.value(), [expected](const wire::Observation& o) {
            return wire::FromWire(o, expected);
          });
        }
      }
      break;
    }
    case wire::ClientMessage::kGoalRequest: {
      const auto request = wire::FromWire(m.goal_request());
      CheckError(request);
      if (request.ok()) {
        CheckRoundTrip(request.value(),
                       [](const wire::GoalRequest& r) { return wire::FromWire(r); });
      }
      break;
    }
    case wire::ClientMessage::kGoalOutcome: {
      const auto outcome = wire::FromWire(m.goal_outcome());
      CheckError(outcome);
      if (outcome.ok()) {
        VOREX_FUZZ_CHECK(outcome.value().status != vorex::GoalStatus::kActive,
                         "an outcome with status kActive");
        CheckRoundTrip(outcome.value(),
                       [](const wire::GoalOutcome& o) { return wire::FromWire(o); });
      }
      break;
    }
    default:
      break;  // Bye and EpisodeReport have no conversion of their own
  }
}

void FuzzServer(const wire::ServerMessage& m) {
  switch (m.message_case()) {
    case wire::ServerMessage::kWelcome: {
      const auto welcome = wire::FromWire(m.welcome());
      CheckError(welcome);
      if (welcome.ok()) {
        CheckRoundTrip(welcome.value(), [](const wire::Welcome& w) { return wire::FromWire(w); });
      }
      break;
    }
    case wire::ServerMessage::kGoal: {
      const auto goal = wire::FromWire(m.goal());
      CheckError(goal);
      if (goal.ok()) {
        CheckRoundTrip(goal.value(), [](const wire::Goal& g) { return wire::FromWire(g); });
      }
      break;
    }
    default:
      break;
  }
}

}  // namespace

// Protobuf logs every string field with invalid UTF-8 it parses; at thousands of inputs a second
// the log would cost more than the parsing. The targets check results, not logs.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  google::protobuf::SetLogHandler(nullptr);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view body(reinterpret_cast<const char*>(data), size);
  const wire::ParsedClientMessage client = wire::ParseClientMessage(body);
  if (client.status == wire::MessageStatus::kOk) FuzzClient(client.message);
  const wire::ParsedServerMessage server = wire::ParseServerMessage(body);
  if (server.status == wire::MessageStatus::kOk) FuzzServer(server.message);
  return 0;
}
