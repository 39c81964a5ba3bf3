#pragma once
// An MCAP file writer for the `ros2` profile (`cdr` messages, `ros2msg` schemas), written from
// the MCAP format specification (major version 0). What it writes:
//
//   <magic> Header("ros2", library)
//   Schema and Channel records, in the data section, each as it is added
//   Chunk (zstd, lz4 or uncompressed) followed by one Message Index per channel in it, repeated
//   DataEnd(data section CRC: every byte from the file's start up to the DataEnd record)
//   summary: every Schema, every Channel, Statistics, one Chunk Index per chunk
//   summary offsets: one per group of the summary
//   Footer(summary start, summary offset start, summary CRC) <magic>
//
// Every chunk carries the CRC32 of its uncompressed records. A chunk is closed once its
// uncompressed records reach "chunk_size" bytes, and at Close. Messages may be written in any
// log-time order; each Message Index lists its chunk's messages of one channel sorted by log
// time (stable for equal times).
//
// Errors are exceptions of type McapError whose message names the file and what was wrong: a
// file that cannot be created or written, an unknown schema or channel id, a call after Close
// or after a failed write.

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace vorex::mcap {

class McapError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The well-known chunk compressions of the MCAP registry.
enum class Compression { kNone, kZstd, kLz4 };

struct WriterOptions {
  Compression compression = Compression::kZstd;
  uint64_t chunk_size = 1024 * 1024;  // [bytes] of uncompressed records before a chunk closes
  std::string library = "vorex";      // the Header's free-form writer name
};

// The ros2 profile requires each channel's metadata to hold "offered_qos_profiles" (YAML); a
// channel added without it gets this one: reliable, volatile, keep_last, depth 10, the default
// profile of a ROS 2 publisher.
extern const char* const kDefaultOfferedQos;

// CRC-32 (ISO-HDLC: reflected polynomial 0xEDB88320, initial and final XOR 0xFFFFFFFF, the
// zlib crc32), continued from "crc" (the CRC of the bytes before "data"; 0 for none).
uint32_t Crc32(std::span<const uint8_t> data, uint32_t crc = 0);

class McapWriter {
 public:
  // Creates (or truncates) "path" and writes the magic and the Header.
  explicit McapWriter(const std::filesystem::path& path, WriterOptions options = {});
  // Closes the file if Close was not called; errors are swallowed there (call Close to see them).
  ~McapWriter();
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  // Adds a schema of encoding "ros2msg": "name" as "pkg/msg/Type", "ros2msg" the concatenated
  // .msg definitions. Returns its id (1, 2, ...).
  uint16_t AddSchema(std::string_view name, std::string_view ros2msg);
  // Adds a channel of message encoding "cdr" on "topic" whose messages follow schema
  // "schema_id" (an id AddSchema returned). Returns its id (0, 1, ...).
  uint16_t AddChannel(std::string_view topic, uint16_t schema_id,
                      std::map<std::string, std::string> metadata = {});
  // Writes one message of channel "channel_id": "log_time_ns" and "publish_time_ns" [ns since
  // the epoch the caller uses], "data" its CDR bytes (encapsulation header included). The
  // message's sequence number is its index among its channel's messages.
  void Write(uint16_t channel_id, uint64_t log_time_ns, uint64_t publish_time_ns,
             std::span<const uint8_t> data);
  // Writes the last chunk, the DataEnd, the summary, the summary offsets and the Footer, then
  // closes the file. A second call does nothing.
  void Close();

  const std::filesystem::path& path() const { return path_; }

 private:
  struct Schema {
    uint16_t id;
    std::string name;
    std::string data;
  };
  struct Channel {
    uint16_t id;
    uint16_t schema_id;
    std::string topic;
    std::map<std::string, std::string> metadata;
    uint32_t next_sequence = 0;
    uint64_t message_count = 0;
  };
  struct IndexEntry {
    uint64_t log_time;
    uint64_t offset;  // in the chunk's uncompressed records
  };
  struct ChunkIndex {
    uint64_t start_time;
    uint64_t end_time;
    uint64_t offset;
    uint64_t length;
    std::map<uint16_t, uint64_t> message_index_offsets;
    uint64_t message_index_length;
    uint64_t compressed_size;
    uint64_t uncompressed_size;
  };

  // Appends "bytes" to the file (and to the running CRCs).
  void Emit(std::span<const uint8_t> bytes);
  void FlushChunk();
  [[noreturn]] void Fail(const std::string& what) const;

  std::filesystem::path path_;
  WriterOptions options_;
  std::ofstream out_;
  bool closed_ = false;
  uint64_t offset_ = 0;       // bytes written so far
  uint32_t data_crc_ = 0;     // CRC of every byte written before the DataEnd
  bool in_summary_ = false;   // bytes now go to the summary CRC
  uint32_t summary_crc_ = 0;  // CRC of the bytes from the summary's start
  std::vector<Schema> schemas_;
  std::vector<Channel> channels_;
  std::vector<ChunkIndex> chunk_indexes_;
  uint64_t message_count_ = 0;
  uint64_t start_time_ = 0;
  uint64_t end_time_ = 0;
  // The open chunk.
  std::vector<uint8_t> chunk_records_;
  std::map<uint16_t, std::vector<IndexEntry>> chunk_index_entries_;
  uint64_t chunk_start_time_ = 0;
  uint64_t chunk_end_time_ = 0;
  bool chunk_has_messages_ = false;
};

}  // namespace vorex::mcap
