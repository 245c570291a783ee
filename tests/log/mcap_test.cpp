// spir::mcap against its own specification's layout: what the writer writes
// the reader reads back (every compression, indexed and scanned), and every
// malformed file is refused with the offset of the record at fault, before
// anything large is allocated. The npm reader's view of the same files is
// checked in tests/mcap_npm.
#include <spir/log/mcap.h>

#include "test_support.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

namespace spir::mcap {
namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  return test::scratchPath("spir_mcap_" + name + ".mcap");
}

std::string slurp(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

void spit(const fs::path& file, const std::string& bytes) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  ASSERT_TRUE(out.good());
}

std::string payload(int i, std::size_t n) {
  std::string data(n, '\0');
  for (std::size_t k = 0; k < n; ++k) data[k] = static_cast<char>((i * 31 + k * 7) % 251);
  return data;
}

// Two channels, 200 messages of growing size, an attachment and metadata:
// with 16 KiB chunks, several chunks.
fs::path writeSample(const std::string& name, Compression compression) {
  const fs::path file = scratch(name);
  WriterOptions options;
  options.profile = "ros2";
  options.compression = compression;
  options.chunk_bytes = 16 << 10;
  Writer writer(file, options);
  const auto schema = writer.addSchema("std_msgs/msg/String", "ros2msg", "string data\n");
  const auto a = writer.addChannel(schema, "/a", "cdr", {{"offered_qos_profiles", "- depth: 1\n"}});
  const auto b = writer.addChannel(0, "/b", "json");
  for (int i = 0; i < 200; ++i) {
    writer.write(i % 3 == 0 ? b : a, 1000 + i, 900 + i, payload(i, 50 + i * 3), i);
  }
  writer.attach({5, 6, "robot.urdf", "application/xml", "<robot name='r'/>"});
  writer.addMetadata({"spir", {{"condition", "C"}, {"link", "paper"}}});
  writer.close();
  return file;
}

TEST(Mcap, WhatIsWrittenIsReadBackFromTheSummaryForEveryCompression) {
  for (Compression compression : {Compression::kNone, Compression::kLz4, Compression::kZstd}) {
    const std::string name(compressionName(compression));
    SCOPED_TRACE("compression '" + name + "'");
    const fs::path file = writeSample("round_trip_" + name, compression);
    const Reader reader(file);
    EXPECT_TRUE(reader.indexed());
    EXPECT_EQ(reader.profile(), "ros2");
    ASSERT_EQ(reader.schemas().size(), 1u);
    EXPECT_EQ(reader.schemas().at(1).data, "string data\n");
    ASSERT_EQ(reader.channels().size(), 2u);
    EXPECT_EQ(reader.channels().at(0).metadata.at("offered_qos_profiles"), "- depth: 1\n");
    EXPECT_EQ(reader.channels().at(1).schema_id, 0);
    EXPECT_GT(reader.chunks().size(), 2u);
    for (const ChunkIndex& c : reader.chunks()) EXPECT_EQ(c.compression, name);
    const Statistics& s = reader.statistics();
    EXPECT_EQ(s.message_count, 200u);
    EXPECT_EQ(s.channel_message_counts.at(1), 67u);
    EXPECT_EQ(s.message_start_time, 1000u);
    EXPECT_EQ(s.message_end_time, 1199u);

    int i = 0;
    std::vector<Reader::Location> where;
    reader.forEachMessage([&](const MessageView& m, const Reader::Location& at) {
      EXPECT_EQ(m.log_time, 1000u + i);
      EXPECT_EQ(m.publish_time, 900u + i);
      EXPECT_EQ(m.sequence, static_cast<std::uint32_t>(i));
      EXPECT_EQ(m.channel_id, i % 3 == 0 ? 1 : 0);
      EXPECT_EQ(std::string(m.data), payload(i, 50 + i * 3));
      where.push_back(at);
      ++i;
    });
    EXPECT_EQ(i, 200);
    // Random access: the 7th and the 150th message, in either order.
    EXPECT_EQ(reader.messageData(where[150]), payload(150, 50 + 150 * 3));
    EXPECT_EQ(reader.messageData(where[7]), payload(7, 50 + 7 * 3));

    ASSERT_EQ(reader.attachments().size(), 1u);
    const Attachment a = reader.readAttachment(reader.attachments()[0]);
    EXPECT_EQ(a.name, "robot.urdf");
    EXPECT_EQ(a.data, "<robot name='r'/>");
    ASSERT_EQ(reader.metadata().size(), 1u);
    EXPECT_EQ(reader.metadata()[0].values.at("condition"), "C");
    EXPECT_NO_THROW(reader.verifyDataCrc());
  }
}

