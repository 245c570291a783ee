// mcap::Reader: the summary when the footer points at one, else one scan.
// Every length is checked against the file and the limits before anything
// is allocated, and every error names the offset of the record at fault.
#include "mcap_internal.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

namespace spir::mcap {

using detail::Cursor;

namespace {
struct RecordHead {
  std::uint8_t opcode = 0;
  std::uint64_t length = 0;
};

// The file-order list of what holds messages: chunks, and messages outside one.
struct DataItem {
  bool is_chunk = true;
  std::size_t chunk = 0;
  std::uint64_t offset = 0;  // a loose message record's offset
};
}  // namespace

struct Reader::Impl {
  std::filesystem::path path;
  std::string source;
  int fd = -1;
  std::uint64_t size = 0;
  ReaderLimits limits;
  std::string profile, library;
  bool indexed = false;
  std::map<std::uint16_t, Schema> schemas;
  std::map<std::uint16_t, Channel> channels;
  Statistics statistics;
  std::vector<ChunkIndex> chunks;
  std::vector<AttachmentIndex> attachments;
  std::vector<Metadata> metadata;
  std::uint64_t data_start = 0;       // the first record after the header
  std::uint64_t data_limit = 0;       // where the data section must end
  std::uint64_t data_end_offset = 0;  // the Data End record; 0 when not found
  std::vector<DataItem> items;
  mutable std::size_t cached_chunk = Location::npos;
  mutable std::shared_ptr<const std::string> cached_records;

  [[noreturn]] void fail(std::uint64_t offset, std::uint8_t opcode,
                         const std::string& problem) const {
    throw McapError(source, offset, detail::opcodeName(opcode), problem);
  }
  [[noreturn]] void failAt(std::uint64_t offset, std::string_view what,
                           const std::string& problem) const {
    throw McapError(source, offset, what, problem);
  }
  std::string readAt(std::uint64_t offset, std::uint64_t n, std::string_view what) const;
  RecordHead headAt(std::uint64_t offset, std::uint64_t end) const;
  std::string contentAt(std::uint64_t offset, const RecordHead& head) const;
  void readHeader();
  void open();
  void readSummary(std::uint64_t summary_start, std::uint64_t footer_offset, std::uint32_t crc);
  void summaryRecord(std::uint8_t opcode, std::string_view content, std::uint64_t offset);
  void scan();
  void scanRecord(std::uint8_t opcode, std::string_view content, std::uint64_t at, bool top_level);
  void scanChunk(std::uint64_t at, const RecordHead& head);
  void scanAttachment(std::uint64_t at, const RecordHead& head);
  void addSchema(Cursor& in, std::uint64_t offset);
  void addChannel(Cursor& in, std::uint64_t offset);
  std::shared_ptr<const std::string> chunkRecords(std::size_t chunk) const;
  template <class F>
  void eachRecord(std::string_view records, std::uint64_t chunk_offset, F&& f) const;
  MessageView message(std::string_view content, std::uint64_t offset, std::uint8_t opcode) const;
};

std::string Reader::Impl::readAt(std::uint64_t offset, std::uint64_t n,
                                 std::string_view what) const {
  if (offset > size || n > size - offset) {
    failAt(offset, what,
           "needs " + std::to_string(n) + " bytes but the file ends after " +
               std::to_string(size - std::min(offset, size)));
  }
  std::string bytes(n, '\0');
  std::uint64_t done = 0;
  while (done < n) {
    const ssize_t got =
        ::pread(fd, bytes.data() + done, n - done, static_cast<off_t>(offset + done));
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) failAt(offset, what, std::string("cannot read: ") + std::strerror(errno));
    done += static_cast<std::uint64_t>(got);
  }
  return bytes;
}

