#include "proto/framing.h"

#include <cassert>
#include <climits>
#include <utility>

namespace vorex::wire {

std::string_view ToString(FrameStatus status) {
  switch (status) {
    case FrameStatus::kNeedMore:
      return "need more bytes";
    case FrameStatus::kFrame:
      return "frame";
    case FrameStatus::kTooLarge:
      return "frame too large";
    case FrameStatus::kBadVarint:
      return "bad length prefix";
  }
  return "unknown frame status";
}

std::string_view ToString(MessageStatus status) {
  switch (status) {
    case MessageStatus::kOk:
      return "ok";
    case MessageStatus::kBadMessage:
      return "not a valid message";
    case MessageStatus::kUnknownMessage:
      return "unknown message";
  }
  return "unknown message status";
}

FrameDecoder::FrameDecoder(size_t max_frame_bytes) : max_frame_bytes_(max_frame_bytes) {
  assert(max_frame_bytes <= kMaxFrameBytesCap);
}

void FrameDecoder::Feed(std::string_view bytes) {
  if (failed()) {
    buffer_.clear();
    consumed_ = 0;
    return;
  }
  // Frames already handed out are dropped here, not in Next, so that every body returned
  // since the last Feed stays valid; one erase per Feed keeps the cost linear.
  if (consumed_ > 0) {
    buffer_.erase(0, consumed_);
    consumed_ = 0;
  }
  buffer_.append(bytes);
}

FrameResult FrameDecoder::Next() {
  if (failed()) return {failure_, {}, failure_bytes_};

  const auto* data = reinterpret_cast<const unsigned char*>(buffer_.data()) + consumed_;
  const size_t available = buffer_.size() - consumed_;
  // Read as much of the prefix as has arrived, then judge it: a malformed prefix first, then
  // one over the limit (later bytes only add bits, so a partial prefix already over the limit
  // is final too), then one still incomplete.
  uint64_t length = 0;
  size_t prefix_bytes = 0;
  bool complete = false;
  bool malformed = false;
  while (prefix_bytes < available && prefix_bytes < kMaxVarintBytes) {
    const unsigned char byte = data[prefix_bytes];
    // The tenth byte holds bit 63 alone; anything more is over 64 bits or an 11th byte.
    if (prefix_bytes == kMaxVarintBytes - 1 && byte > 1) {
      malformed = true;
      break;
    }
    length |= uint64_t{byte & 0x7fu} << (7 * prefix_bytes);
    ++prefix_bytes;
    if ((byte & 0x80u) == 0) {
      complete = true;
      break;
    }
  }
  if (malformed) {
    failure_ = FrameStatus::kBadVarint;
    return {failure_, {}, 0};
  }
  if (length > max_frame_bytes_) {
    failure_ = FrameStatus::kTooLarge;
    failure_bytes_ = length;
    return {failure_, {}, length};
  }
  if (!complete) return {FrameStatus::kNeedMore, {}, 0};
  if (available - prefix_bytes < length) return {FrameStatus::kNeedMore, {}, length};

  const std::string_view body(buffer_.data() + consumed_ + prefix_bytes,
                              static_cast<size_t>(length));
  consumed_ += prefix_bytes + static_cast<size_t>(length);
  return {FrameStatus::kFrame, body, length};
}

std::string EncodeVarint(uint64_t value) {
  std::string out;
  while (value >= 0x80) {
    out.push_back(static_cast<char>((value & 0x7f) | 0x80));
    value >>= 7;
  }
  out.push_back(static_cast<char>(value));
  return out;
}

std::string EncodeFrame(const google::protobuf::MessageLite& message) {
  const size_t body_bytes = message.ByteSizeLong();
  if (body_bytes > kMaxFrameBytesCap) return {};
  std::string frame = EncodeVarint(body_bytes);
  const size_t prefix_bytes = frame.size();
  frame.resize(prefix_bytes + body_bytes);
  if (!message.SerializeToArray(frame.data() + prefix_bytes, static_cast<int>(body_bytes))) {
    return {};
  }
  return frame;
}

namespace {

template <class Envelope>
MessageStatus ParseInto(std::string_view body, Envelope& envelope) {
  if (body.size() > static_cast<size_t>(INT_MAX) ||
      !envelope.ParseFromArray(body.data(), static_cast<int>(body.size()))) {
    envelope.Clear();
    return MessageStatus::kBadMessage;
  }
  if (envelope.message_case() == Envelope::MESSAGE_NOT_SET) return MessageStatus::kUnknownMessage;
  return MessageStatus::kOk;
}

}  // namespace

ParsedClientMessage ParseClientMessage(std::string_view body) {
  ParsedClientMessage parsed;
  parsed.status = ParseInto(body, parsed.message);
  return parsed;
}

ParsedServerMessage ParseServerMessage(std::string_view body) {
  ParsedServerMessage parsed;
  parsed.status = ParseInto(body, parsed.message);
  return parsed;
}

Error::Code ErrorCodeFor(FrameStatus status) {
  switch (status) {
    case FrameStatus::kTooLarge:
      return Error::FRAME_TOO_LARGE;
    case FrameStatus::kBadVarint:
      return Error::BAD_FRAME;
    case FrameStatus::kNeedMore:
    case FrameStatus::kFrame:
      break;
  }
  return Error::INTERNAL;
}

Error::Code ErrorCodeFor(MessageStatus status) {
  switch (status) {
    case MessageStatus::kBadMessage:
      return Error::BAD_FRAME;
    case MessageStatus::kUnknownMessage:
      return Error::UNKNOWN_MESSAGE;
    case MessageStatus::kOk:
      break;
  }
  return Error::INTERNAL;
}

bool ClosesConnection(Error::Code code) {
  return code != Error::RATE_LIMITED && code != Error::STORAGE_UNAVAILABLE &&
         code != Error::BAD_COMMAND;
}

ServerMessage MakeError(Error::Code code, std::string message) {
  ServerMessage envelope;
  Error* error = envelope.mutable_error();
  error->set_code(code);
  error->set_message(std::move(message));
  return envelope;
}

}  // namespace vorex::wire
