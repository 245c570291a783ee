// mcap::Writer: the data section as it comes, the summary at close().
#include "mcap_internal.h"

#include <spir/util/file.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <set>
#include <stdexcept>
#include <system_error>
#include <tuple>

namespace spir::mcap {

using detail::Bytes;
constexpr std::uint64_t kFooterContent = 20;

namespace {
struct OpenChunk {
  Bytes records;
  Timestamp start = 0, end = 0;
  bool has_messages = false;
  std::map<std::uint16_t, std::vector<std::pair<Timestamp, std::uint64_t>>> index;
};
// Each record's encoding, once for the data section and the summary.
void schemaRecord(Bytes& out, const Schema& s) {
  out.open(detail::kSchema);
  out.u16(s.id);
  out.string(s.name);
  out.string(s.encoding);
  out.bytes32(s.data);
  out.finish();
}

void channelRecord(Bytes& out, const Channel& c) {
  out.open(detail::kChannel);
  out.u16(c.id);
  out.u16(c.schema_id);
  out.string(c.topic);
  out.string(c.message_encoding);
  out.keyValues(c.metadata);
  out.finish();
}

void chunkIndexRecord(Bytes& out, const ChunkIndex& c) {
  out.open(detail::kChunkIndex);
  out.u64(c.message_start_time);
  out.u64(c.message_end_time);
  out.u64(c.chunk_start_offset);
  out.u64(c.chunk_length);
  out.channelCounts(c.message_index_offsets);  // the same Map<uint16, uint64> layout
  out.u64(c.message_index_length);
  out.string(c.compression);
  out.u64(c.compressed_size);
  out.u64(c.uncompressed_size);
  out.finish();
}

void attachmentIndexRecord(Bytes& out, const AttachmentIndex& a) {
  out.open(detail::kAttachmentIndex);
  out.u64(a.offset);
  out.u64(a.length);
  out.u64(a.log_time);
  out.u64(a.create_time);
  out.u64(a.data_size);
  out.string(a.name);
  out.string(a.media_type);
  out.finish();
}

}  // namespace

struct Writer::Impl {
  std::filesystem::path path;
  std::filesystem::path temporary;
  WriterOptions options;
  std::FILE* file = nullptr;
  std::uint64_t position = 0;
  std::uint32_t data_crc = 0;     // of everything written before the Data End record
  std::uint32_t summary_crc = 0;  // from the summary's start on
  bool in_summary = false;
  bool closed = false;

  std::vector<Schema> schemas;
  std::vector<Channel> channels;
  std::map<std::uint16_t, OpenChunk> chunks;  // by group: 0, or a channel with its own
  std::set<std::uint16_t> own_chunks;
  std::vector<ChunkIndex> chunk_indexes;
  std::vector<AttachmentIndex> attachment_indexes;
  std::vector<std::tuple<std::uint64_t, std::uint64_t, std::string>> metadata_indexes;
  Statistics statistics;

  void emit(std::string_view bytes);
  void fail(const std::string& what);
  void flushChunk(OpenChunk& chunk);
  void writeSummary();
};

void Writer::Impl::fail(const std::string& what) {
  if (file != nullptr) std::fclose(file);
  file = nullptr;
  std::error_code ignored;
  std::filesystem::remove(temporary, ignored);
  closed = true;
  throw std::runtime_error(path.string() + ": cannot write (" + what + ")");
}

void Writer::Impl::emit(std::string_view bytes) {
  if (file == nullptr) throw std::logic_error("mcap::Writer: used after close()");
  if (std::fwrite(bytes.data(), 1, bytes.size(), file) != bytes.size()) {
    fail(std::strerror(errno));
  }
  position += bytes.size();
  if (in_summary) {
    summary_crc = crc32(bytes, summary_crc);
  } else {
    data_crc = crc32(bytes, data_crc);
  }
}

Writer::Writer(std::filesystem::path path, WriterOptions options)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.path = std::move(path);
  m.temporary = temporaryBeside(m.path);
  m.options = std::move(options);
  if (m.options.chunk_bytes == 0) throw std::invalid_argument("mcap::Writer: chunk_bytes is 0");
  m.file = std::fopen(m.temporary.c_str(), "wb");
  if (m.file == nullptr) {
    throw std::runtime_error(m.path.string() +
                             ": cannot write (cannot create a file in its folder)");
  }
  Bytes header;
  header.str().append(kMagic);
  header.open(detail::kHeader);
  header.string(m.options.profile);
  header.string(m.options.library);
  header.finish();
  m.emit(header.str());
}