RecordHead Reader::Impl::headAt(std::uint64_t offset, std::uint64_t end) const {
  if (offset > end || end - offset < detail::kRecordPrefix) {
    failAt(offset, "record",
           "a record starts " + std::to_string(end - std::min(offset, end)) +
               " bytes before the end of its section: the file is truncated");
  }
  const std::string raw = readAt(offset, detail::kRecordPrefix, "record");
  Cursor in(raw, source, offset, static_cast<std::uint8_t>(raw[0]));
  RecordHead head;
  head.opcode = in.u8();
  head.length = in.u64();
  if (head.opcode == 0) fail(offset, 0, "opcode 0, which is not a record");
  if (head.length > end - offset - detail::kRecordPrefix) {
    fail(offset, head.opcode,
         "its length " + std::to_string(head.length) + " runs past the end (" +
             std::to_string(end - offset - detail::kRecordPrefix) +
             " bytes left): the file is truncated or corrupt");
  }
  return head;
}

std::string Reader::Impl::contentAt(std::uint64_t offset, const RecordHead& head) const {
  if (head.length > limits.max_record_bytes) {
    fail(offset, head.opcode,
         "its length " + std::to_string(head.length) + " is over the " +
             std::to_string(limits.max_record_bytes) + "-byte limit");
  }
  return readAt(offset + detail::kRecordPrefix, head.length, detail::opcodeName(head.opcode));
}

void Reader::Impl::readHeader() {
  const std::uint64_t minimum = kMagic.size() * 2 + detail::kRecordPrefix + detail::kFooterRecord;
  if (size < kMagic.size() || readAt(0, kMagic.size(), "magic") != kMagic) {
    failAt(0, "magic", "not an MCAP file (no magic)");
  }
  if (size < minimum) {
    failAt(0, "file",
           "only " + std::to_string(size) + " bytes: an MCAP file has at least " +
               std::to_string(minimum));
  }
  const std::uint64_t at = kMagic.size();
  const RecordHead head = headAt(at, size);
  if (head.opcode != detail::kHeader) fail(at, head.opcode, "the first record is not a header");
  const std::string content = contentAt(at, head);
  Cursor in(content, source, at, head.opcode);
  profile = in.string();
  library = in.string();
  data_start = at + detail::kRecordPrefix + head.length;
}

void Reader::Impl::open() {
  readHeader();
  const std::uint64_t footer_offset = size - kMagic.size() - detail::kFooterRecord;
  if (readAt(size - kMagic.size(), kMagic.size(), "magic") != kMagic) {
    failAt(size - kMagic.size(), "magic",
           "no closing magic: the file is truncated (or was still being written)");
  }
  const std::string footer = readAt(footer_offset, detail::kFooterRecord, "footer");
  Cursor in(footer, source, footer_offset, detail::kFooter);
  if (in.u8() != detail::kFooter || in.u64() != 20) {
    failAt(footer_offset, "footer", "no footer record before the closing magic");
  }
  const std::uint64_t summary_start = in.u64();
  const std::uint64_t summary_offset_start = in.u64();
  const std::uint32_t summary_crc = in.u32();
  if (summary_start != 0 && (summary_start < data_start || summary_start > footer_offset)) {
    failAt(footer_offset, "footer",
           "summary_start " + std::to_string(summary_start) + " is outside the file's records");
  }
  if (summary_offset_start != 0 && (summary_offset_start < std::max(summary_start, data_start) ||
                                    summary_offset_start > footer_offset)) {
    failAt(footer_offset, "footer",
           "summary_offset_start " + std::to_string(summary_offset_start) +
               " is outside the file's records");
  }
  data_limit = summary_start != 0 ? summary_start : footer_offset;
  if (data_limit >= data_start + 13) {  // a Data End record right before the summary
    const std::string tail = readAt(data_limit - 13, 9, "data end");
    if (static_cast<std::uint8_t>(tail[0]) == detail::kDataEnd &&
        tail.substr(1) == std::string("\x04\0\0\0\0\0\0\0", 8)) {
      data_end_offset = data_limit - 13;
    }
  }
  if (summary_start != 0) readSummary(summary_start, footer_offset, summary_crc);
  if (!indexed) scan();
}

