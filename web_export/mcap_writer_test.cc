// The MCAP writer against the specification: record layout, CRCs of known input, and files it
// wrote read back by the small reader below (which follows the specification, not the writer).

#include "web_export/mcap_writer.h"

#include <gtest/gtest.h>
#include <lz4frame.h>
#include <unistd.h>
#include <zstd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <string>
#include <vector>

namespace vorex::mcap {
namespace {

namespace fs = std::filesystem;

using Bytes = std::vector<uint8_t>;

const Bytes kMagic = {0x89, 'M', 'C', 'A', 'P', 0x30, '\r', '\n'};

class TempDir {
 public:
  TempDir()
      : path_(fs::temp_directory_path() /
              ("vorex_mcap_test_" + std::to_string(getpid()) + "_" +
               ::testing::UnitTest::GetInstance()->current_test_info()->name())) {
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  fs::path operator/(const std::string& name) const { return path_ / name; }

 private:
  fs::path path_;
};

Bytes ReadAll(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

Bytes Span(const Bytes& b, size_t offset, size_t size) {
  return Bytes(b.begin() + static_cast<long>(offset), b.begin() + static_cast<long>(offset + size));
}

// Little-endian field reader over a byte range; fails the test on a read past the end.
class Cursor {
 public:
  Cursor(const Bytes& b, size_t begin, size_t end) : b_(b), pos_(begin), end_(end) {}
  uint64_t Le(int n) {
    Need(static_cast<size_t>(n));
    uint64_t v = 0;
    for (int i = 0; i < n; ++i) v |= uint64_t{b_[pos_ + static_cast<size_t>(i)]} << (8 * i);
    pos_ += static_cast<size_t>(n);
    return v;
  }
  uint8_t U8() { return static_cast<uint8_t>(Le(1)); }
  uint16_t U16() { return static_cast<uint16_t>(Le(2)); }
  uint32_t U32() { return static_cast<uint32_t>(Le(4)); }
  uint64_t U64() { return Le(8); }
  Bytes Raw(size_t n) {
    Need(n);
    Bytes out = Span(b_, pos_, n);
    pos_ += n;
    return out;
  }
  std::string Str() {
    const Bytes raw = Raw(U32());
    return {raw.begin(), raw.end()};
  }
  std::map<std::string, std::string> StringMap() {
    std::map<std::string, std::string> m;
    const uint32_t n = U32();
    const size_t stop = pos_ + n;
    while (pos_ < stop) {
      std::string k = Str();
      m[k] = Str();
    }
    EXPECT_EQ(pos_, stop);
    return m;
  }
  std::map<uint16_t, uint64_t> U16U64Map() {
    std::map<uint16_t, uint64_t> m;
    const uint32_t n = U32();
    EXPECT_EQ(n % 10, 0u);
    for (uint32_t i = 0; i < n / 10; ++i) {
      const uint16_t k = U16();
      m[k] = U64();
    }
    return m;
  }
  size_t pos() const { return pos_; }
  bool done() const { return pos_ >= end_; }

 private:
  void Need(size_t n) const {
    if (pos_ + n > end_) throw std::out_of_range("read past the record");
  }
  const Bytes& b_;
  size_t pos_;
  size_t end_;
};

struct RawRecord {
  uint8_t opcode;
  size_t offset;   // of the opcode
  size_t content;  // of the content
  size_t length;   // of the content
};

// The records of b[begin, end).
std::vector<RawRecord> Records(const Bytes& b, size_t begin, size_t end) {
  std::vector<RawRecord> out;
  Cursor c(b, begin, end);
  while (!c.done()) {
    const size_t at = c.pos();
    const uint8_t op = c.U8();
    const uint64_t len = c.U64();
    out.push_back({op, at, c.pos(), static_cast<size_t>(len)});
    c.Raw(static_cast<size_t>(len));
  }
  return out;
}

struct ReadMessage {
  uint16_t channel;
  uint32_t sequence;
  uint64_t log_time;
  uint64_t publish_time;
  Bytes data;
};

struct ReadChannel {
  uint16_t schema_id;
  std::string topic;
  std::string encoding;
  std::map<std::string, std::string> metadata;
};

// What the small reader found, after checking every CRC, index and offset it met.
struct ReadFile {
  std::string profile;
  std::map<uint16_t, std::pair<std::string, std::string>> schemas;  // id -> (name, data)
  std::map<uint16_t, ReadChannel> channels;
  std::vector<ReadMessage> messages;  // in file order
  int chunks = 0;
  std::string compression;
};

Bytes Decompress(const std::string& compression, const Bytes& in, size_t size) {
  Bytes out(size);
  if (compression == "zstd") {
    const size_t n = ZSTD_decompress(out.data(), out.size(), in.data(), in.size());
    EXPECT_FALSE(ZSTD_isError(n));
    EXPECT_EQ(n, size);
  } else if (compression == "lz4") {
    LZ4F_dctx* ctx = nullptr;
    EXPECT_FALSE(LZ4F_isError(LZ4F_createDecompressionContext(&ctx, LZ4F_VERSION)));
    size_t out_size = out.size();
    size_t in_size = in.size();
    const size_t r = LZ4F_decompress(ctx, out.data(), &out_size, in.data(), &in_size, nullptr);
    EXPECT_EQ(r, 0u);  // the frame is complete
    EXPECT_EQ(out_size, size);
    LZ4F_freeDecompressionContext(ctx);
  } else {
    EXPECT_EQ(compression, "");
    out = in;
  }
  return out;
}

ReadFile Read(const fs::path& path) {
  const Bytes b = ReadAll(path);
  ReadFile f;
  EXPECT_GE(b.size(), 2 * kMagic.size() + 29);
  EXPECT_EQ(Span(b, 0, 8), kMagic);
  EXPECT_EQ(Span(b, b.size() - 8, 8), kMagic);

  // Footer: the last record before the trailing magic, 1 + 8 + 20 bytes.
  const size_t footer = b.size() - 8 - 29;
  Cursor fc(b, footer, b.size() - 8);
  EXPECT_EQ(fc.U8(), 0x02);
  EXPECT_EQ(fc.U64(), 20u);
  const uint64_t summary_start = fc.U64();
  const uint64_t summary_offset_start = fc.U64();
  const uint32_t summary_crc = fc.U32();
  EXPECT_EQ(summary_crc, Crc32(Span(b, summary_start, footer + 1 + 8 + 16 - summary_start)));

  // The data section, from the Header to the DataEnd.
  const std::vector<RawRecord> data = Records(b, 8, summary_start);
  EXPECT_EQ(data.front().opcode, 0x01);
  EXPECT_EQ(data.back().opcode, 0x0F);
  {
    Cursor h(b, data.front().content, data.front().content + data.front().length);
    f.profile = h.Str();
    EXPECT_EQ(h.Str(), "vorex");
  }
  Cursor de(b, data.back().content, data.back().content + data.back().length);
  EXPECT_EQ(de.U32(), Crc32(Span(b, 0, data.back().offset)));

  std::map<size_t, std::map<uint16_t, std::vector<std::pair<uint64_t, uint64_t>>>> indexes;
  std::map<size_t, Bytes> chunk_records;  // chunk offset -> uncompressed records
  size_t last_chunk = 0;
  auto read_inner = [&f](const Bytes& records, size_t chunk_offset,
                         std::map<size_t, size_t>& offsets) {
    for (const RawRecord& r : Records(records, 0, records.size())) {
      Cursor c(records, r.content, r.content + r.length);
      EXPECT_EQ(r.opcode, 0x05) << "only messages in chunks";
      ReadMessage m{c.U16(), c.U32(), c.U64(), c.U64(), {}};
      m.data = c.Raw(r.length - 22);
      offsets[r.offset] = f.messages.size();
      f.messages.push_back(std::move(m));
    }
    (void)chunk_offset;
  };
  std::map<size_t, std::map<size_t, size_t>> message_at;  // chunk -> record offset -> message
  for (const RawRecord& r : data) {
    Cursor c(b, r.content, r.content + r.length);
    if (r.opcode == 0x03) {
      const uint16_t id = c.U16();
      std::string name = c.Str();
      EXPECT_EQ(c.Str(), "ros2msg");
      f.schemas[id] = {name, c.Str()};
    } else if (r.opcode == 0x04) {
      const uint16_t id = c.U16();
      ReadChannel ch;
      ch.schema_id = c.U16();
      EXPECT_TRUE(f.schemas.count(ch.schema_id)) << "schema before channel";
      ch.topic = c.Str();
      ch.encoding = c.Str();
      ch.metadata = c.StringMap();
      f.channels[id] = ch;
    } else if (r.opcode == 0x06) {
      ++f.chunks;
      const uint64_t start = c.U64();
      const uint64_t end = c.U64();
      const uint64_t size = c.U64();
      const uint32_t crc = c.U32();
      f.compression = c.Str();
      const Bytes stored = c.Raw(static_cast<size_t>(c.U64()));
      const Bytes records = Decompress(f.compression, stored, static_cast<size_t>(size));
      EXPECT_EQ(crc, Crc32(records));
      const size_t first = f.messages.size();
      read_inner(records, r.offset, message_at[r.offset]);
      for (size_t i = first; i < f.messages.size(); ++i) {
        EXPECT_TRUE(f.channels.count(f.messages[i].channel)) << "channel before message";
        EXPECT_GE(f.messages[i].log_time, start);
        EXPECT_LE(f.messages[i].log_time, end);
      }
      chunk_records[r.offset] = records;
      last_chunk = r.offset;
    } else if (r.opcode == 0x07) {
      const uint16_t channel = c.U16();
      const uint32_t n = c.U32();
      EXPECT_EQ(n % 16, 0u);
      auto& entries = indexes[last_chunk][channel];
      for (uint32_t i = 0; i < n / 16; ++i) {
        const uint64_t t = c.U64();
        entries.push_back({t, c.U64()});
      }
    } else {
      EXPECT_TRUE(r.opcode == 0x01 || r.opcode == 0x0F) << "opcode " << int{r.opcode};
    }
  }
  // Every message is in its channel's index, at its offset, with its log time; the index is
  // sorted by log time.
  size_t indexed = 0;
  for (const auto& [chunk, by_channel] : indexes) {
    for (const auto& [channel, entries] : by_channel) {
      for (size_t i = 0; i < entries.size(); ++i) {
        if (i > 0) {
          EXPECT_LE(entries[i - 1].first, entries[i].first);
        }
        const ReadMessage& m = f.messages.at(message_at[chunk].at(entries[i].second));
        EXPECT_EQ(m.channel, channel);
        EXPECT_EQ(m.log_time, entries[i].first);
        ++indexed;
      }
    }
  }
  EXPECT_EQ(indexed, f.messages.size());

  // The summary: groups by opcode, each named once by a Summary Offset.
  const std::vector<RawRecord> summary = Records(b, summary_start, summary_offset_start);
  std::map<uint8_t, std::pair<size_t, size_t>> groups;  // opcode -> (start, length)
  for (const RawRecord& r : summary) {
    auto [it, fresh] = groups.try_emplace(r.opcode, r.offset, 0);
    EXPECT_TRUE(fresh || it->second.first + it->second.second == r.offset) << "grouped";
    it->second.second = r.content + r.length - it->second.first;
  }
  std::map<uint8_t, std::pair<size_t, size_t>> offsets;
  for (const RawRecord& r : Records(b, summary_offset_start, footer)) {
    EXPECT_EQ(r.opcode, 0x0E);
    Cursor c(b, r.content, r.content + r.length);
    const uint8_t op = c.U8();
    const uint64_t start = c.U64();
    offsets[op] = {start, c.U64()};
  }
  EXPECT_EQ(offsets, groups);

  size_t chunk_index_count = 0;
  for (const RawRecord& r : summary) {
    Cursor c(b, r.content, r.content + r.length);
    if (r.opcode == 0x03) {
      const uint16_t id = c.U16();
      const std::string name = c.Str();
      EXPECT_EQ(c.Str(), "ros2msg");
      EXPECT_EQ(f.schemas.at(id), std::make_pair(name, c.Str()));
    } else if (r.opcode == 0x04) {
      const uint16_t id = c.U16();
      EXPECT_EQ(c.U16(), f.channels.at(id).schema_id);
      EXPECT_EQ(c.Str(), f.channels.at(id).topic);
      EXPECT_EQ(c.Str(), "cdr");
      EXPECT_EQ(c.StringMap(), f.channels.at(id).metadata);
    } else if (r.opcode == 0x0B) {
      EXPECT_EQ(c.U64(), f.messages.size());
      EXPECT_EQ(c.U16(), f.schemas.size());
      EXPECT_EQ(c.U32(), f.channels.size());
      EXPECT_EQ(c.U32(), 0u);
      EXPECT_EQ(c.U32(), 0u);
      EXPECT_EQ(c.U32(), static_cast<uint32_t>(f.chunks));
      uint64_t lo = UINT64_MAX, hi = 0;
      std::map<uint16_t, uint64_t> counts;
      for (const auto& [id, ch] : f.channels) counts[id] = 0;
      for (const ReadMessage& m : f.messages) {
        lo = std::min(lo, m.log_time);
        hi = std::max(hi, m.log_time);
        ++counts[m.channel];
      }
      if (f.messages.empty()) lo = hi = 0;
      EXPECT_EQ(c.U64(), lo);
      EXPECT_EQ(c.U64(), hi);
      EXPECT_EQ(c.U16U64Map(), counts);
    } else if (r.opcode == 0x08) {
      ++chunk_index_count;
      c.U64();
      c.U64();
      const uint64_t chunk_offset = c.U64();
      const uint64_t chunk_length = c.U64();
      EXPECT_TRUE(chunk_records.count(chunk_offset)) << "the offset of a chunk";
      EXPECT_EQ(b.at(chunk_offset), 0x06);
      const std::map<uint16_t, uint64_t> mi = c.U16U64Map();
      const uint64_t mi_length = c.U64();
      EXPECT_EQ(mi.size(), indexes[chunk_offset].size());
      uint64_t mi_end = chunk_offset + chunk_length;
      for (const auto& [channel, at] : mi) {
        EXPECT_EQ(b.at(at), 0x07);
        Cursor m(b, at + 9, b.size());
        EXPECT_EQ(m.U16(), channel);
        mi_end = std::max<uint64_t>(mi_end, at + 9 + Cursor(b, at + 1, at + 9).U64());
      }
      EXPECT_EQ(chunk_offset + chunk_length + mi_length, mi_end);
      EXPECT_EQ(c.Str(), f.compression);
      c.U64();
      EXPECT_EQ(c.U64(), chunk_records[chunk_offset].size());
    }
  }
  EXPECT_EQ(chunk_index_count, static_cast<size_t>(f.chunks));
  return f;
}

TEST(Crc32Test, MatchesTheStandardCheckValue) {
  const std::string check = "123456789";
  EXPECT_EQ(Crc32({reinterpret_cast<const uint8_t*>(check.data()), check.size()}), 0xCBF43926u);
  EXPECT_EQ(Crc32({}), 0u);
  // Continued over two parts, the CRC is that of the whole.
  const uint32_t head = Crc32({reinterpret_cast<const uint8_t*>(check.data()), 4});
  EXPECT_EQ(Crc32({reinterpret_cast<const uint8_t*>(check.data()) + 4, 5}, head), 0xCBF43926u);
}

TEST(McapWriterTest, AnEmptyFileHasTheSpecifiedLayout) {
  TempDir dir;
  const fs::path path = dir / "empty.mcap";
  McapWriter(path, {}).Close();
  const Bytes b = ReadAll(path);
  Bytes expected = kMagic;
  auto le = [&expected](uint64_t v, int n) {
    for (int i = 0; i < n; ++i) expected.push_back(static_cast<uint8_t>(v >> (8 * i)));
  };
  auto str = [&](const std::string& s) {
    le(s.size(), 4);
    expected.insert(expected.end(), s.begin(), s.end());
  };
  expected.push_back(0x01);  // Header
  le(4 + 4 + 4 + 5, 8);
  str("ros2");
  str("vorex");
  const uint32_t data_crc = Crc32(expected);
  expected.push_back(0x0F);  // DataEnd
  le(4, 8);
  le(data_crc, 4);
  const size_t summary_start = expected.size();
  expected.push_back(0x0B);  // Statistics, all zero, empty channel counts
  le(8 + 2 + 4 * 4 + 8 + 8 + 4, 8);
  expected.insert(expected.end(), 8 + 2 + 4 * 4 + 8 + 8 + 4, 0);
  const size_t summary_offset_start = expected.size();
  expected.push_back(0x0E);  // Summary Offset of the Statistics group
  le(17, 8);
  le(0x0B, 1);
  le(summary_start, 8);
  le(summary_offset_start - summary_start, 8);
  expected.push_back(0x02);  // Footer
  le(20, 8);
  le(summary_start, 8);
  le(summary_offset_start, 8);
  le(Crc32(Span(expected, summary_start, expected.size() - summary_start)), 4);
  expected.insert(expected.end(), kMagic.begin(), kMagic.end());
  EXPECT_EQ(b, expected);
}

TEST(McapWriterTest, AMessageRecordHasTheSpecifiedLayout) {
  TempDir dir;
  const fs::path path = dir / "one.mcap";
  {
    McapWriter w(path, {Compression::kNone, 1024, "vorex"});
    const uint16_t schema = w.AddSchema("pkg/msg/T", "int32 a\n");
    const uint16_t channel = w.AddChannel("/t", schema, {{"offered_qos_profiles", ""}});
    EXPECT_EQ(schema, 1);
    EXPECT_EQ(channel, 0);
    w.Write(channel, 0x0102030405060708u, 7, std::vector<uint8_t>{0xAA, 0xBB});
    w.Close();
  }
  const Bytes b = ReadAll(path);
  const Bytes message = {0x05, 22 + 2, 0, 0, 0, 0, 0, 0, 0,  // opcode, uint64 content length
                         0,    0,                            // channel id
                         0,    0,      0, 0,                 // sequence
                         8,    7,      6, 5, 4, 3, 2, 1,     // log time
                         7,    0,      0, 0, 0, 0, 0, 0,     // publish time
                         0xAA, 0xBB};                        // data
  const auto at = std::search(b.begin(), b.end(), message.begin(), message.end());
  ASSERT_NE(at, b.end());
  // The chunk's records are exactly this message: its uncompressed size and CRC say so.
  const Bytes crc_and_name = [&] {
    Bytes v;
    const uint32_t crc = Crc32(message);
    for (int i = 0; i < 4; ++i) v.push_back(static_cast<uint8_t>(crc >> (8 * i)));
    v.insert(v.end(), 4, 0);  // compression ""
    return v;
  }();
  EXPECT_NE(std::search(b.begin(), b.end(), crc_and_name.begin(), crc_and_name.end()), b.end());
  const ReadFile f = Read(path);
  ASSERT_EQ(f.messages.size(), 1u);
  EXPECT_EQ(f.channels.at(0).metadata.at("offered_qos_profiles"), "");
}

// Writes the same messages with "options" and reads them back.
void WritesAndReadsBack(const WriterOptions& options, int expected_min_chunks) {
  TempDir dir;
  const fs::path path = dir / "round.mcap";
  std::vector<ReadMessage> written;
  {
    McapWriter w(path, options);
    const uint16_t a = w.AddSchema("pkg/msg/A", "int32 a\n");
    const uint16_t b = w.AddSchema("pkg/msg/B", "float64 b\n");
    const uint16_t ca = w.AddChannel("/a", a);
    const uint16_t cb = w.AddChannel("/r1/b", b, {{"k", "v"}});
    const uint16_t cc = w.AddChannel("/r2/b", b);
    const uint16_t ids[] = {ca, cb, cc};
    uint32_t seq[3] = {0, 0, 0};
    for (int i = 0; i < 300; ++i) {
      const int c = i % 3;
      // Log times go back now and then: the index must still be sorted.
      const uint64_t t =
          1'000'000'000ull + static_cast<uint64_t>(i) * 1000 - (i % 7 == 0 ? 500 : 0);
      Bytes data(static_cast<size_t>(i % 50), static_cast<uint8_t>(i));
      w.Write(ids[c], t, t + 1, data);
      written.push_back({ids[c], seq[c]++, t, t + 1, data});
    }
    w.Close();
  }
  const ReadFile f = Read(path);
  EXPECT_EQ(f.profile, "ros2");
  EXPECT_GE(f.chunks, expected_min_chunks);
  ASSERT_EQ(f.schemas.size(), 2u);
  EXPECT_EQ(f.schemas.at(2), std::make_pair(std::string("pkg/msg/B"), std::string("float64 b\n")));
  ASSERT_EQ(f.channels.size(), 3u);
  EXPECT_EQ(f.channels.at(1).topic, "/r1/b");
  EXPECT_EQ(f.channels.at(1).encoding, "cdr");
  EXPECT_EQ(f.channels.at(1).metadata.at("k"), "v");
  EXPECT_EQ(f.channels.at(2).metadata.at("offered_qos_profiles"), kDefaultOfferedQos);
  ASSERT_EQ(f.messages.size(), written.size());
  for (size_t i = 0; i < written.size(); ++i) {
    EXPECT_EQ(f.messages[i].channel, written[i].channel);
    EXPECT_EQ(f.messages[i].sequence, written[i].sequence);
    EXPECT_EQ(f.messages[i].log_time, written[i].log_time);
    EXPECT_EQ(f.messages[i].publish_time, written[i].publish_time);
    EXPECT_EQ(f.messages[i].data, written[i].data);
  }
}

TEST(McapWriterTest, ZstdChunksReadBack) {
  WritesAndReadsBack({Compression::kZstd, 1024, "vorex"}, 5);
  WritesAndReadsBack({Compression::kZstd, 1 << 20, "vorex"}, 1);
}

TEST(McapWriterTest, Lz4ChunksReadBack) {
  WritesAndReadsBack({Compression::kLz4, 2048, "vorex"}, 3);
}

TEST(McapWriterTest, UncompressedChunksReadBack) {
  WritesAndReadsBack({Compression::kNone, 1, "vorex"}, 300);  // one message a chunk
}

TEST(McapWriterTest, AnUnknownChannelOrSchemaIsAnErrorNamingTheFile) {
  TempDir dir;
  const fs::path path = dir / "bad.mcap";
  McapWriter w(path);
  const uint16_t s = w.AddSchema("pkg/msg/A", "int32 a\n");
  try {
    w.AddChannel("/x", static_cast<uint16_t>(s + 1));
    FAIL() << "no error";
  } catch (const McapError& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("schema id 2"), std::string::npos) << e.what();
  }
  try {
    w.Write(0, 1, 1, {});
    FAIL() << "no error";
  } catch (const McapError& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("channel id 0"), std::string::npos) << e.what();
  }
  EXPECT_THROW(w.AddChannel("/x", 0), McapError);
  w.AddChannel("/x", s);
  w.Close();
  EXPECT_THROW(w.Write(0, 1, 1, {}), McapError);
  w.Close();  // a second Close does nothing
  EXPECT_EQ(Read(path).channels.size(), 1u);
}

TEST(McapWriterTest, AFileThatCannotBeCreatedIsAnErrorNamingIt) {
  try {
    McapWriter w("/nonexistent-dir/x.mcap");
    FAIL() << "no error";
  } catch (const McapError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-dir/x.mcap"), std::string::npos);
  }
}

TEST(McapWriterTest, AFullDeviceIsAnErrorNamingTheFile) {
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  McapWriter w("/dev/full", {Compression::kNone, 1, "vorex"});
  const uint16_t s = w.AddSchema("pkg/msg/A", "int32 a\n");
  const uint16_t c = w.AddChannel("/x", s);
  try {
    for (int i = 0; i < 10000; ++i) w.Write(c, 1, 1, Bytes(4096, 1));
    w.Close();
    FAIL() << "no error";
  } catch (const McapError& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/full"), std::string::npos) << e.what();
  }
  // After a failed write the file takes nothing more.
  EXPECT_THROW(w.Write(c, 1, 1, Bytes(1, 1)), McapError);
}

}  // namespace
}  // namespace vorex::mcap
