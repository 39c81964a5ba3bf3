// libFuzzer target: proto/framing.h, the frame decoder and the envelope parsers, on an
// arbitrary byte stream as a TCP peer would send it.
//
// Input: the raw stream (seeds: framed sample messages). It is decoded three ways, and the
// three must agree:
//   1. fed at once, with the default frame limit;
//   2. fed in chunks (sizes drawn from a hash of the input), with the default limit: the same
//      frames and the same final status as 1;
//   3. fed at once, with a 64-byte limit: the frames of 1 up to the first one over 64 bytes,
//      then kTooLarge naming its length.
// Every frame body is parsed as a ClientMessage and a ServerMessage; a message that parses
// re-encodes (EncodeFrame) into one frame that decodes and parses to the same message.

#include <google/protobuf/stubs/logging.h>

#include <cstddef>
#include <cstdint>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include "fuzz/fuzz_check.h"
#include "proto/framing.h"

namespace {

using vorex::wire::FrameDecoder;
using vorex::wire::FrameResult;
using vorex::wire::FrameStatus;
using vorex::wire::MessageStatus;

struct Decoding {
  std::vector<std::string> frames;
  FrameStatus final_status = FrameStatus::kNeedMore;
  uint64_t final_declared = 0;
};

// Takes every frame Next has, checking the decoder's promises on each result.
void Drain(FrameDecoder& decoder, size_t last_feed_bytes, Decoding& out) {
  // The memory bound of framing.h: one frame plus what the last Feed added after it.
  VOREX_FUZZ_CHECK(decoder.buffered_bytes() <=
                       decoder.max_frame_bytes() + vorex::wire::kMaxVarintBytes + last_feed_bytes,
                   "buffered bytes over the documented bound");
  for (;;) {
    const FrameResult r = decoder.Next();
    switch (r.status) {
      case FrameStatus::kFrame:
        VOREX_FUZZ_CHECK(r.body.size() == r.declared_bytes, "body length differs from prefix");
        VOREX_FUZZ_CHECK(r.body.size() <= decoder.max_frame_bytes(), "frame over the limit");
        out.frames.emplace_back(r.body);
        continue;
      case FrameStatus::kNeedMore:
        VOREX_FUZZ_CHECK(!decoder.failed(), "kNeedMore from a failed decoder");
        VOREX_FUZZ_CHECK(r.declared_bytes <= decoder.max_frame_bytes(),
                         "pending frame over the limit");
        out.final_status = r.status;
        out.final_declared = r.declared_bytes;
        return;
      case FrameStatus::kTooLarge:
      case FrameStatus::kBadVarint: {
        VOREX_FUZZ_CHECK(decoder.failed(), "failure status from a decoder not failed");
        if (r.status == FrameStatus::kTooLarge) {
          VOREX_FUZZ_CHECK(r.declared_bytes > decoder.max_frame_bytes(),
                           "kTooLarge for a length within the limit");
        }
        VOREX_FUZZ_CHECK(vorex::wire::ErrorCodeFor(r.status) != vorex::wire::Error::INTERNAL,
                         "a framing failure without an error code");
        // Final: the same status again, and later bytes are dropped.
        const FrameResult again = decoder.Next();
        VOREX_FUZZ_CHECK(again.status == r.status && again.declared_bytes == r.declared_bytes,
                         "a final status changed");
        decoder.Feed("\x01\x02\x03");
        VOREX_FUZZ_CHECK(decoder.buffered_bytes() == 0, "a failed decoder kept bytes");
        VOREX_FUZZ_CHECK(decoder.Next().status == r.status, "a final status changed on Feed");
        out.final_status = r.status;
        out.final_declared = r.declared_bytes;
        return;
      }
    }
  }
}

Decoding DecodeAtOnce(std::string_view stream, size_t max_frame_bytes) {
  FrameDecoder decoder(max_frame_bytes);
  decoder.Feed(stream);
  Decoding out;
  Drain(decoder, stream.size(), out);
  return out;
}

Decoding DecodeInChunks(std::string_view stream, uint64_t seed) {
  FrameDecoder decoder;
  std::minstd_rand rng(static_cast<std::minstd_rand::result_type>(seed | 1));
  Decoding out;
  size_t at = 0;
  while (at < stream.size() && !decoder.failed()) {
    // Mostly tiny chunks (a prefix split across reads), sometimes large ones.
    const size_t want = rng() % 4 == 0 ? 1 + rng() % 4096 : 1 + rng() % 7;
    const std::string_view chunk = stream.substr(at, want);
    at += chunk.size();
    decoder.Feed(chunk);
    Drain(decoder, chunk.size(), out);
  }
  if (stream.empty()) Drain(decoder, 0, out);
  return out;
}

// The envelopes of one frame body: whatever parses must survive a re-encode as one frame.
template <class Parsed, class ParseFn>
void CheckEnvelope(std::string_view body, ParseFn parse) {
  const Parsed parsed = parse(body);
  if (parsed.status != MessageStatus::kOk) {
    VOREX_FUZZ_CHECK(vorex::wire::ErrorCodeFor(parsed.status) != vorex::wire::Error::INTERNAL,
                     "a parse failure without an error code");
    return;
  }
  const std::string frame = vorex::wire::EncodeFrame(parsed.message);
  VOREX_FUZZ_CHECK(!frame.empty(), "a parsed message did not encode");
  FrameDecoder decoder(vorex::wire::kMaxFrameBytesCap);
  decoder.Feed(frame);
  const FrameResult r = decoder.Next();
  VOREX_FUZZ_CHECK(r.status == FrameStatus::kFrame, "an encoded frame did not decode");
  VOREX_FUZZ_CHECK(decoder.buffered_bytes() == 0, "an encoded frame left bytes behind");
  const Parsed again = parse(r.body);
  VOREX_FUZZ_CHECK(again.status == MessageStatus::kOk, "a re-encoded message did not parse");
  VOREX_FUZZ_CHECK(again.message.SerializeAsString() == parsed.message.SerializeAsString(),
                   "a message changed through EncodeFrame");
}

uint64_t Fnv1a(std::string_view bytes) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : bytes) h = (h ^ c) * 1099511628211ull;
  return h;
}

}  // namespace

