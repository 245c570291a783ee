#pragma once
// MCAP, major version 0 (the format's specification, mcap.dev/spec; how spir
// lays out a session in it: docs/log-format.md): a file of timestamped
// messages on channels, each channel with a schema, in chunks that may be
// compressed (lz4 frames or zstd), with a summary at the end that lets a
// reader find every chunk, channel and attachment without scanning.
//
// Writer: records are appended as they come. Schema and channel records go
// straight into the data section; messages are gathered into a chunk of
// about `chunk_bytes` (a channel given its own chunks into one of its own)
// and written with one message index per channel after it. close() writes the Data End record (with
// the CRC32 of everything before it), the summary (schemas, channels, statistics, chunk, attachment
// and metadata indexes, one group per opcode), the summary offsets and the
// footer with the summary's CRC32. The file is written under a temporary
// name beside the target and renamed by close(), so the target holds a whole
// file or nothing; a writer destroyed without close() removes its temporary.
//
// Reader: reads data from elsewhere, so every length is checked against the
// file and against ReaderLimits before anything is allocated, every CRC that
// the file gives is checked, and every problem is an McapError naming the
// file and the byte offset of the record at fault. A file with a summary is
// opened from its end (footer, summary, CRC); one without is scanned once.
//
// Timestamps are nanoseconds since the epoch the profile names (the ROS 2
// profile: the Unix epoch). Neither class is thread-safe: one thread uses
// one Writer or Reader (a Reader keeps the chunk it read last).

#include <spir/util/input_error.h>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace spir::mcap {

/// The eight bytes that open and close every MCAP file.
inline constexpr std::string_view kMagic{"\x89MCAP0\r\n", 8};

using Timestamp = std::uint64_t;  ///< ns since the profile's epoch
using KeyValues = std::map<std::string, std::string>;

enum class Compression { kNone, kLz4, kZstd };
/// The chunk `compression` string: "", "lz4" or "zstd".
std::string_view compressionName(Compression compression);
/// The inverse of compressionName ("none" is taken for ""); throws
/// std::invalid_argument naming the three choices for anything else.
Compression compressionNamed(std::string_view name);

struct Schema {
  std::uint16_t id = 0;  ///< never 0
  std::string name;      ///< e.g. "nav_msgs/msg/Odometry"
  std::string encoding;  ///< e.g. "ros2msg", "jsonschema"
  std::string data;      ///< the definition, in `encoding`
};

struct Channel {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;  ///< 0: no schema
  std::string topic;
  std::string message_encoding;  ///< e.g. "cdr", "json"
  KeyValues metadata;
};

/// One message as read: `data` points into the reader's buffer and is valid
/// only during the callback that receives it.
struct MessageView {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  Timestamp log_time = 0;
  Timestamp publish_time = 0;
  std::string_view data;
};

struct Attachment {
  Timestamp log_time = 0;
  Timestamp create_time = 0;
  std::string name;
  std::string media_type;
  std::string data;
};

struct Metadata {
  std::string name;
  KeyValues values;
};

struct Statistics {
  std::uint64_t message_count = 0;
  std::uint16_t schema_count = 0;
  std::uint32_t channel_count = 0;
  std::uint32_t attachment_count = 0;
  std::uint32_t metadata_count = 0;
  std::uint32_t chunk_count = 0;
  Timestamp message_start_time = 0;  ///< 0 when there are no messages
  Timestamp message_end_time = 0;
  std::map<std::uint16_t, std::uint64_t> channel_message_counts;
};

/// Where a chunk is (all offsets from the start of the file). For a file
/// opened by scanning (no summary), the reader fills in the times, offsets,
/// length and uncompressed size only.
struct ChunkIndex {
  Timestamp message_start_time = 0;
  Timestamp message_end_time = 0;
  std::uint64_t chunk_start_offset = 0;
  std::uint64_t chunk_length = 0;  ///< the whole record, opcode and length included
  std::map<std::uint16_t, std::uint64_t> message_index_offsets;
  std::uint64_t message_index_length = 0;
  std::string compression;
  std::uint64_t compressed_size = 0;
  std::uint64_t uncompressed_size = 0;
};

struct AttachmentIndex {
  std::uint64_t offset = 0;
  std::uint64_t length = 0;
  Timestamp log_time = 0;
  Timestamp create_time = 0;
  std::uint64_t data_size = 0;
  std::string name;
  std::string media_type;
};

/// A file that cannot be read: "FILE: offset 1234 (chunk): uncompressed CRC
/// mismatch". offset() is the byte offset of the record at fault.
class McapError : public InputError {
 public:
  McapError(const std::string& source, std::uint64_t offset, std::string_view record,
            const std::string& problem);
  std::uint64_t offset() const { return offset_; }

 private:
  std::uint64_t offset_;
};

struct WriterOptions {
  std::string profile;  ///< "ros2" for the ROS 2 profile; "" for none
  std::string library = "spir";
  Compression compression = Compression::kZstd;
  /// A chunk is closed once its uncompressed records reach this size.
  std::size_t chunk_bytes = std::size_t{4} << 20;
  int zstd_level = 1;  ///< zstd's fastest: JPEGs do not compress, CDR headers do
};

