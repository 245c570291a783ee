#pragma once
// MCAP's serialisation (little-endian integers, length-prefixed strings,
// maps and arrays) and chunk compression, shared by the writer and reader.

#include <spir/log/mcap.h>

#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>

namespace spir::mcap::detail {

enum Opcode : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

/// The record's name in errors ("chunk", "opcode 0x91").
std::string opcodeName(std::uint8_t opcode);

inline constexpr std::uint64_t kRecordPrefix = 9;  ///< opcode and uint64 length
inline constexpr std::uint64_t kFooterRecord = kRecordPrefix + 20;
inline constexpr std::uint64_t kMessageHead = 2 + 4 + 8 + 8;

/// Appends MCAP's encodings to a byte string.
class Bytes {
 public:
  std::string& str() { return out_; }
  template <class T>
  void integer(T value) {
    char raw[sizeof(T)];
    for (std::size_t i = 0; i < sizeof(T); ++i) {
      raw[i] = static_cast<char>((static_cast<std::uint64_t>(value) >> (8 * i)) & 0xff);
    }
    out_.append(raw, sizeof(T));
  }
  void u8(std::uint8_t v) { integer(v); }
  void u16(std::uint16_t v) { integer(v); }
  void u32(std::uint32_t v) { integer(v); }
  void u64(std::uint64_t v) { integer(v); }
  void string(std::string_view text);  ///< uint32 length, then the bytes
  void bytes32(std::string_view data) { string(data); }
  void bytes64(std::string_view data);
  void keyValues(const KeyValues& map);
  void channelCounts(const std::map<std::uint16_t, std::uint64_t>& map);
  /// Starts a record; finish() writes its length.
  void open(Opcode opcode);
  void finish();

 private:
  std::string out_;
  std::size_t length_at_ = 0;
};

/// Reads MCAP's encodings from one record's content; every read is checked
/// against what is left, and a short one throws McapError for the record.
class Cursor {
 public:
  Cursor(std::string_view data, const std::string& source, std::uint64_t record_offset,
         std::uint8_t opcode)
      : data_(data), source_(source), offset_(record_offset), opcode_(opcode) {}
  template <class T>
  T integer() {
    need(sizeof(T));
    std::uint64_t v = 0;
    for (std::size_t i = 0; i < sizeof(T); ++i) {
      v |= static_cast<std::uint64_t>(static_cast<unsigned char>(data_[at_ + i])) << (8 * i);
    }
    at_ += sizeof(T);
    return static_cast<T>(v);
  }
  std::uint8_t u8() { return integer<std::uint8_t>(); }
  std::uint16_t u16() { return integer<std::uint16_t>(); }
  std::uint32_t u32() { return integer<std::uint32_t>(); }
  std::uint64_t u64() { return integer<std::uint64_t>(); }
  std::string string();        ///< checked to be well-formed UTF-8
  std::string_view bytes32();  ///< uint32 length-prefixed
  std::string_view bytes64();  ///< uint64 length-prefixed
  std::string_view rest();
  KeyValues keyValues();
  std::map<std::uint16_t, std::uint64_t> channelCounts();
  std::size_t left() const { return data_.size() - at_; }
  [[noreturn]] void fail(const std::string& problem) const;

 private:
  void need(std::uint64_t n) const;
  std::string_view take(std::uint64_t n);
  std::string_view data_;
  const std::string& source_;
  std::uint64_t offset_;
  std::uint8_t opcode_;
  std::size_t at_ = 0;
};

/// Compresses a chunk's records.
std::string compress(Compression compression, std::string_view records, int zstd_level);
/// Decompresses into exactly `uncompressed_size` bytes, or throws
/// std::runtime_error saying what the compressed data did instead.
std::string decompress(std::string_view compression, std::string_view data,
                       std::uint64_t uncompressed_size);

}  // namespace spir::mcap::detail