// Protobuf logs every string field with invalid UTF-8 it parses; at thousands of inputs a second
// the log would cost more than the parsing. The targets check results, not logs.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  google::protobuf::SetLogHandler(nullptr);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view stream(reinterpret_cast<const char*>(data), size);

  const Decoding whole = DecodeAtOnce(stream, vorex::wire::kDefaultMaxFrameBytes);
  const Decoding chunked = DecodeInChunks(stream, Fnv1a(stream));
  VOREX_FUZZ_CHECK(chunked.frames == whole.frames, "chunked feeding changed the frames");
  // A prefix split across reads may be judged before it is complete (framing.h): a partial
  // length already over the limit is kTooLarge "at least" that long, even where the whole
  // prefix would turn out malformed (kBadVarint). Everything else is independent of chunking.
  if (chunked.final_status == FrameStatus::kTooLarge) {
    VOREX_FUZZ_CHECK(whole.final_status == FrameStatus::kTooLarge ||
                         whole.final_status == FrameStatus::kBadVarint,
                     "chunked feeding made a frame too large");
    if (whole.final_status == FrameStatus::kTooLarge) {
      VOREX_FUZZ_CHECK(chunked.final_declared <= whole.final_declared,
                       "chunked feeding overstated a failing length");
    }
  } else {
    VOREX_FUZZ_CHECK(chunked.final_status == whole.final_status,
                     "chunked feeding changed the final status");
  }

  constexpr size_t kSmallLimit = 64;
  const Decoding small = DecodeAtOnce(stream, kSmallLimit);
  size_t fitting = 0;
  while (fitting < whole.frames.size() && whole.frames[fitting].size() <= kSmallLimit) ++fitting;
  VOREX_FUZZ_CHECK(small.frames.size() == fitting, "a smaller limit changed the frames before it");
  for (size_t i = 0; i < fitting; ++i) {
    VOREX_FUZZ_CHECK(small.frames[i] == whole.frames[i], "a smaller limit changed a frame");
  }
  if (fitting < whole.frames.size()) {
    VOREX_FUZZ_CHECK(small.final_status == FrameStatus::kTooLarge &&
                         small.final_declared == whole.frames[fitting].size(),
                     "a frame over the smaller limit was not kTooLarge with its length");
  }

  for (const std::string& body : whole.frames) {
    CheckEnvelope<vorex::wire::ParsedClientMessage>(body, vorex::wire::ParseClientMessage);
    CheckEnvelope<vorex::wire::ParsedServerMessage>(body, vorex::wire::ParseServerMessage);
  }
  return 0;
}
