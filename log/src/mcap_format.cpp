// MCAP's serialisation, CRC and chunk compression (see mcap_internal.h).
#include "mcap_internal.h"

#include <spir/util/utf8.h>

#include <lz4frame.h>
#include <zlib.h>
#include <zstd.h>

#include <cstdio>
#include <memory>
#include <stdexcept>

namespace spir::mcap {

std::string_view compressionName(Compression compression) {
  switch (compression) {
    case Compression::kNone:
      return "";
    case Compression::kLz4:
      return "lz4";
    case Compression::kZstd:
      return "zstd";
  }
  return "";
}

Compression compressionNamed(std::string_view name) {
  if (name.empty() || name == "none") return Compression::kNone;
  if (name == "lz4") return Compression::kLz4;
  if (name == "zstd") return Compression::kZstd;
  throw std::invalid_argument("unknown compression '" + std::string(name) +
                              "' (use none, lz4 or zstd)");
}

std::uint32_t crc32(std::string_view bytes, std::uint32_t crc) {
  uLong value = crc;
  const auto* data = reinterpret_cast<const Bytef*>(bytes.data());
  std::size_t left = bytes.size();
  while (left > 0) {  // zlib takes a 32-bit length
    const uInt piece = static_cast<uInt>(std::min<std::size_t>(left, 1u << 30));
    value = ::crc32(value, data, piece);
    data += piece;
    left -= piece;
  }
  return static_cast<std::uint32_t>(value);
}

namespace {
std::string offsetText(std::uint64_t offset, std::string_view record) {
  std::string text = "offset " + std::to_string(offset);
  text.append(" (").append(record).append(")");
  return text;
}
}  // namespace

McapError::McapError(const std::string& source, std::uint64_t offset, std::string_view record,
                     const std::string& problem)
    : InputError(source, 0, offsetText(offset, record), problem), offset_(offset) {}

namespace detail {

std::string opcodeName(std::uint8_t opcode) {
  switch (opcode) {
    case kHeader:
      return "header";
    case kFooter:
      return "footer";
    case kSchema:
      return "schema";
    case kChannel:
      return "channel";
    case kMessage:
      return "message";
    case kChunk:
      return "chunk";
    case kMessageIndex:
      return "message index";
    case kChunkIndex:
      return "chunk index";
    case kAttachment:
      return "attachment";
    case kAttachmentIndex:
      return "attachment index";
    case kStatistics:
      return "statistics";
    case kMetadata:
      return "metadata";
    case kMetadataIndex:
      return "metadata index";
    case kSummaryOffset:
      return "summary offset";
    case kDataEnd:
      return "data end";
    default:
      break;
  }
  char text[16];
  std::snprintf(text, sizeof text, "opcode 0x%02x", opcode);
  return text;
}

void Bytes::string(std::string_view text) {
  if (text.size() > 0xffffffffu) throw std::length_error("MCAP: a string over 4 GiB");
  u32(static_cast<std::uint32_t>(text.size()));
  out_.append(text);
}

void Bytes::bytes64(std::string_view data) {
  u64(data.size());
  out_.append(data);
}

void Bytes::keyValues(const KeyValues& map) {
  const std::size_t at = out_.size();
  u32(0);
  for (const auto& [key, value] : map) {
    string(key);
    string(value);
  }
  const auto length = static_cast<std::uint32_t>(out_.size() - at - 4);
  for (int i = 0; i < 4; ++i) out_[at + i] = static_cast<char>((length >> (8 * i)) & 0xff);
}

void Bytes::channelCounts(const std::map<std::uint16_t, std::uint64_t>& map) {
  u32(static_cast<std::uint32_t>(map.size() * 10));
  for (const auto& [id, value] : map) {
    u16(id);
    u64(value);
  }
}

void Bytes::open(Opcode opcode) {
  u8(opcode);
  length_at_ = out_.size();
  u64(0);
}

void Bytes::finish() {
  const std::uint64_t length = out_.size() - length_at_ - 8;
  for (int i = 0; i < 8; ++i) out_[length_at_ + i] = static_cast<char>((length >> (8 * i)) & 0xff);
}

void Cursor::fail(const std::string& problem) const {
  throw McapError(source_, offset_, opcodeName(opcode_), problem);
}

void Cursor::need(std::uint64_t n) const {
  if (n > left()) {
    fail("a field needs " + std::to_string(n) + " bytes but the record has " +
         std::to_string(left()) + " left");
  }
}

std::string_view Cursor::take(std::uint64_t n) {
  need(n);
  const std::string_view piece = data_.substr(at_, n);
  at_ += n;
  return piece;
}

std::string Cursor::string() {
  const std::string_view text = take(u32());
  if (!isWellFormedUtf8(text, true)) fail("a string that is not well-formed UTF-8");
  return std::string(text);
}

std::string_view Cursor::bytes32() {
  return take(u32());
}
std::string_view Cursor::bytes64() {
  return take(u64());
}

std::string_view Cursor::rest() {
  return take(left());
}

KeyValues Cursor::keyValues() {
  const std::string_view body = take(u32());
  Cursor inner(body, source_, offset_, opcode_);
  KeyValues map;
  while (inner.left() > 0) {
    std::string key = inner.string();
    std::string value = inner.string();
    if (!map.emplace(std::move(key), std::move(value)).second) fail("a map with a repeated key");
  }
  return map;
}

std::map<std::uint16_t, std::uint64_t> Cursor::channelCounts() {
  const std::string_view body = take(u32());
  if (body.size() % 10 != 0) fail("a channel map whose length is not a multiple of 10 bytes");
  Cursor inner(body, source_, offset_, opcode_);
  std::map<std::uint16_t, std::uint64_t> map;
  while (inner.left() > 0) {
    const std::uint16_t id = inner.u16();
    if (!map.emplace(id, inner.u64()).second) fail("a channel map with a repeated channel");
  }
  return map;
}

namespace {

std::string lz4Compress(std::string_view records) {
  LZ4F_preferences_t preferences{};
  preferences.frameInfo.contentSize = records.size();
  std::string out(LZ4F_compressFrameBound(records.size(), &preferences), '\0');
  const std::size_t n =
      LZ4F_compressFrame(out.data(), out.size(), records.data(), records.size(), &preferences);
  if (LZ4F_isError(n)) throw std::runtime_error(std::string("lz4: ") + LZ4F_getErrorName(n));
  out.resize(n);
  return out;
}

std::string lz4Decompress(std::string_view data, std::uint64_t size) {
  LZ4F_dctx* raw = nullptr;
  if (LZ4F_isError(LZ4F_createDecompressionContext(&raw, LZ4F_VERSION))) {
    throw std::runtime_error("lz4: cannot create a decompression context");
  }
  const std::unique_ptr<LZ4F_dctx, decltype(&LZ4F_freeDecompressionContext)> context(
      raw, LZ4F_freeDecompressionContext);
  std::string out(size, '\0');
  std::size_t in_at = 0, out_at = 0;
  while (in_at < data.size()) {
    std::size_t in_n = data.size() - in_at, out_n = out.size() - out_at;
    const std::size_t hint = LZ4F_decompress(context.get(), out.data() + out_at, &out_n,
                                             data.data() + in_at, &in_n, nullptr);
    if (LZ4F_isError(hint))
      throw std::runtime_error(std::string("lz4: ") + LZ4F_getErrorName(hint));
    in_at += in_n;
    out_at += out_n;
    if (in_n == 0 && out_n == 0) {
      throw std::runtime_error("lz4: the frame decompresses to more than the " +
                               std::to_string(size) + " bytes the chunk declares");
    }
  }
  if (out_at != size) {
    throw std::runtime_error("lz4: " + std::to_string(out_at) + " bytes where the chunk declares " +
                             std::to_string(size));
  }
  return out;
}

std::string zstdCompress(std::string_view records, int level) {
  std::string out(ZSTD_compressBound(records.size()), '\0');
  const std::size_t n =
      ZSTD_compress(out.data(), out.size(), records.data(), records.size(), level);
  if (ZSTD_isError(n)) throw std::runtime_error(std::string("zstd: ") + ZSTD_getErrorName(n));
  out.resize(n);
  return out;
}

std::string zstdDecompress(std::string_view data, std::uint64_t size) {
  // Single-shot into a buffer of the declared size: zstd writes no further
  // than it and needs no window buffer of its own, whatever the frame claims.
  std::string out(size, '\0');
  const std::size_t n = ZSTD_decompress(out.data(), out.size(), data.data(), data.size());
  if (ZSTD_isError(n)) throw std::runtime_error(std::string("zstd: ") + ZSTD_getErrorName(n));
  if (n != size) {
    throw std::runtime_error("zstd: " + std::to_string(n) + " bytes where the chunk declares " +
                             std::to_string(size));
  }
  return out;
}

}  // namespace

std::string compress(Compression compression, std::string_view records, int zstd_level) {
  switch (compression) {
    case Compression::kNone:
      return std::string(records);
    case Compression::kLz4:
      return lz4Compress(records);
    case Compression::kZstd:
      return zstdCompress(records, zstd_level);
  }
  return std::string(records);
}

// What a chunk's compressed bytes can possibly expand to, checked before the
// buffer is allocated: LZ4 emits at least one byte per 255 it restores, and a
// zstd frame that states its content size must state the chunk's.
namespace {
void checkClaim(std::string_view compression, std::string_view data, std::uint64_t size) {
  if (compression == "lz4" && size > data.size() * 256 + (1u << 16)) {
    throw std::runtime_error("lz4: " + std::to_string(data.size()) +
                             " compressed bytes cannot hold the " + std::to_string(size) +
                             " the chunk declares");
  }
  if (compression == "zstd") {
    const unsigned long long stated = ZSTD_getFrameContentSize(data.data(), data.size());
    if (stated == ZSTD_CONTENTSIZE_ERROR) throw std::runtime_error("zstd: not a zstd frame");
    // One frame that states its size must state the chunk's; of several, the
    // first cannot hold more than the whole.
    const bool one_frame = ZSTD_findFrameCompressedSize(data.data(), data.size()) == data.size();
    if (stated != ZSTD_CONTENTSIZE_UNKNOWN && (one_frame ? stated != size : stated > size)) {
      throw std::runtime_error("zstd: the frames hold " + std::to_string(stated) +
                               " bytes where the chunk declares " + std::to_string(size));
    }
  }
}
}  // namespace

std::string decompress(std::string_view compression, std::string_view data,
                       std::uint64_t uncompressed_size) {
  checkClaim(compression, data, uncompressed_size);
  if (compression.empty()) {
    if (data.size() != uncompressed_size) {
      throw std::runtime_error("an uncompressed chunk of " + std::to_string(data.size()) +
                               " bytes that declares " + std::to_string(uncompressed_size));
    }
    return std::string(data);
  }
  if (compression == "lz4") return lz4Decompress(data, uncompressed_size);
  if (compression == "zstd") return zstdDecompress(data, uncompressed_size);
  throw std::runtime_error("unknown compression '" + std::string(compression) + "'");
}

}  // namespace detail
}  // namespace spir::mcap
