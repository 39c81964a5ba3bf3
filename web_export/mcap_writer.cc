#include "web_export/mcap_writer.h"

#include <lz4frame.h>
#include <zstd.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <limits>
#include <utility>

namespace vorex::mcap {

const char* const kDefaultOfferedQos =
    "- history: keep_last\n"
    "  depth: 10\n"
    "  reliability: reliable\n"
    "  durability: volatile\n"
    "  deadline:\n"
    "    sec: 0\n"
    "    nsec: 0\n"
    "  lifespan:\n"
    "    sec: 0\n"
    "    nsec: 0\n"
    "  liveliness: automatic\n"
    "  liveliness_lease_duration:\n"
    "    sec: 0\n"
    "    nsec: 0\n"
    "  avoid_ros_namespace_conventions: false\n";

namespace {

constexpr std::array<uint8_t, 8> kMagic = {0x89, 'M', 'C', 'A', 'P', 0x30, '\r', '\n'};

// Record opcodes (the specification's "op=").
enum Opcode : uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kStatistics = 0x0B,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

constexpr std::array<uint32_t, 256> MakeCrcTable() {
  std::array<uint32_t, 256> table{};
  for (uint32_t i = 0; i < 256; ++i) {
    uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1) != 0 ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    table[i] = c;
  }
  return table;
}
constexpr std::array<uint32_t, 256> kCrcTable = MakeCrcTable();

// Little-endian serialization of the specification's field types.
class Bytes {
 public:
  void U8(uint8_t v) { Le(v, 1); }
  void U16(uint16_t v) { Le(v, 2); }
  void U32(uint32_t v) { Le(v, 4); }
  void U64(uint64_t v) { Le(v, 8); }
  void Raw(std::span<const uint8_t> data) { Append(data.data(), data.size()); }
  void Raw(std::string_view s) { Append(s.data(), s.size()); }
  // String, and uint32 length-prefixed Bytes: the same layout.
  void Str(std::string_view s) {
    U32(static_cast<uint32_t>(s.size()));
    Raw(s);
  }
  void StringMap(const std::map<std::string, std::string>& m) {
    Bytes entries;
    for (const auto& [k, v] : m) {
      entries.Str(k);
      entries.Str(v);
    }
    U32(static_cast<uint32_t>(entries.size()));
    Raw(entries.view());
  }
  void U16U64Map(const std::map<uint16_t, uint64_t>& m) {
    U32(static_cast<uint32_t>(m.size() * 10));
    for (const auto& [k, v] : m) {
      U16(k);
      U64(v);
    }
  }
  size_t size() const { return b_.size(); }
  std::span<const uint8_t> view() const { return b_; }
  std::vector<uint8_t>& data() { return b_; }

 private:
  void Le(uint64_t v, int n) {
    uint8_t le[8];
    for (int i = 0; i < n; ++i) le[i] = static_cast<uint8_t>(v >> (8 * i));
    Append(le, static_cast<size_t>(n));
  }
  // Not inlined: inlined into callers that append short constants, GCC 12's -Wstringop-overflow
  // misreads the vector's growth as an overflow (a false positive that fails -Werror builds).
  [[gnu::noinline]] void Append(const void* p, size_t n) {
    if (n == 0) return;
    const size_t old = b_.size();
    b_.resize(old + n);
    std::memcpy(b_.data() + old, p, n);
  }
  std::vector<uint8_t> b_;
};

// <opcode><uint64 content length><content>
std::vector<uint8_t> Record(uint8_t opcode, const Bytes& content) {
  Bytes r;
  r.U8(opcode);
  r.U64(content.size());
  r.Raw(content.view());
  return std::move(r.data());
}

std::string_view CompressionName(Compression c) {
  switch (c) {
    case Compression::kZstd:
      return "zstd";
    case Compression::kLz4:
      return "lz4";
    case Compression::kNone:
      break;
  }
  return "";
}

}  // namespace