Writer::~Writer() {
  Impl& m = *impl_;
  if (m.file != nullptr) std::fclose(m.file);
  if (!m.closed) {
    std::error_code ignored;
    std::filesystem::remove(m.temporary, ignored);
  }
}

std::uint16_t Writer::addSchema(std::string name, std::string encoding, std::string data) {
  Impl& m = *impl_;
  for (const Schema& s : m.schemas) {
    if (s.name == name && s.encoding == encoding && s.data == data) return s.id;
  }
  if (m.schemas.size() >= 0xfffe) throw std::length_error("mcap::Writer: too many schemas");
  Schema schema{static_cast<std::uint16_t>(m.schemas.size() + 1), std::move(name),
                std::move(encoding), std::move(data)};
  // Schema and channel records go straight into the data section, ahead of
  // any chunk that holds a message on them (a channel's own chunk may be
  // written before the shared one).
  Bytes out;
  schemaRecord(out, schema);
  m.emit(out.str());
  m.schemas.push_back(std::move(schema));
  return m.schemas.back().id;
}

std::uint16_t Writer::addChannel(std::uint16_t schema_id, std::string topic,
                                 std::string message_encoding, KeyValues metadata) {
  Impl& m = *impl_;
  if (schema_id > m.schemas.size()) {
    throw std::invalid_argument("mcap::Writer: schema " + std::to_string(schema_id) +
                                " was not added");
  }
  if (m.channels.size() >= 0xffff) throw std::length_error("mcap::Writer: too many channels");
  Channel channel{static_cast<std::uint16_t>(m.channels.size()), schema_id, std::move(topic),
                  std::move(message_encoding), std::move(metadata)};
  Bytes out;
  channelRecord(out, channel);
  m.emit(out.str());
  m.channels.push_back(std::move(channel));
  return m.channels.back().id;
}

void Writer::write(std::uint16_t channel_id, Timestamp log_time, Timestamp publish_time,
                   std::string_view data, std::uint32_t sequence) {
  Impl& m = *impl_;
  if (m.closed) throw std::logic_error("mcap::Writer: used after close()");
  if (channel_id >= m.channels.size()) {
    throw std::invalid_argument("mcap::Writer: channel " + std::to_string(channel_id) +
                                " was not added");
  }
  OpenChunk& c = m.chunks[m.own_chunks.count(channel_id) ? channel_id + 1 : 0];
  c.index[channel_id].emplace_back(log_time, c.records.str().size());
  c.records.open(detail::kMessage);
  c.records.u16(channel_id);
  c.records.u32(sequence);
  c.records.u64(log_time);
  c.records.u64(publish_time);
  c.records.str().append(data);
  c.records.finish();
  c.start = c.has_messages ? std::min(c.start, log_time) : log_time;
  c.end = c.has_messages ? std::max(c.end, log_time) : log_time;
  c.has_messages = true;

  Statistics& s = m.statistics;
  s.message_start_time = s.message_count == 0 ? log_time : std::min(s.message_start_time, log_time);
  s.message_end_time = s.message_count == 0 ? log_time : std::max(s.message_end_time, log_time);
  ++s.message_count;
  ++s.channel_message_counts[channel_id];
  if (c.records.str().size() >= m.options.chunk_bytes) m.flushChunk(c);
}

void Writer::Impl::flushChunk(OpenChunk& chunk) {
  if (chunk.records.str().empty()) return;
  const std::string& records = chunk.records.str();
  const std::string compressed = detail::compress(options.compression, records, options.zstd_level);
  ChunkIndex index;
  index.message_start_time = chunk.start;
  index.message_end_time = chunk.end;
  index.chunk_start_offset = position;
  index.compression = std::string(compressionName(options.compression));
  index.compressed_size = compressed.size();
  index.uncompressed_size = records.size();

  Bytes out;
  out.open(detail::kChunk);
  out.u64(chunk.start);
  out.u64(chunk.end);
  out.u64(records.size());
  out.u32(crc32(records));
  out.string(index.compression);
  out.bytes64(compressed);
  out.finish();
  index.chunk_length = out.str().size();
  emit(out.str());

  const std::uint64_t indexes_start = position;
  for (const auto& [channel, entries] : chunk.index) {
    index.message_index_offsets[channel] = position;
    Bytes record;
    record.open(detail::kMessageIndex);
    record.u16(channel);
    record.u32(static_cast<std::uint32_t>(entries.size() * 16));
    for (const auto& [time, offset] : entries) {
      record.u64(time);
      record.u64(offset);
    }
    record.finish();
    emit(record.str());
  }
  index.message_index_length = position - indexes_start;
  chunk_indexes.push_back(std::move(index));
  chunk = OpenChunk{};
}