void Reader::Impl::readSummary(std::uint64_t start, std::uint64_t footer_offset,
                               std::uint32_t crc) {
  if (footer_offset - start > limits.max_summary_bytes) {
    failAt(start, "summary",
           "the summary's " + std::to_string(footer_offset - start) + " bytes are over the " +
               std::to_string(limits.max_summary_bytes) + "-byte limit");
  }
  const std::string summary = readAt(start, footer_offset - start, "summary");
  if (crc != 0) {
    const std::string footer_head = readAt(footer_offset, detail::kRecordPrefix + 16, "footer");
    if (mcap::crc32(footer_head, mcap::crc32(summary)) != crc) {
      failAt(footer_offset, "footer", "the summary's CRC32 does not match: the summary is corrupt");
    }
  }
  bool have_statistics = false;
  std::uint64_t at = 0;
  while (at < summary.size()) {
    const std::uint64_t offset = start + at;
    if (summary.size() - at < detail::kRecordPrefix)
      fail(offset, 0, "a record cut short by the footer");
    Cursor head(std::string_view(summary).substr(at, detail::kRecordPrefix), source, offset, 0);
    const std::uint8_t opcode = head.u8();
    const std::uint64_t length = head.u64();
    if (length > summary.size() - at - detail::kRecordPrefix) {
      fail(offset, opcode, "its length " + std::to_string(length) + " runs past the footer");
    }
    const std::string_view content =
        std::string_view(summary).substr(at + detail::kRecordPrefix, length);
    if (opcode == detail::kStatistics) have_statistics = true;
    summaryRecord(opcode, content, offset);
    at += detail::kRecordPrefix + length;
  }
  indexed = !chunks.empty() || (have_statistics && statistics.message_count == 0);
  if (!indexed) {  // a summary without chunk indexes: the scan finds everything again
    schemas.clear();
    channels.clear();
    chunks.clear();
    attachments.clear();
    metadata.clear();
    statistics = {};
  }
  std::sort(chunks.begin(), chunks.end(), [](const ChunkIndex& a, const ChunkIndex& b) {
    return a.chunk_start_offset < b.chunk_start_offset;
  });
  for (std::size_t i = 0; i < chunks.size(); ++i) items.push_back({true, i, 0});
}

namespace {

Statistics readStatistics(Cursor& in) {
  Statistics s;
  s.message_count = in.u64();
  s.schema_count = in.u16();
  s.channel_count = in.u32();
  s.attachment_count = in.u32();
  s.metadata_count = in.u32();
  s.chunk_count = in.u32();
  s.message_start_time = in.u64();
  s.message_end_time = in.u64();
  s.channel_message_counts = in.channelCounts();
  return s;
}

ChunkIndex readChunkIndex(Cursor& in) {
  ChunkIndex c;
  c.message_start_time = in.u64();
  c.message_end_time = in.u64();
  c.chunk_start_offset = in.u64();
  c.chunk_length = in.u64();
  c.message_index_offsets = in.channelCounts();
  c.message_index_length = in.u64();
  c.compression = in.string();
  c.compressed_size = in.u64();
  c.uncompressed_size = in.u64();
  return c;
}

AttachmentIndex readAttachmentIndex(Cursor& in) {
  AttachmentIndex a;
  a.offset = in.u64();
  a.length = in.u64();
  a.log_time = in.u64();
  a.create_time = in.u64();
  a.data_size = in.u64();
  a.name = in.string();
  a.media_type = in.string();
  return a;
}

Metadata readMetadata(Cursor& in) {
  Metadata m;
  m.name = in.string();
  m.values = in.keyValues();
  return m;
}

}  // namespace

void Reader::Impl::summaryRecord(std::uint8_t opcode, std::string_view content,
                                 std::uint64_t offset) {
  Cursor in(content, source, offset, opcode);
  if (opcode == detail::kSchema) addSchema(in, offset);
  if (opcode == detail::kChannel) addChannel(in, offset);
  if (opcode == detail::kStatistics) statistics = readStatistics(in);
  if (opcode == detail::kChunkIndex) {
    ChunkIndex c = readChunkIndex(in);
    if (c.chunk_start_offset < data_start || c.chunk_start_offset > data_limit ||
        c.chunk_length > data_limit - c.chunk_start_offset) {
      in.fail("a chunk at " + std::to_string(c.chunk_start_offset) + " of " +
              std::to_string(c.chunk_length) + " bytes, outside the data section");
    }
    chunks.push_back(std::move(c));
  }
  if (opcode == detail::kAttachmentIndex) attachments.push_back(readAttachmentIndex(in));
  if (opcode == detail::kMetadataIndex) {
    const std::uint64_t at = in.u64();  // then its length, which the record's prefix says again
    const RecordHead head = headAt(at, data_limit);
    if (head.opcode != detail::kMetadata) fail(at, head.opcode, "a metadata index points here");
    const std::string record = contentAt(at, head);
    Cursor body(record, source, at, head.opcode);
    metadata.push_back(readMetadata(body));
  }
  // Summary offsets, and records a later version adds, are passed over.
}