uint32_t Crc32(std::span<const uint8_t> data, uint32_t crc) {
  uint32_t c = crc ^ 0xFFFFFFFFu;
  for (uint8_t byte : data) c = kCrcTable[(c ^ byte) & 0xFFu] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

McapWriter::McapWriter(const std::filesystem::path& path, WriterOptions options)
    : path_(path), options_(std::move(options)) {
  out_.open(path_, std::ios::binary | std::ios::trunc);
  if (!out_) Fail("cannot create the file");
  Emit(kMagic);
  Bytes header;
  header.Str("ros2");
  header.Str(options_.library);
  Emit(Record(kHeader, header));
}

McapWriter::~McapWriter() {
  try {
    Close();
  } catch (const McapError&) {
    // Reported only to a caller of Close.
  }
}

void McapWriter::Fail(const std::string& what) const {
  throw McapError(path_.string() + ": " + what);
}

void McapWriter::Emit(std::span<const uint8_t> bytes) {
  out_.write(reinterpret_cast<const char*>(bytes.data()),
             static_cast<std::streamsize>(bytes.size()));
  if (!out_) {
    closed_ = true;  // nothing more can be written
    Fail("cannot write at byte " + std::to_string(offset_));
  }
  offset_ += bytes.size();
  if (in_summary_) {
    summary_crc_ = Crc32(bytes, summary_crc_);
  } else {
    data_crc_ = Crc32(bytes, data_crc_);
  }
}

uint16_t McapWriter::AddSchema(std::string_view name, std::string_view ros2msg) {
  if (closed_) Fail("AddSchema: the file is closed (by Close or a failed write)");
  if (schemas_.size() >= std::numeric_limits<uint16_t>::max()) Fail("too many schemas");
  const auto id = static_cast<uint16_t>(schemas_.size() + 1);
  schemas_.push_back({id, std::string(name), std::string(ros2msg)});
  Bytes r;
  r.U16(id);
  r.Str(name);
  r.Str("ros2msg");
  r.Str(ros2msg);
  Emit(Record(kSchema, r));
  return id;
}

uint16_t McapWriter::AddChannel(std::string_view topic, uint16_t schema_id,
                                std::map<std::string, std::string> metadata) {
  if (closed_) Fail("AddChannel: the file is closed (by Close or a failed write)");
  if (schema_id == 0 || schema_id > schemas_.size()) {
    Fail("channel \"" + std::string(topic) + "\": schema id " + std::to_string(schema_id) +
         " was not added");
  }
  if (channels_.size() >= std::numeric_limits<uint16_t>::max()) Fail("too many channels");
  metadata.try_emplace("offered_qos_profiles", kDefaultOfferedQos);
  const auto id = static_cast<uint16_t>(channels_.size());
  Bytes r;
  r.U16(id);
  r.U16(schema_id);
  r.Str(topic);
  r.Str("cdr");
  r.StringMap(metadata);
  channels_.push_back({id, schema_id, std::string(topic), std::move(metadata)});
  Emit(Record(kChannel, r));
  return id;
}

void McapWriter::Write(uint16_t channel_id, uint64_t log_time_ns, uint64_t publish_time_ns,
                       std::span<const uint8_t> data) {
  if (closed_) Fail("Write: the file is closed (by Close or a failed write)");
  if (channel_id >= channels_.size()) {
    Fail("message: channel id " + std::to_string(channel_id) + " was not added");
  }
  Channel& channel = channels_[channel_id];
  Bytes r;
  r.U16(channel_id);
  r.U32(channel.next_sequence++);
  r.U64(log_time_ns);
  r.U64(publish_time_ns);
  r.Raw(data);
  const std::vector<uint8_t> record = Record(kMessage, r);
  chunk_index_entries_[channel_id].push_back({log_time_ns, chunk_records_.size()});
  chunk_records_.insert(chunk_records_.end(), record.begin(), record.end());

  if (!chunk_has_messages_) {
    chunk_start_time_ = chunk_end_time_ = log_time_ns;
    chunk_has_messages_ = true;
  }
  chunk_start_time_ = std::min(chunk_start_time_, log_time_ns);
  chunk_end_time_ = std::max(chunk_end_time_, log_time_ns);
  if (message_count_ == 0) start_time_ = end_time_ = log_time_ns;
  start_time_ = std::min(start_time_, log_time_ns);
  end_time_ = std::max(end_time_, log_time_ns);
  ++message_count_;
  ++channel.message_count;

  if (chunk_records_.size() >= options_.chunk_size) FlushChunk();
}

void McapWriter::FlushChunk() {
  if (chunk_records_.empty()) return;
  std::vector<uint8_t> compressed;
  std::span<const uint8_t> stored = chunk_records_;
  switch (options_.compression) {
    case Compression::kZstd: {
      compressed.resize(ZSTD_compressBound(chunk_records_.size()));
      const size_t n = ZSTD_compress(compressed.data(), compressed.size(), chunk_records_.data(),
                                     chunk_records_.size(), ZSTD_CLEVEL_DEFAULT);
      if (ZSTD_isError(n) != 0) Fail(std::string("zstd: ") + ZSTD_getErrorName(n));
      compressed.resize(n);
      stored = compressed;
      break;
    }
    case Compression::kLz4: {
      LZ4F_preferences_t prefs{};
      prefs.frameInfo.contentSize = chunk_records_.size();
      compressed.resize(LZ4F_compressFrameBound(chunk_records_.size(), &prefs));
      const size_t n = LZ4F_compressFrame(compressed.data(), compressed.size(),
                                          chunk_records_.data(), chunk_records_.size(), &prefs);
      if (LZ4F_isError(n) != 0) Fail(std::string("lz4: ") + LZ4F_getErrorName(n));
      compressed.resize(n);
      stored = compressed;
      break;
    }
    case Compression::kNone:
      break;
  }

  Bytes chunk;
  chunk.U64(chunk_has_messages_ ? chunk_start_time_ : 0);
  chunk.U64(chunk_has_messages_ ? chunk_end_time_ : 0);
  chunk.U64(chunk_records_.size());
  chunk.U32(Crc32(chunk_records_));
  chunk.Str(CompressionName(options_.compression));
  chunk.U64(stored.size());
  chunk.Raw(stored);
  const std::vector<uint8_t> chunk_record = Record(kChunk, chunk);

  ChunkIndex index{};
  index.start_time = chunk_has_messages_ ? chunk_start_time_ : 0;
  index.end_time = chunk_has_messages_ ? chunk_end_time_ : 0;
  index.offset = offset_;
  index.length = chunk_record.size();
  index.compressed_size = stored.size();
  index.uncompressed_size = chunk_records_.size();
  Emit(chunk_record);

  const uint64_t message_index_start = offset_;
  for (auto& [channel_id, entries] : chunk_index_entries_) {
    std::stable_sort(entries.begin(), entries.end(), [](const IndexEntry& a, const IndexEntry& b) {
      return a.log_time < b.log_time;
    });
    Bytes r;
    r.U16(channel_id);
    r.U32(static_cast<uint32_t>(entries.size() * 16));
    for (const IndexEntry& e : entries) {
      r.U64(e.log_time);
      r.U64(e.offset);
    }
    index.message_index_offsets[channel_id] = offset_;
    Emit(Record(kMessageIndex, r));
  }
  index.message_index_length = offset_ - message_index_start;
  chunk_indexes_.push_back(std::move(index));

  chunk_records_.clear();
  chunk_index_entries_.clear();
  chunk_has_messages_ = false;
}

void McapWriter::Close() {
  if (closed_) return;
  closed_ = true;  // from here on, a failure leaves the file as it is
  FlushChunk();

  Bytes data_end;
  data_end.U32(data_crc_);
  in_summary_ = true;  // the DataEnd record is in neither CRC
  const std::vector<uint8_t> data_end_record = Record(kDataEnd, data_end);
  out_.write(reinterpret_cast<const char*>(data_end_record.data()),
             static_cast<std::streamsize>(data_end_record.size()));
  if (!out_) Fail("cannot write at byte " + std::to_string(offset_));
  offset_ += data_end_record.size();

  struct Group {
    uint8_t opcode;
    uint64_t start;
    uint64_t length;
  };
  std::vector<Group> groups;
  const uint64_t summary_start = offset_;
  auto begin_group = [&](uint8_t opcode) { groups.push_back({opcode, offset_, 0}); };
  auto end_group = [&] { groups.back().length = offset_ - groups.back().start; };

  if (!schemas_.empty()) {
    begin_group(kSchema);
    for (const Schema& s : schemas_) {
      Bytes r;
      r.U16(s.id);
      r.Str(s.name);
      r.Str("ros2msg");
      r.Str(s.data);
      Emit(Record(kSchema, r));
    }
    end_group();
  }
  if (!channels_.empty()) {
    begin_group(kChannel);
    for (const Channel& c : channels_) {
      Bytes r;
      r.U16(c.id);
      r.U16(c.schema_id);
      r.Str(c.topic);
      r.Str("cdr");
      r.StringMap(c.metadata);
      Emit(Record(kChannel, r));
    }
    end_group();
  }
  {
    begin_group(kStatistics);
    Bytes r;
    r.U64(message_count_);
    r.U16(static_cast<uint16_t>(schemas_.size()));
    r.U32(static_cast<uint32_t>(channels_.size()));
    r.U32(0);  // attachments
    r.U32(0);  // metadata records
    r.U32(static_cast<uint32_t>(chunk_indexes_.size()));
    r.U64(message_count_ > 0 ? start_time_ : 0);
    r.U64(message_count_ > 0 ? end_time_ : 0);
    std::map<uint16_t, uint64_t> counts;
    for (const Channel& c : channels_) counts[c.id] = c.message_count;
    r.U16U64Map(counts);
    Emit(Record(kStatistics, r));
    end_group();
  }
  if (!chunk_indexes_.empty()) {
    begin_group(kChunkIndex);
    for (const ChunkIndex& ci : chunk_indexes_) {
      Bytes r;
      r.U64(ci.start_time);
      r.U64(ci.end_time);
      r.U64(ci.offset);
      r.U64(ci.length);
      r.U16U64Map(ci.message_index_offsets);
      r.U64(ci.message_index_length);
      r.Str(CompressionName(options_.compression));
      r.U64(ci.compressed_size);
      r.U64(ci.uncompressed_size);
      Emit(Record(kChunkIndex, r));
    }
    end_group();
  }

  const uint64_t summary_offset_start = offset_;
  for (const Group& g : groups) {
    Bytes r;
    r.U8(g.opcode);
    r.U64(g.start);
    r.U64(g.length);
    Emit(Record(kSummaryOffset, r));
  }

  // The summary CRC covers the Footer up to and including summary_offset_start.
  Bytes footer_head;
  footer_head.U8(kFooter);
  footer_head.U64(8 + 8 + 4);
  footer_head.U64(summary_start);
  footer_head.U64(summary_offset_start);
  Emit(footer_head.view());
  Bytes footer_tail;
  footer_tail.U32(summary_crc_);
  footer_tail.Raw(kMagic);
  Emit(footer_tail.view());

  out_.close();
  if (!out_) Fail("cannot finish writing the file");
}

}  // namespace vorex::mcap