void Writer::giveOwnChunks(std::uint16_t channel_id) {
  Impl& m = *impl_;
  if (channel_id >= m.channels.size()) {
    throw std::invalid_argument("mcap::Writer: channel " + std::to_string(channel_id) +
                                " was not added");
  }
  m.own_chunks.insert(channel_id);
}

void Writer::attach(const Attachment& attachment) {
  Impl& m = *impl_;
  Bytes out;
  out.open(detail::kAttachment);
  const std::size_t fields_at = out.str().size();
  out.u64(attachment.log_time);
  out.u64(attachment.create_time);
  out.string(attachment.name);
  out.string(attachment.media_type);
  out.bytes64(attachment.data);
  out.u32(crc32(std::string_view(out.str()).substr(fields_at)));
  out.finish();
  m.attachment_indexes.push_back({m.position, out.str().size(), attachment.log_time,
                                  attachment.create_time, attachment.data.size(), attachment.name,
                                  attachment.media_type});
  m.emit(out.str());
}

void Writer::addMetadata(const Metadata& metadata) {
  Impl& m = *impl_;
  Bytes out;
  out.open(detail::kMetadata);
  out.string(metadata.name);
  out.keyValues(metadata.values);
  out.finish();
  m.metadata_indexes.emplace_back(m.position, out.str().size(), metadata.name);
  m.emit(out.str());
}

void Writer::Impl::writeSummary() {
  std::map<detail::Opcode, Bytes> groups;
  for (const Schema& s : schemas) schemaRecord(groups[detail::kSchema], s);
  for (const Channel& c : channels) channelRecord(groups[detail::kChannel], c);
  {
    Bytes& out = groups[detail::kStatistics];
    out.open(detail::kStatistics);
    out.u64(statistics.message_count);
    out.u16(static_cast<std::uint16_t>(schemas.size()));
    out.u32(static_cast<std::uint32_t>(channels.size()));
    out.u32(static_cast<std::uint32_t>(attachment_indexes.size()));
    out.u32(static_cast<std::uint32_t>(metadata_indexes.size()));
    out.u32(static_cast<std::uint32_t>(chunk_indexes.size()));
    out.u64(statistics.message_start_time);
    out.u64(statistics.message_end_time);
    out.channelCounts(statistics.channel_message_counts);
    out.finish();
  }
  for (const ChunkIndex& c : chunk_indexes) chunkIndexRecord(groups[detail::kChunkIndex], c);
  for (const AttachmentIndex& a : attachment_indexes) {
    attachmentIndexRecord(groups[detail::kAttachmentIndex], a);
  }
  for (const auto& [offset, length, name] : metadata_indexes) {
    Bytes& out = groups[detail::kMetadataIndex];
    out.open(detail::kMetadataIndex);
    out.u64(offset);
    out.u64(length);
    out.string(name);
    out.finish();
  }

  const std::uint64_t summary_start = position;
  in_summary = true;
  Bytes offsets;
  for (auto& [opcode, records] : groups) {
    const std::uint64_t start = position;
    emit(records.str());
    const std::uint64_t length = records.str().size();
    offsets.open(detail::kSummaryOffset);
    offsets.u8(opcode);
    offsets.u64(start);
    offsets.u64(length);
    offsets.finish();
  }
  const std::uint64_t summary_offset_start = position;
  emit(offsets.str());

  Bytes footer;  // its CRC covers the footer up to the CRC itself
  footer.u8(detail::kFooter);
  footer.u64(kFooterContent);
  footer.u64(summary_start);
  footer.u64(summary_offset_start);
  emit(footer.str());
  Bytes tail;
  tail.u32(summary_crc);
  tail.str().append(kMagic);
  in_summary = false;
  emit(tail.str());
}

void Writer::close() {
  Impl& m = *impl_;
  if (m.closed) throw std::logic_error("mcap::Writer: close() called twice");
  for (auto& [group, chunk] : m.chunks) m.flushChunk(chunk);
  Bytes data_end;
  data_end.open(detail::kDataEnd);
  data_end.u32(m.data_crc);
  data_end.finish();
  m.emit(data_end.str());
  m.writeSummary();
  if (std::fflush(m.file) != 0) m.fail(std::strerror(errno));
  const int closed = std::fclose(m.file);
  m.file = nullptr;
  if (closed != 0) m.fail(std::strerror(errno));
  std::error_code error;
  std::filesystem::rename(m.temporary, m.path, error);
  if (error) m.fail("rename: " + error.message());
  m.closed = true;
}

std::uint64_t Writer::bytesWritten() const {
  return impl_->position;
}
const std::filesystem::path& Writer::path() const {
  return impl_->path;
}

}  // namespace spir::mcap