void Reader::Impl::addSchema(Cursor& in, std::uint64_t offset) {
  Schema s;
  s.id = in.u16();
  s.name = in.string();
  s.encoding = in.string();
  s.data = std::string(in.bytes32());
  if (s.id == 0) return;  // the specification: readers ignore schema 0
  const auto [it, added] = schemas.emplace(s.id, s);
  if (!added && (it->second.name != s.name || it->second.encoding != s.encoding ||
                 it->second.data != s.data)) {
    fail(offset, detail::kSchema, "schema " + std::to_string(s.id) + " defined twice, differently");
  }
}

void Reader::Impl::addChannel(Cursor& in, std::uint64_t offset) {
  Channel c;
  c.id = in.u16();
  c.schema_id = in.u16();
  c.topic = in.string();
  c.message_encoding = in.string();
  c.metadata = in.keyValues();
  if (c.schema_id != 0 && schemas.count(c.schema_id) == 0) {
    fail(offset, detail::kChannel,
         "channel " + std::to_string(c.id) + " names schema " + std::to_string(c.schema_id) +
             ", which no schema record defines");
  }
  const auto [it, added] = channels.emplace(c.id, c);
  if (!added &&
      (it->second.schema_id != c.schema_id || it->second.topic != c.topic ||
       it->second.message_encoding != c.message_encoding || it->second.metadata != c.metadata)) {
    fail(offset, detail::kChannel,
         "channel " + std::to_string(c.id) + " defined twice, differently");
  }
}

template <class F>
void Reader::Impl::eachRecord(std::string_view records, std::uint64_t chunk_offset, F&& f) const {
  std::uint64_t at = 0;
  while (at < records.size()) {
    if (records.size() - at < detail::kRecordPrefix) {
      fail(chunk_offset, detail::kChunk,
           "a record cut short at +" + std::to_string(at) + " in its records");
    }
    Cursor head(records.substr(at, detail::kRecordPrefix), source, chunk_offset, detail::kChunk);
    const std::uint8_t opcode = head.u8();
    const std::uint64_t length = head.u64();
    if (length > records.size() - at - detail::kRecordPrefix) {
      fail(chunk_offset, detail::kChunk,
           "the " + detail::opcodeName(opcode) + " record at +" + std::to_string(at) +
               " runs past the chunk's end");
    }
    f(opcode, records.substr(at + detail::kRecordPrefix, length), at);
    at += detail::kRecordPrefix + length;
  }
}

MessageView Reader::Impl::message(std::string_view content, std::uint64_t offset,
                                  std::uint8_t opcode) const {
  Cursor in(content, source, offset, opcode);
  MessageView m;
  m.channel_id = in.u16();
  m.sequence = in.u32();
  m.log_time = in.u64();
  m.publish_time = in.u64();
  m.data = in.rest();
  if (channels.count(m.channel_id) == 0) {
    in.fail("a message on channel " + std::to_string(m.channel_id) +
            ", which no channel record defines before it");
  }
  return m;
}