TEST(Mcap, ChunksWithoutAWantedChannelAreNotRead) {
  const fs::path file = scratch("wanted");
  {
    WriterOptions options;
    options.chunk_bytes = 1;  // one message per chunk
    Writer writer(file, options);
    const auto a = writer.addChannel(0, "/a", "json");
    const auto b = writer.addChannel(0, "/b", "json");
    for (int i = 0; i < 10; ++i) writer.write(i < 5 ? a : b, i, i, "{}");
    writer.close();
  }
  // Corrupt the first chunk's records: a reader that opened it would fail.
  std::string bytes = slurp(file);
  const Reader intact(file);
  const ChunkIndex first = intact.chunks()[0];
  bytes[first.chunk_start_offset + first.chunk_length - 1] ^= 0x55;
  spit(file, bytes);
  const Reader reader(file);
  int seen = 0;
  reader.forEachMessage(
      [&](const MessageView& m, const Reader::Location&) {
        EXPECT_EQ(m.channel_id, 1);
        ++seen;
      },
      [](std::uint16_t channel) { return channel == 1; });
  EXPECT_EQ(seen, 5);
  EXPECT_THROW(reader.forEachMessage([](const MessageView&, const Reader::Location&) {}),
               McapError);
}

// A channel with chunks of its own is found from its message indexes alone:
// its chunks hold nothing else, and the locations read back its messages.
TEST(Mcap, AChannelWithItsOwnChunksIsFoundByItsMessageIndexes) {
  const fs::path file = scratch("own_chunks");
  {
    WriterOptions options;
    options.chunk_bytes = 4096;
    Writer writer(file, options);
    const auto small = writer.addChannel(0, "/small", "json");
    const auto big = writer.addChannel(0, "/big", "json");
    writer.giveOwnChunks(big);
    for (int i = 0; i < 100; ++i) {
      writer.write(small, i, i, "{}");
      if (i % 4 == 0) writer.write(big, i, i, payload(i, 1000));
    }
    writer.close();
  }
  const Reader reader(file);
  for (const ChunkIndex& c : reader.chunks()) {
    EXPECT_EQ(c.message_index_offsets.size(), 1u);  // one channel per chunk
  }
  const std::vector<Reader::IndexedMessage> index = reader.messageIndex(1);
  ASSERT_EQ(index.size(), 25u);
  for (std::size_t k = 0; k < index.size(); ++k) {
    EXPECT_EQ(index[k].log_time, 4 * k);
    EXPECT_EQ(reader.messageData(index[k].location), payload(static_cast<int>(4 * k), 1000));
  }
  EXPECT_TRUE(reader.messageIndex(7).empty());
}

// A file whose footer says "no summary" is read by one scan of the data
// section, with the same result.
TEST(Mcap, AFileWithoutASummaryIsScanned) {
  const fs::path file = writeSample("scanned", Compression::kZstd);
  std::string bytes = slurp(file);
  const std::size_t footer = bytes.size() - kMagic.size() - 29;
  for (std::size_t k = footer + 9; k < footer + 29; ++k) bytes[k] = 0;
  spit(file, bytes);
  const Reader reader(file);
  EXPECT_FALSE(reader.indexed());
  EXPECT_EQ(reader.channels().size(), 2u);
  EXPECT_EQ(reader.statistics().message_count, 200u);
  EXPECT_EQ(reader.attachments().size(), 1u);
  EXPECT_EQ(reader.metadata().size(), 1u);
  int n = 0;
  reader.forEachMessage([&](const MessageView& m, const Reader::Location& at) {
    EXPECT_EQ(reader.messageData(at), std::string(m.data));
    ++n;
  });
  EXPECT_EQ(n, 200);
  EXPECT_NO_THROW(reader.verifyDataCrc());
}

TEST(Mcap, AWriterThatIsNotClosedLeavesNothing) {
  const fs::path file = scratch("unclosed");
  fs::remove(file);
  {
    Writer writer(file);
    writer.write(writer.addChannel(0, "/a", "json"), 1, 1, "{}");
  }
  EXPECT_FALSE(fs::exists(file));
  for (const auto& entry : fs::directory_iterator(file.parent_path())) {
    EXPECT_EQ(entry.path().filename().string().find(".spir_mcap_unclosed"), std::string::npos)
        << entry.path();
  }
  EXPECT_THROW(Writer("/nonexistent-folder/x.mcap"), std::runtime_error);
  Writer writer(scratch("bad_ids"));
  EXPECT_THROW(writer.addChannel(3, "/a", "json"), std::invalid_argument);
  EXPECT_THROW(writer.write(0, 1, 1, "{}"), std::invalid_argument);
}

