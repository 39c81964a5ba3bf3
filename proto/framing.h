#pragma once
// Protobuf's standard delimited framing over a byte stream: each frame is a base-128 varint
// holding the body's length in bytes, then the body (one serialized message). This is what
// google::protobuf::util::SerializeDelimitedToZeroCopyStream writes and what Java's
// writeDelimitedTo / Python's _VarintBytes + SerializeToString produce, so any protobuf
// library can speak it. Every outcome a peer can cause is a status value, never an exception.

#include <google/protobuf/message_lite.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "proto/vorex.pb.h"

namespace vorex::wire {

// The default limit on a frame's body [bytes]. A full 720-beam observation is about 3 KiB.
inline constexpr size_t kDefaultMaxFrameBytes = 64 * 1024;
// The largest limit a FrameDecoder takes [bytes]: protobuf parses at most 2 GiB - 1.
inline constexpr size_t kMaxFrameBytesCap = 0x7fffffff;
// A varint is at most 10 bytes (64 bits, 7 per byte).
inline constexpr size_t kMaxVarintBytes = 10;

enum class FrameStatus {
  kNeedMore,   // no complete frame buffered yet; Feed more bytes
  kFrame,      // a complete frame; its body is in FrameResult::body
  kTooLarge,   // the length prefix is over the limit (known from the prefix alone)
  kBadVarint,  // the prefix is not a varint: over 10 bytes, or over 64 bits
};

std::string_view ToString(FrameStatus status);

struct FrameResult {
  FrameStatus status = FrameStatus::kNeedMore;
  // kFrame: the body, valid until the next Feed (further Next calls leave it valid).
  std::string_view body;
  // The length the prefix declared [bytes]: for kFrame the body's; for kNeedMore the pending
  // frame's once its prefix is complete (else 0); for kTooLarge the value that broke the
  // limit (at least that much when the prefix was rejected before it was complete).
  uint64_t declared_bytes = 0;
};

// Splits a byte stream into frames as the bytes arrive. Feed what the socket gave, then call
// Next until it returns kNeedMore. kTooLarge and kBadVarint are final: the stream cannot be
// resynchronised, so every later Next returns the same status and Feed drops its bytes; the
// caller answers with an Error and closes the connection.
//
// Memory: the decoder holds at most one frame (prefix and body, so "max_frame_bytes" + 10)
// plus whatever the last Feed added after it; a body over the limit is never buffered.
class FrameDecoder {
 public:
  // "max_frame_bytes" [bytes], the largest body accepted, at most kMaxFrameBytesCap.
  explicit FrameDecoder(size_t max_frame_bytes = kDefaultMaxFrameBytes);

  void Feed(std::string_view bytes);
  FrameResult Next();

  size_t max_frame_bytes() const { return max_frame_bytes_; }
  // Bytes received but not yet returned as a frame (a partial frame, or frames not yet taken
  // with Next) [bytes].
  size_t buffered_bytes() const { return buffer_.size() - consumed_; }
  // True after kTooLarge or kBadVarint.
  bool failed() const { return failure_ != FrameStatus::kNeedMore; }

 private:
  size_t max_frame_bytes_;
  std::string buffer_;
  size_t consumed_ = 0;  // bytes at the front of buffer_ already returned by Next
  FrameStatus failure_ = FrameStatus::kNeedMore;
  uint64_t failure_bytes_ = 0;
};

// One frame holding "message": its length as a varint, then its serialization. Returns an
// empty string (never a valid frame) when the message cannot be serialized (over 2 GiB, or a
// proto2 message with required fields missing).
std::string EncodeFrame(const google::protobuf::MessageLite& message);

// The varint prefix alone, for writers that serialize the body themselves.
std::string EncodeVarint(uint64_t value);

enum class MessageStatus {
  kOk,              // the envelope parsed and holds one known message
  kBadMessage,      // the body is not a valid serialization of the envelope (garbage)
  kUnknownMessage,  // it parsed, but none of the known messages is set (an empty body, or a
                    // message from a later protocol version)
};

std::string_view ToString(MessageStatus status);

struct ParsedClientMessage {
  MessageStatus status = MessageStatus::kBadMessage;
  ClientMessage message;  // meaningful when status is kOk
};

struct ParsedServerMessage {
  MessageStatus status = MessageStatus::kBadMessage;
  ServerMessage message;  // meaningful when status is kOk
};

// Parses one frame body (FrameResult::body) as the envelope each side receives.
ParsedClientMessage ParseClientMessage(std::string_view body);
ParsedServerMessage ParseServerMessage(std::string_view body);

// The error code the server sends for a framing or parsing failure: kTooLarge ->
// FRAME_TOO_LARGE, kBadVarint and kBadMessage -> BAD_FRAME, kUnknownMessage -> UNKNOWN_MESSAGE.
// Only for failures: kNeedMore, kFrame and kOk have no error and give INTERNAL.
Error::Code ErrorCodeFor(FrameStatus status);
Error::Code ErrorCodeFor(MessageStatus status);

// Whether the server closes the connection after sending this error (every code but
// RATE_LIMITED and STORAGE_UNAVAILABLE; see proto/README.md).
bool ClosesConnection(Error::Code code);

// A ServerMessage holding an Error.
ServerMessage MakeError(Error::Code code, std::string message);

}  // namespace vorex::wire