std::shared_ptr<const std::string> Reader::Impl::chunkRecords(std::size_t index) const {
  if (cached_chunk == index) return cached_records;
  const ChunkIndex& c = chunks.at(index);
  const std::uint64_t offset = c.chunk_start_offset;
  const RecordHead head = headAt(offset, data_limit);
  if (head.opcode != detail::kChunk) fail(offset, head.opcode, "a chunk index points here");
  // Read the fixed fields first, so that the size check comes before the read.
  const std::string fixed =
      readAt(offset + detail::kRecordPrefix, std::min<std::uint64_t>(head.length, 28), "chunk");
  Cursor f(fixed, source, offset, detail::kChunk);
  f.u64();
  f.u64();
  const std::uint64_t uncompressed_size = f.u64();
  if (uncompressed_size > limits.max_chunk_bytes) {
    fail(offset, detail::kChunk,
         "it claims " + std::to_string(uncompressed_size) + " bytes uncompressed, over the " +
             std::to_string(limits.max_chunk_bytes) + "-byte limit");
  }
  const std::string content = contentAt(offset, head);
  Cursor in(content, source, offset, detail::kChunk);
  in.u64();
  in.u64();
  in.u64();
  const std::uint32_t crc = in.u32();
  const std::string compression = in.string();
  const std::string_view compressed = in.bytes64();
  std::string records;
  try {
    records = detail::decompress(compression, compressed, uncompressed_size);
  } catch (const std::runtime_error& e) {
    fail(offset, detail::kChunk, e.what());
  }
  if (crc != 0 && mcap::crc32(records) != crc) {
    fail(offset, detail::kChunk, "the uncompressed records' CRC32 does not match");
  }
  cached_chunk = index;
  cached_records = std::make_shared<const std::string>(std::move(records));
  return cached_records;
}

// One record the scan meets, in a chunk or at the top level: what it
// defines, counts or indexes.
void Reader::Impl::scanRecord(std::uint8_t opcode, std::string_view content, std::uint64_t at,
                              bool top_level) {
  Cursor in(content, source, at, opcode);
  if (opcode == detail::kSchema) addSchema(in, at);
  if (opcode == detail::kChannel) addChannel(in, at);
  if (opcode == detail::kMessage) {
    const MessageView m = message(content, at, opcode);
    ++statistics.channel_message_counts[m.channel_id];
    ++statistics.message_count;
    if (top_level) items.push_back({false, 0, at});
  }
  if (opcode == detail::kMetadata && top_level) metadata.push_back(readMetadata(in));
}

// A chunk met by the scan: indexed from its own fields, its records scanned.
void Reader::Impl::scanChunk(std::uint64_t at, const RecordHead& head) {
  const std::string fixed =
      readAt(at + detail::kRecordPrefix, std::min<std::uint64_t>(head.length, 28), "chunk");
  Cursor f(fixed, source, at, head.opcode);
  ChunkIndex c;
  c.message_start_time = f.u64();
  c.message_end_time = f.u64();
  c.uncompressed_size = f.u64();
  c.chunk_start_offset = at;
  c.chunk_length = detail::kRecordPrefix + head.length;
  chunks.push_back(c);
  items.push_back({true, chunks.size() - 1, 0});
  const auto records = chunkRecords(chunks.size() - 1);
  eachRecord(*records, at, [&](std::uint8_t opcode, std::string_view content, std::uint64_t) {
    scanRecord(opcode, content, at, false);
  });
  ++statistics.chunk_count;
}

// An attachment met by the scan: indexed from its fields, its data unread.
void Reader::Impl::scanAttachment(std::uint64_t at, const RecordHead& head) {
  const std::string fixed = readAt(at + detail::kRecordPrefix,
                                   std::min<std::uint64_t>(head.length, 1 << 16), "attachment");
  Cursor in(fixed, source, at, head.opcode);
  AttachmentIndex a;
  a.offset = at;
  a.length = detail::kRecordPrefix + head.length;
  a.log_time = in.u64();
  a.create_time = in.u64();
  a.name = in.string();
  a.media_type = in.string();
  a.data_size = in.u64();
  attachments.push_back(std::move(a));
}

