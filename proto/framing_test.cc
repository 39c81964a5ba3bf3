#include "proto/framing.h"

#include <google/protobuf/io/zero_copy_stream_impl_lite.h>
#include <google/protobuf/util/delimited_message_util.h>
#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>

#include <random>
#include <string>
#include <vector>

#include "proto/wire_samples.h"

namespace vorex::wire {
namespace {

using google::protobuf::util::MessageDifferencer;

std::string Bytes(std::initializer_list<int> bytes) {
  std::string out;
  for (int b : bytes) out.push_back(static_cast<char>(b));
  return out;
}

std::string Hex(std::string_view bytes) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string out;
  for (unsigned char c : bytes) {
    if (!out.empty()) out += ' ';
    out += kDigits[c >> 4];
    out += kDigits[c & 15];
  }
  return out;
}

// Feeds "stream" to a decoder in chunks of the sizes "next_chunk" returns and collects every
// frame body; fails the test on any status other than kNeedMore and kFrame.
template <class ChunkSize>
std::vector<std::string> DecodeAll(std::string_view stream, ChunkSize next_chunk) {
  FrameDecoder decoder;
  std::vector<std::string> bodies;
  size_t pos = 0;
  while (pos < stream.size()) {
    const size_t n = std::min(next_chunk(), stream.size() - pos);
    decoder.Feed(stream.substr(pos, n));
    pos += n;
    for (FrameResult r = decoder.Next(); r.status != FrameStatus::kNeedMore; r = decoder.Next()) {
      EXPECT_EQ(r.status, FrameStatus::kFrame) << ToString(r.status);
      if (r.status != FrameStatus::kFrame) return bodies;
      bodies.emplace_back(r.body);
    }
  }
  EXPECT_EQ(decoder.buffered_bytes(), 0u);
  return bodies;
}

std::string ClientStream() {
  std::string stream;
  for (const ClientMessage& m : testing::AllClientMessages()) stream += EncodeFrame(m);
  return stream;
}

std::string ServerStream() {
  std::string stream;
  for (const ServerMessage& m : testing::AllServerMessages()) stream += EncodeFrame(m);
  return stream;
}

void ExpectClientMessages(const std::vector<std::string>& bodies) {
  const std::vector<ClientMessage> expected = testing::AllClientMessages();
  ASSERT_EQ(bodies.size(), expected.size());
  for (size_t i = 0; i < bodies.size(); ++i) {
    ParsedClientMessage parsed = ParseClientMessage(bodies[i]);
    ASSERT_EQ(parsed.status, MessageStatus::kOk) << i;
    EXPECT_TRUE(MessageDifferencer::Equals(parsed.message, expected[i])) << i;
  }
}

void ExpectServerMessages(const std::vector<std::string>& bodies) {
  const std::vector<ServerMessage> expected = testing::AllServerMessages();
  ASSERT_EQ(bodies.size(), expected.size());
  for (size_t i = 0; i < bodies.size(); ++i) {
    ParsedServerMessage parsed = ParseServerMessage(bodies[i]);
    ASSERT_EQ(parsed.status, MessageStatus::kOk) << i;
    EXPECT_TRUE(MessageDifferencer::Equals(parsed.message, expected[i])) << i;
  }
}

TEST(FrameDecoderTest, RoundTripsEveryMessageFedByteByByte) {
  ExpectClientMessages(DecodeAll(ClientStream(), [] { return size_t{1}; }));
  ExpectServerMessages(DecodeAll(ServerStream(), [] { return size_t{1}; }));
}

TEST(FrameDecoderTest, RoundTripsEveryMessageInRandomChunks) {
  for (uint32_t seed = 1; seed <= 20; ++seed) {
    std::mt19937 rng(seed);
    std::uniform_int_distribution<size_t> size(1, 64);
    ExpectClientMessages(DecodeAll(ClientStream(), [&] { return size(rng); }));
    ExpectServerMessages(DecodeAll(ServerStream(), [&] { return size(rng); }));
  }
}

TEST(FrameDecoderTest, RoundTripsWholeStreamInOneFeed) {
  const std::string stream = ClientStream();
  ExpectClientMessages(DecodeAll(stream, [&] { return stream.size(); }));
}

TEST(FrameDecoderTest, BodiesStayValidUntilTheNextFeed) {
  FrameDecoder decoder;
  decoder.Feed(EncodeFrame(testing::SampleHello()) + EncodeFrame(testing::SampleGoalRequest()));
  const FrameResult first = decoder.Next();
  const FrameResult second = decoder.Next();
  ASSERT_EQ(first.status, FrameStatus::kFrame);
  ASSERT_EQ(second.status, FrameStatus::kFrame);
  EXPECT_EQ(ParseClientMessage(first.body).message.message_case(), ClientMessage::kHello);
  EXPECT_EQ(ParseClientMessage(second.body).message.message_case(), ClientMessage::kGoalRequest);
  EXPECT_EQ(decoder.Next().status, FrameStatus::kNeedMore);
}

TEST(FrameDecoderTest, EncodesTheDocumentedExampleFrame) {
  // The example in proto/README.md.
  EXPECT_EQ(Hex(EncodeFrame(testing::SampleGoalRequest())),
            "0d 1a 0b 08 01 11 00 00 00 00 00 00 04 40");
}

TEST(FrameDecoderTest, ReportsFrameOverTheLimitFromThePrefixAlone) {
  FrameDecoder decoder(100);
  decoder.Feed(EncodeVarint(1000));  // the body never arrives
  const FrameResult r = decoder.Next();
  EXPECT_EQ(r.status, FrameStatus::kTooLarge);
  EXPECT_EQ(r.declared_bytes, 1000u);
  EXPECT_TRUE(decoder.failed());
}

TEST(FrameDecoderTest, ReportsTooLargeBeforeThePrefixIsComplete) {
  FrameDecoder decoder(100);
  decoder.Feed(Bytes({0xff, 0xff}));  // already >= 16383, more prefix bytes still to come
  EXPECT_EQ(decoder.Next().status, FrameStatus::kTooLarge);
}

TEST(FrameDecoderTest, AcceptsAFrameExactlyAtTheLimit) {
  ClientMessage m;
  m.mutable_bye()->set_reason(std::string(50, 'x'));
  const std::string frame = EncodeFrame(m);
  const size_t body_bytes = frame.size() - 1;  // one prefix byte
  FrameDecoder at_limit(body_bytes);
  at_limit.Feed(frame);
  EXPECT_EQ(at_limit.Next().status, FrameStatus::kFrame);
  FrameDecoder below(body_bytes - 1);
  below.Feed(frame);
  EXPECT_EQ(below.Next().status, FrameStatus::kTooLarge);
}

TEST(FrameDecoderTest, TooLargeIsFinalAndDropsLaterBytes) {
  FrameDecoder decoder(10);
  decoder.Feed(EncodeVarint(11) + std::string(11, 'a'));
  EXPECT_EQ(decoder.Next().status, FrameStatus::kTooLarge);
  decoder.Feed(EncodeFrame(testing::SampleGoalRequest()));
  EXPECT_EQ(decoder.Next().status, FrameStatus::kTooLarge);
  EXPECT_EQ(decoder.buffered_bytes(), 0u);
}

TEST(FrameDecoderTest, TruncatedFrameStaysNeedMore) {
  const std::string frame = EncodeFrame(testing::SampleObservation());
  FrameDecoder decoder;
  decoder.Feed(frame.substr(0, frame.size() - 1));
  for (int i = 0; i < 3; ++i) EXPECT_EQ(decoder.Next().status, FrameStatus::kNeedMore);
  EXPECT_EQ(decoder.buffered_bytes(), frame.size() - 1);
  decoder.Feed(frame.substr(frame.size() - 1));
  EXPECT_EQ(decoder.Next().status, FrameStatus::kFrame);
}

TEST(FrameDecoderTest, TruncatedPrefixStaysNeedMore) {
  FrameDecoder decoder;
  decoder.Feed(Bytes({0x80}));
  EXPECT_EQ(decoder.Next().status, FrameStatus::kNeedMore);
  EXPECT_FALSE(decoder.failed());
}

TEST(FrameDecoderTest, RejectsAPrefixOfMoreThanTenBytes) {
  FrameDecoder decoder(kMaxFrameBytesCap);
  decoder.Feed(std::string(11, static_cast<char>(0x80)));
  EXPECT_EQ(decoder.Next().status, FrameStatus::kBadVarint);
}

TEST(FrameDecoderTest, RejectsATenByteVarintOverSixtyFourBits) {
  FrameDecoder decoder(kMaxFrameBytesCap);
  decoder.Feed(std::string(9, static_cast<char>(0x80)) + Bytes({0x02}));
  EXPECT_EQ(decoder.Next().status, FrameStatus::kBadVarint);
  EXPECT_TRUE(decoder.failed());
}

TEST(FrameDecoderTest, ATenByteVarintWithinSixtyFourBitsIsTooLargeNotBad) {
  FrameDecoder decoder(kMaxFrameBytesCap);
  decoder.Feed(std::string(9, static_cast<char>(0x80)) + Bytes({0x01}));  // 2^63
  const FrameResult r = decoder.Next();
  EXPECT_EQ(r.status, FrameStatus::kTooLarge);
  EXPECT_EQ(r.declared_bytes, uint64_t{1} << 63);
}

TEST(FrameDecoderTest, AcceptsANonMinimalPrefix) {
  // Protobuf's own reader accepts zero-padded varints; so do we.
  FrameDecoder decoder;
  decoder.Feed(Bytes({0x82, 0x80, 0x00, 'a', 'b'}));
  const FrameResult r = decoder.Next();
  ASSERT_EQ(r.status, FrameStatus::kFrame);
  EXPECT_EQ(r.body, "ab");
}

TEST(FrameDecoderTest, BadVarintIsFinal) {
  FrameDecoder decoder(kMaxFrameBytesCap);
  decoder.Feed(std::string(10, static_cast<char>(0xff)));
  EXPECT_EQ(decoder.Next().status, FrameStatus::kBadVarint);
  decoder.Feed(EncodeFrame(testing::SampleGoalRequest()));
  EXPECT_EQ(decoder.Next().status, FrameStatus::kBadVarint);
}

TEST(ParseMessageTest, EmptyEnvelopeIsAnUnknownMessage) {
  const std::string frame = EncodeFrame(ClientMessage());
  EXPECT_EQ(Hex(frame), "00");
  FrameDecoder decoder;
  decoder.Feed(frame);
  const FrameResult r = decoder.Next();
  ASSERT_EQ(r.status, FrameStatus::kFrame);
  EXPECT_TRUE(r.body.empty());
  EXPECT_EQ(ParseClientMessage(r.body).status, MessageStatus::kUnknownMessage);
  EXPECT_EQ(ParseServerMessage(r.body).status, MessageStatus::kUnknownMessage);
}

TEST(ParseMessageTest, MessageFromALaterVersionIsAnUnknownMessage) {
  // Field 99, length-delimited, 2 bytes: a message this version has no name for.
  EXPECT_EQ(ParseClientMessage(Bytes({0x9a, 0x06, 0x02, 0x08, 0x01})).status,
            MessageStatus::kUnknownMessage);
}

TEST(ParseMessageTest, GarbageIsABadMessage) {
  EXPECT_EQ(ParseClientMessage(Bytes({0x0f})).status, MessageStatus::kBadMessage);  // wire type 7
  EXPECT_EQ(ParseClientMessage(Bytes({0x0a, 0x05, 0x08})).status,
            MessageStatus::kBadMessage);  // hello cut short
  EXPECT_EQ(ParseClientMessage(Bytes({0xff, 0xff, 0xff})).status, MessageStatus::kBadMessage);
  EXPECT_EQ(ParseServerMessage("GET / HTTP/1.1\r\n\r\n").status, MessageStatus::kBadMessage);
}

TEST(ParseMessageTest, InvalidUtf8InAStringIsABadMessage) {
  ClientMessage m = testing::SampleHello();
  m.mutable_hello()->set_robot_name("robot\xff");
  std::string body;
  // Serializing reports the bad string in the log but still writes it, which is what a
  // misbehaving client in another language could send.
  m.SerializeToString(&body);
  EXPECT_EQ(ParseClientMessage(body).status, MessageStatus::kBadMessage);
}

TEST(FrameDecoderTest, SurvivesRandomGarbage) {
  std::mt19937 rng(1234);
  std::uniform_int_distribution<int> byte(0, 255);
  int frames = 0;
  for (int trial = 0; trial < 500; ++trial) {
    FrameDecoder decoder(256);
    std::string garbage(64, '\0');
    for (char& c : garbage) c = static_cast<char>(byte(rng));
    decoder.Feed(garbage);
    for (FrameResult r = decoder.Next(); r.status == FrameStatus::kFrame; r = decoder.Next()) {
      ++frames;
      const MessageStatus s = ParseClientMessage(r.body).status;
      EXPECT_TRUE(s == MessageStatus::kOk || s == MessageStatus::kBadMessage ||
                  s == MessageStatus::kUnknownMessage);
    }
  }
  EXPECT_GT(frames, 0);
}

TEST(InteropTest, FrameDecoderReadsProtobufsOwnDelimitedWriter) {
  std::string stream;
  {
    google::protobuf::io::StringOutputStream out(&stream);
    for (const ClientMessage& m : testing::AllClientMessages()) {
      ASSERT_TRUE(google::protobuf::util::SerializeDelimitedToZeroCopyStream(m, &out));
    }
  }
  EXPECT_EQ(stream, ClientStream());
  ExpectClientMessages(DecodeAll(stream, [] { return size_t{3}; }));
}

TEST(InteropTest, ProtobufsOwnDelimitedReaderReadsEncodeFrame) {
  const std::string stream = ServerStream();
  google::protobuf::io::ArrayInputStream in(stream.data(), static_cast<int>(stream.size()));
  for (const ServerMessage& expected : testing::AllServerMessages()) {
    ServerMessage m;
    bool clean_eof = false;
    ASSERT_TRUE(google::protobuf::util::ParseDelimitedFromZeroCopyStream(&m, &in, &clean_eof));
    EXPECT_TRUE(MessageDifferencer::Equals(m, expected));
  }
  ServerMessage end;
  bool clean_eof = false;
  EXPECT_FALSE(google::protobuf::util::ParseDelimitedFromZeroCopyStream(&end, &in, &clean_eof));
  EXPECT_TRUE(clean_eof);
}

TEST(ErrorCodeTest, MapsEveryFailureToItsCode) {
  EXPECT_EQ(ErrorCodeFor(FrameStatus::kTooLarge), Error::FRAME_TOO_LARGE);
  EXPECT_EQ(ErrorCodeFor(FrameStatus::kBadVarint), Error::BAD_FRAME);
  EXPECT_EQ(ErrorCodeFor(MessageStatus::kBadMessage), Error::BAD_FRAME);
  EXPECT_EQ(ErrorCodeFor(MessageStatus::kUnknownMessage), Error::UNKNOWN_MESSAGE);
}

TEST(ErrorCodeTest, OnlyRateLimitingStorageUnavailableAndBadCommandKeepTheConnection) {
  for (int code = Error::Code_MIN; code <= Error::Code_MAX; ++code) {
    EXPECT_EQ(ClosesConnection(static_cast<Error::Code>(code)),
              code != Error::RATE_LIMITED && code != Error::STORAGE_UNAVAILABLE &&
                  code != Error::BAD_COMMAND)
        << Error::Code_Name(code);
  }
}

TEST(ErrorCodeTest, MakeErrorRoundTrips) {
  const ServerMessage m = MakeError(Error::WRONG_ROBOT, "goal_request.robot_id: 4 is not yours");
  FrameDecoder decoder;
  decoder.Feed(EncodeFrame(m));
  const ParsedServerMessage parsed = ParseServerMessage(decoder.Next().body);
  ASSERT_EQ(parsed.status, MessageStatus::kOk);
  EXPECT_EQ(parsed.message.error().code(), Error::WRONG_ROBOT);
  EXPECT_EQ(parsed.message.error().message(), "goal_request.robot_id: 4 is not yours");
}

}  // namespace
}  // namespace vorex::wire