// --- Hostile files: each refused with the offset of the record at fault.

std::string errorOf(const fs::path& file, ReaderLimits limits = {}) {
  try {
    const Reader reader(file, limits);
    reader.forEachMessage([](const MessageView&, const Reader::Location&) {});
  } catch (const McapError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(McapHostile, TruncatedFilesAreRefusedAtEveryLength) {
  const std::string bytes = slurp(writeSample("truncate_source", Compression::kLz4));
  const fs::path file = scratch("truncated");
  for (std::size_t n : {std::size_t{0}, std::size_t{7}, std::size_t{8}, std::size_t{40},
                        bytes.size() / 3, bytes.size() / 2, bytes.size() - 9, bytes.size() - 1}) {
    spit(file, bytes.substr(0, n));
    const std::string error = errorOf(file);
    EXPECT_NE(error, "(no error)") << n << " bytes";
    EXPECT_NE(error.find("offset"), std::string::npos) << error;
  }
  spit(file, "not an MCAP file at all, just text that goes on for a while ......");
  EXPECT_NE(errorOf(file).find("not an MCAP file"), std::string::npos);
}

TEST(McapHostile, BadCrcsAreFound) {
  const fs::path source = writeSample("crc_source", Compression::kNone);
  const std::string bytes = slurp(source);
  const Reader intact(source);
  const ChunkIndex chunk = intact.chunks()[1];

  std::string bad_chunk = bytes;
  bad_chunk[chunk.chunk_start_offset + chunk.chunk_length - 20] ^= 0x01;
  const fs::path file = scratch("bad_crc");
  spit(file, bad_chunk);
  const std::string error = errorOf(file);
  EXPECT_NE(error.find("CRC32 does not match"), std::string::npos) << error;
  EXPECT_NE(error.find("offset " + std::to_string(chunk.chunk_start_offset) + " (chunk)"),
            std::string::npos)
      << error;
  EXPECT_THROW(Reader(file).verifyDataCrc(), McapError);

  std::string bad_summary = bytes;
  bad_summary[bytes.size() - kMagic.size() - 29 - 20] ^= 0x01;  // inside the summary offsets
  spit(file, bad_summary);
  EXPECT_NE(errorOf(file).find("summary's CRC32"), std::string::npos);
}

// Record lengths and sizes that no real file has, each checked before use:
// files put together byte by byte.
struct Crafted {
  std::string out;
  void u8(unsigned v) { out.push_back(static_cast<char>(v)); }
  void le(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
  }
  void str(const std::string& s) {
    le(s.size(), 4);
    out += s;
  }
  void record(unsigned opcode, const std::string& content) {
    u8(opcode);
    le(content.size(), 8);
    out += content;
  }
};

std::string body(const std::function<void(Crafted&)>& fill) {
  Crafted inner;
  fill(inner);
  return inner.out;
}

// Magic, header, the given data records, Data End, a footer without summary.
fs::path craftedFile(const std::string& name, const std::string& data_records) {
  Crafted c;
  c.out.assign(kMagic);
  c.record(0x01, body([](Crafted& h) {
             h.str("ros2");
             h.str("crafted");
           }));
  c.out += data_records;
  c.record(0x0F, std::string(4, '\0'));
  c.record(0x02, std::string(20, '\0'));
  c.out += kMagic;
  const fs::path path = scratch("crafted_" + name);
  spit(path, c.out);
  return path;
}

std::string chunk(std::uint64_t uncompressed_size, const std::string& compression,
                  const std::string& records) {
  return body([&](Crafted& c) {
    c.le(0, 8);
    c.le(0, 8);
    c.le(uncompressed_size, 8);
    c.le(0, 4);
    c.str(compression);
    c.le(records.size(), 8);
    c.out += records;
  });
}

TEST(McapCrafted, AChunkClaiming100GBIsRefusedBeforeAnyAllocation) {
  Crafted r;
  r.record(0x06, chunk(100ull << 30, "zstd", std::string(64, 'x')));
  const std::string error = errorOf(craftedFile("huge_chunk", r.out));
  EXPECT_NE(error.find("claims 107374182400 bytes uncompressed, over the"), std::string::npos)
      << error;
  EXPECT_NE(error.find("offset 36 (chunk)"), std::string::npos) << error;  // after magic and header
}

// Within the limit, but more than the compressed bytes can hold: refused
// before the buffer is allocated.
TEST(McapCrafted, AChunkClaimingMoreThanItsBytesCanHoldIsRefused) {
  Crafted lz4;
  lz4.record(0x06, chunk(500u << 20, "lz4", std::string(64, 'x')));
  EXPECT_NE(errorOf(craftedFile("lz4_claim", lz4.out))
                .find("64 compressed bytes cannot hold the 524288000"),
            std::string::npos);
  // A zstd chunk whose record says 1000 bytes where its frame says otherwise.
  const fs::path file = scratch("zstd_claim");
  {
    Writer writer(file);
    writer.write(writer.addChannel(0, "/a", "json"), 1, 1, "{}");
    writer.close();
  }
  std::string bytes = slurp(file);
  const std::uint64_t at = Reader(file).chunks()[0].chunk_start_offset + 9 + 16;
  const std::uint64_t real = static_cast<unsigned char>(bytes[at]);
  bytes[at] = static_cast<char>(0xe8);  // 1000 = 0x03e8
  bytes[at + 1] = 0x03;
  spit(file, bytes);
  EXPECT_NE(errorOf(file).find("the frames hold " + std::to_string(real) +
                               " bytes where the chunk declares 1000"),
            std::string::npos)
      << errorOf(file);
}

TEST(McapCrafted, ARecordLengthPastTheEndIsRefused) {
  Crafted r;
  r.u8(0x05);
  r.le(1ull << 40, 8);
  r.out += "short";
  const std::string error = errorOf(craftedFile("long_record", r.out));
  EXPECT_NE(error.find("runs past the end"), std::string::npos) << error;
  EXPECT_NE(error.find("offset 36 (message)"), std::string::npos) << error;
}

TEST(McapCrafted, AChannelWithoutItsSchemaAndAMessageWithoutItsChannelAreRefused) {
  Crafted r;
  r.record(0x04, body([](Crafted& c) {
             c.le(1, 2);
             c.le(9, 2);  // schema 9: never defined
             c.str("/odom");
             c.str("cdr");
             c.le(0, 4);
           }));
  EXPECT_NE(
      errorOf(craftedFile("orphan_channel", r.out)).find("names schema 9, which no schema record"),
      std::string::npos);

  Crafted m;
  m.record(0x05, body([](Crafted& c) {
             c.le(4, 2);  // channel 4: never defined
             c.le(0, 4);
             c.le(1, 8);
             c.le(1, 8);
             c.out += "data";
           }));
  EXPECT_NE(
      errorOf(craftedFile("orphan_message", m.out)).find("channel 4, which no channel record"),
      std::string::npos);
}

TEST(McapCrafted, CorruptCompressedDataAndNonUtf8StringsAreRefused) {
  Crafted lz4;
  lz4.record(0x06, chunk(100, "lz4", "this is not an lz4 frame"));
  EXPECT_NE(errorOf(craftedFile("bad_lz4", lz4.out)).find("lz4:"), std::string::npos);
  Crafted zstd;
  zstd.record(0x06, chunk(100, "zstd", std::string("\x28\xb5\x2f\xfd garbage", 12)));
  EXPECT_NE(errorOf(craftedFile("bad_zstd", zstd.out)).find("zstd:"), std::string::npos);
  Crafted other;
  other.record(0x06, chunk(4, "brotli", "abcd"));
  EXPECT_NE(
      errorOf(craftedFile("unknown_compression", other.out)).find("unknown compression 'brotli'"),
      std::string::npos);
  Crafted text;
  text.record(0x03, body([](Crafted& c) {
                c.le(1, 2);
                c.str("bad\xff\xfename");
                c.str("ros2msg");
                c.le(0, 4);
              }));
  EXPECT_NE(errorOf(craftedFile("bad_utf8", text.out)).find("not well-formed UTF-8"),
            std::string::npos);
}

TEST(McapCrafted, TheLimitsBoundRecordsAndChunks) {
  Crafted r;
  r.record(0x06, chunk(1 << 20, "", std::string(1 << 20, 'x')));
  ReaderLimits limits;
  limits.max_chunk_bytes = 1 << 19;
  EXPECT_NE(errorOf(craftedFile("limit_chunk", r.out), limits).find("over the 524288-byte limit"),
            std::string::npos);
  limits = {};
  limits.max_record_bytes = 1 << 10;
  EXPECT_NE(errorOf(craftedFile("limit_record", r.out), limits).find("over the 1024-byte limit"),
            std::string::npos);
}

}  // namespace
}  // namespace spir::mcap