void Reader::Impl::scan() {
  std::uint64_t at = data_start;
  while (at < data_limit) {
    const RecordHead head = headAt(at, data_limit);
    if (head.opcode == detail::kDataEnd) {
      data_end_offset = at;
      break;
    }
    if (head.opcode == detail::kChunk) {
      scanChunk(at, head);
    } else if (head.opcode == detail::kAttachment) {
      scanAttachment(at, head);
    } else if (head.opcode == detail::kSchema || head.opcode == detail::kChannel ||
               head.opcode == detail::kMessage || head.opcode == detail::kMetadata) {
      scanRecord(head.opcode, contentAt(at, head), at, true);
    }
    at += detail::kRecordPrefix + head.length;
  }
  statistics.schema_count = static_cast<std::uint16_t>(schemas.size());
  statistics.channel_count = static_cast<std::uint32_t>(channels.size());
  statistics.attachment_count = static_cast<std::uint32_t>(attachments.size());
  statistics.metadata_count = static_cast<std::uint32_t>(metadata.size());
}

Reader::Reader(const std::filesystem::path& path, ReaderLimits limits)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.path = path;
  m.source = path.string();
  m.limits = limits;
  struct stat info {};
  if (::stat(path.c_str(), &info) != 0) throw InputError(m.source, 0, "", "no such file");
  if (!S_ISREG(info.st_mode)) throw InputError(m.source, 0, "", "not a regular file");
  m.fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (m.fd < 0)
    throw InputError(m.source, 0, "", std::string("cannot open: ") + std::strerror(errno));
  m.size = static_cast<std::uint64_t>(info.st_size);
  m.open();
}

Reader::~Reader() {
  if (impl_->fd >= 0) ::close(impl_->fd);
}

const std::filesystem::path& Reader::path() const {
  return impl_->path;
}
std::uint64_t Reader::fileSize() const {
  return impl_->size;
}
const std::string& Reader::profile() const {
  return impl_->profile;
}
const std::string& Reader::library() const {
  return impl_->library;
}
bool Reader::indexed() const {
  return impl_->indexed;
}
const std::map<std::uint16_t, Schema>& Reader::schemas() const {
  return impl_->schemas;
}
const std::map<std::uint16_t, Channel>& Reader::channels() const {
  return impl_->channels;
}
const Statistics& Reader::statistics() const {
  return impl_->statistics;
}
const std::vector<ChunkIndex>& Reader::chunks() const {
  return impl_->chunks;
}
const std::vector<AttachmentIndex>& Reader::attachments() const {
  return impl_->attachments;
}
const std::vector<Metadata>& Reader::metadata() const {
  return impl_->metadata;
}

void Reader::forEachMessage(const MessageCallback& callback,
                            const std::function<bool(std::uint16_t)>& wanted) const {
  const Impl& m = *impl_;
  for (const DataItem& item : m.items) {
    if (!item.is_chunk) {
      const RecordHead head = m.headAt(item.offset, m.data_limit);
      const std::string content = m.contentAt(item.offset, head);
      const MessageView message = m.message(content, item.offset, head.opcode);
      if (!wanted || wanted(message.channel_id))
        callback(message, Location{Location::npos, item.offset});
      continue;
    }
    const ChunkIndex& c = m.chunks[item.chunk];
    if (wanted && !c.message_index_offsets.empty() &&
        std::none_of(c.message_index_offsets.begin(), c.message_index_offsets.end(),
                     [&](const auto& entry) { return wanted(entry.first); })) {
      continue;
    }
    const auto records = m.chunkRecords(item.chunk);  // held: the callback may read another
    m.eachRecord(*records, c.chunk_start_offset,
                 [&](std::uint8_t opcode, std::string_view content, std::uint64_t at) {
                   if (opcode != detail::kMessage) return;
                   const MessageView message = m.message(content, c.chunk_start_offset, opcode);
                   if (!wanted || wanted(message.channel_id))
                     callback(message, Location{item.chunk, at});
                 });
  }
}

