// The MCAP reader (spir/log/mcap.h) and the session reader above it
// (spir/log/mcap_log.h). The first byte picks the input's use: even, the rest
// is a whole file; odd, the rest overwrites bytes of a valid session (a
// template written once: chunks, indexes, summary, attachments, ROS 2 and
// JSON channels), eight bytes at a time as (offset, value) pairs, so the
// fuzzer reaches past the magic and the CRCs. The file is opened, every
// message read in order and again by its location, every attachment read,
// the data CRC checked, and the file read as a session. Properties: a
// refusal is McapError (its offset inside the file), LogError or InputError,
// nothing else escapes, and what the reader accepted it reads again the same.
#include "fuzz_support.h"

#include <spir/log/mcap.h>
#include <spir/log/mcap_log.h>

#include <fstream>
#include <sstream>

namespace {

namespace fs = std::filesystem;
using namespace spir;

fs::path templatePath() {
  return fuzz::scratchDir() / "template.mcap";
}

std::string& templateBytes() {
  static std::string bytes;
  return bytes;
}

void writeTemplate() {
  McapLogOptions options;
  options.compression = mcap::Compression::kLz4;
  McapLogWriter writer(templatePath(), defaultRobotDescription(),
                       CameraModel::fromVerticalFov(32, 24, 1.0), "fuzz template", Seconds(0.5),
                       options);
  for (int i = 0; i < 3; ++i) {
    RobotState state;
    state.stamp = robotTime(1.0 + 0.1 * i);
    state.world_T_robot.translation().x() = 0.1 * i;
    state.speed = 1.0;
    writer.addPose(state);
    writer.addImage(state.stamp, fuzz::smallJpeg(), state.world_T_robot);
    writer.addCommand({stationTime(1.0 + 0.1 * i), 1.0, 0.05 * i});
  }
  writer.setCentreLine({{0.0, 0.0}, {1.0, 0.0}});
  writer.close();
  std::ifstream in(templatePath(), std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  templateBytes() = text.str();
}

void readEverything(const fs::path& file) {
  mcap::ReaderLimits limits;
  limits.max_chunk_bytes = 4 << 20;
  limits.max_record_bytes = 4 << 20;
  limits.max_summary_bytes = 1 << 20;
  std::uint64_t size = 0;
  try {
    const mcap::Reader reader(file, limits);
    size = reader.fileSize();
    std::vector<std::pair<mcap::Reader::Location, std::string>> seen;
    reader.forEachMessage([&](const mcap::MessageView& m, const mcap::Reader::Location& at) {
      if (seen.size() < 64) seen.emplace_back(at, std::string(m.data));
    });
    for (const auto& [at, data] : seen) {
      if (reader.messageData(at) != data)
        fuzz::fail("a message read again by its location differs");
    }
    for (const mcap::AttachmentIndex& a : reader.attachments()) reader.readAttachment(a);
    reader.verifyDataCrc();
  } catch (const mcap::McapError& e) {
    if (size > 0 && e.offset() > size)
      fuzz::fail(std::string("an offset past the file: ") + e.what());
  } catch (const InputError&) {
  }
  try {
    const Log log = readMcapLog(file);
    for (const LogImage& image : log.images) readImageBytes(image);
  } catch (const InputError&) {  // McapError and LogError among them
  }
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  writeTemplate();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  std::string bytes;
  if ((data[0] & 1) == 0) {
    bytes.assign(reinterpret_cast<const char*>(data + 1), size - 1);
  } else {
    bytes = templateBytes();
    for (std::size_t i = 1; i + 8 <= size; i += 8) {
      std::uint32_t offset = 0;
      std::memcpy(&offset, data + i, 4);
      const std::size_t at = offset % bytes.size();
      for (std::size_t k = 0; k < 4 && at + k < bytes.size(); ++k) {
        bytes[at + k] = static_cast<char>(data[i + 4 + k]);
      }
    }
  }
  const fs::path file = fuzz::scratchDir() / "input.mcap";
  fuzz::writeFile(file, bytes);
  readEverything(file);
  return 0;
}