class Writer {
 public:
  /// Opens a temporary file beside `path` and writes the magic and header.
  /// Throws std::runtime_error naming the path when it cannot.
  explicit Writer(std::filesystem::path path, WriterOptions options = {});
  ~Writer();
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// Adds a schema and returns its id (1, 2, ...). An identical schema added
  /// again returns the first one's id.
  std::uint16_t addSchema(std::string name, std::string encoding, std::string data);
  /// Adds a channel and returns its id (0, 1, ...). `schema_id` must be 0 or
  /// an id addSchema returned (std::invalid_argument otherwise).
  std::uint16_t addChannel(std::uint16_t schema_id, std::string topic, std::string message_encoding,
                           KeyValues metadata = {});
  /// Appends one message to the open chunk. `channel_id` must be an id
  /// addChannel returned (std::invalid_argument otherwise).
  void write(std::uint16_t channel_id, Timestamp log_time, Timestamp publish_time,
             std::string_view data, std::uint32_t sequence = 0);
  /// Puts the messages of `channel_id` in chunks of their own (e.g. images,
  /// so that a reader can index them from their message indexes while it
  /// reads the small channels' chunks whole). std::invalid_argument for an
  /// id addChannel did not return.
  void giveOwnChunks(std::uint16_t channel_id);
  /// Writes an attachment record (outside any chunk) with its CRC32.
  void attach(const Attachment& attachment);
  /// Writes a metadata record (outside any chunk).
  void addMetadata(const Metadata& metadata);
  /// Closes the open chunk, writes the summary and footer and renames the
  /// file into place. Throws std::runtime_error when a write fails (the
  /// temporary is removed then). Calls after close() throw std::logic_error.
  void close();

  /// Bytes written to the file so far, the open chunk not included.
  std::uint64_t bytesWritten() const;
  const std::filesystem::path& path() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// What a Reader accepts before it refuses a file: each bound keeps a hostile
/// file from making it allocate or decompress without limit.
struct ReaderLimits {
  std::uint64_t max_record_bytes = std::uint64_t{1} << 30;     ///< a record's content, read whole
  std::uint64_t max_chunk_bytes = std::uint64_t{1} << 30;      ///< a chunk's uncompressed records
  std::uint64_t max_summary_bytes = std::uint64_t{256} << 20;  ///< summary and offsets
};

class Reader {
 public:
  /// Opens `path` and reads its header, and its summary when the footer
  /// points at one (checking the summary CRC); without a summary, scans the
  /// data section once for schemas, channels, chunks, attachments and
  /// metadata. Throws InputError when the file cannot be opened and
  /// McapError for anything malformed.
  explicit Reader(const std::filesystem::path& path, ReaderLimits limits = {});
  ~Reader();
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  const std::filesystem::path& path() const;
  std::uint64_t fileSize() const;
  const std::string& profile() const;
  const std::string& library() const;
  /// True when the file's summary gave the chunk indexes (no scan was made).
  bool indexed() const;

  const std::map<std::uint16_t, Schema>& schemas() const;
  const std::map<std::uint16_t, Channel>& channels() const;
  /// The file's Statistics record; for a file without one, counted by the scan.
  const Statistics& statistics() const;
  const std::vector<ChunkIndex>& chunks() const;
  const std::vector<AttachmentIndex>& attachments() const;
  /// Every metadata record, read when the file was opened.
  const std::vector<Metadata>& metadata() const;

  /// Where one message is: its chunk (an index into chunks()) and the offset
  /// of its record inside the chunk's uncompressed records; or, for a message
  /// outside any chunk, chunk == npos and offset from the start of the file.
  struct Location {
    static constexpr std::size_t npos = static_cast<std::size_t>(-1);
    std::size_t chunk = npos;
    std::uint64_t offset = 0;
  };
  using MessageCallback = std::function<void(const MessageView&, const Location&)>;

  /// Calls `callback` for every message in file order (the order in which
  /// the writer wrote them), one chunk in memory at a time, each chunk's CRC
  /// checked. `wanted`, when given, selects channels: chunks whose message
  /// indexes name none of them are not read at all.
  void forEachMessage(const MessageCallback& callback,
                      const std::function<bool(std::uint16_t channel_id)>& wanted = {}) const;
  /// The messages of one channel as its message indexes list them, without
  /// reading a chunk: each one's log time and location, in the order the
  /// writer wrote them. Empty when the file has no message indexes for it
  /// (a scanned file; then forEachMessage finds them).
  struct IndexedMessage {
    Timestamp log_time = 0;
    Location location;
  };
  std::vector<IndexedMessage> messageIndex(std::uint16_t channel_id) const;
  /// The one message at `where` (as forEachMessage reported it); its bytes.
  /// Decompresses the chunk again, unless it is the one read last (kept).
  std::string messageData(const Location& where) const;

  /// An attachment's record, read and CRC-checked.
  Attachment readAttachment(const AttachmentIndex& index) const;
  /// Reads the whole data section and checks the Data End record's CRC32
  /// (when the writer gave one). Throws McapError on a mismatch.
  void verifyDataCrc() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The CRC-32 that MCAP uses (ISO-HDLC, zlib's crc32), continued from `crc`.
std::uint32_t crc32(std::string_view bytes, std::uint32_t crc = 0);

}  // namespace spir::mcap