std::vector<Reader::IndexedMessage> Reader::messageIndex(std::uint16_t channel_id) const {
  const Impl& m = *impl_;
  std::vector<IndexedMessage> out;
  for (std::size_t i = 0; i < m.chunks.size(); ++i) {
    const ChunkIndex& c = m.chunks[i];
    const auto at = c.message_index_offsets.find(channel_id);
    if (at == c.message_index_offsets.end()) continue;
    const RecordHead head = m.headAt(at->second, m.data_limit);
    if (head.opcode != detail::kMessageIndex)
      m.fail(at->second, head.opcode, "a chunk index points here");
    const std::string content = m.contentAt(at->second, head);
    Cursor in(content, m.source, at->second, head.opcode);
    if (in.u16() != channel_id) in.fail("the message index of another channel");
    const std::string_view entries = in.bytes32();
    if (entries.size() % 16 != 0) in.fail("entries whose length is not a multiple of 16 bytes");
    Cursor e(entries, m.source, at->second, head.opcode);
    while (e.left() > 0) {
      const Timestamp t = e.u64();
      const std::uint64_t offset = e.u64();
      if (offset >= c.uncompressed_size) in.fail("an offset past its chunk's records");
      out.push_back({t, Location{i, offset}});
    }
  }
  return out;
}

std::string Reader::messageData(const Location& where) const {
  const Impl& m = *impl_;
  if (where.chunk == Location::npos) {
    const RecordHead head = m.headAt(where.offset, m.data_limit);
    if (head.opcode != detail::kMessage) m.fail(where.offset, head.opcode, "not a message record");
    const std::string content = m.contentAt(where.offset, head);
    return std::string(m.message(content, where.offset, head.opcode).data);
  }
  if (where.chunk >= m.chunks.size()) throw std::out_of_range("mcap::Reader: no such chunk");
  const auto held = m.chunkRecords(where.chunk);
  const std::string& records = *held;
  const std::uint64_t chunk_offset = m.chunks[where.chunk].chunk_start_offset;
  if (where.offset > records.size() || records.size() - where.offset < detail::kRecordPrefix) {
    m.fail(chunk_offset, detail::kChunk, "no record at +" + std::to_string(where.offset));
  }
  Cursor head(std::string_view(records).substr(where.offset, detail::kRecordPrefix), m.source,
              chunk_offset, detail::kChunk);
  const std::uint8_t opcode = head.u8();
  const std::uint64_t length = head.u64();
  if (opcode != detail::kMessage ||
      length > records.size() - where.offset - detail::kRecordPrefix) {
    m.fail(chunk_offset, detail::kChunk, "no message record at +" + std::to_string(where.offset));
  }
  const std::string_view content =
      std::string_view(records).substr(where.offset + detail::kRecordPrefix, length);
  return std::string(m.message(content, chunk_offset, opcode).data);
}

Attachment Reader::readAttachment(const AttachmentIndex& index) const {
  const Impl& m = *impl_;
  const RecordHead head = m.headAt(index.offset, m.data_limit);
  if (head.opcode != detail::kAttachment)
    m.fail(index.offset, head.opcode, "an attachment index points here");
  const std::string content = m.contentAt(index.offset, head);
  Cursor in(content, m.source, index.offset, head.opcode);
  Attachment a;
  a.log_time = in.u64();
  a.create_time = in.u64();
  a.name = in.string();
  a.media_type = in.string();
  a.data = std::string(in.bytes64());
  const std::size_t fields = content.size() - in.left();
  const std::uint32_t crc = in.u32();
  if (crc != 0 && mcap::crc32(std::string_view(content).substr(0, fields)) != crc) {
    in.fail("the attachment's CRC32 does not match");
  }
  return a;
}

void Reader::verifyDataCrc() const {
  const Impl& m = *impl_;
  if (m.data_end_offset == 0) m.failAt(m.data_limit, "data end", "no Data End record");
  const RecordHead head = m.headAt(m.data_end_offset, m.data_limit);
  const std::string content = m.contentAt(m.data_end_offset, head);
  Cursor in(content, m.source, m.data_end_offset, head.opcode);
  const std::uint32_t expected = in.u32();
  if (expected == 0) return;
  std::uint32_t crc = 0;
  constexpr std::uint64_t kBlock = 1 << 20;
  for (std::uint64_t at = 0; at < m.data_end_offset; at += kBlock) {
    crc = mcap::crc32(m.readAt(at, std::min(kBlock, m.data_end_offset - at), "data"), crc);
  }
  if (crc != expected)
    m.fail(m.data_end_offset, head.opcode, "the data section's CRC32 does not match");
}

}  // namespace spir::mcap
