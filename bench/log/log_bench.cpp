// Session logs: reading throughput and the time to the first replayed frame,
// an MCAP session against the directory format holding the same session.
//
// The session is written once per run into the temporary folder, both ways:
// 50 Hz poses and 10 Hz images of 100 kB (the first a real 640x480 JPEG, the
// rest incompressible bytes of a JPEG's size, so that zstd finds in them
// what it finds in JPEGs: nothing), SPIR_BENCH_LOG_MB megabytes in all
// (default 1024; the CTest smoke run uses 8). The files are read warm (the
// page cache holds them after writing): what is measured is spir's reading,
// not the disk.
//
//   time to first frame: the log opened and indexed (readLog / readMcapLog)
//     and the first image's JPEG read and decoded;
//   throughput: every message (MCAP) or every file (directory) read.
#include <spir/engine/jpeg.h>
#include <spir/log/log.h>
#include <spir/log/mcap.h>
#include <spir/log/mcap_log.h>

#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <random>

namespace {

namespace fs = std::filesystem;
using namespace spir;

constexpr std::size_t kImageBytes = 100 * 1000;

struct Session {
  fs::path mcap, dir;
  std::uint64_t mcap_bytes = 0, dir_bytes = 0;
  std::size_t images = 0;
};

std::size_t sessionMegabytes() {
  const char* text = std::getenv("SPIR_BENCH_LOG_MB");
  const long mb = text ? std::strtol(text, nullptr, 10) : 1024;
  return static_cast<std::size_t>(mb > 0 ? mb : 1024);
}

template <class Writer>
void writeSession(Writer& out, std::size_t images) {
  cv::Mat card(480, 640, CV_8UC3);
  cv::randu(card, 0, 255);
  const std::vector<std::uint8_t> first = encodeJpeg(card, 80);
  std::mt19937 random(7);
  std::vector<std::uint8_t> bytes(kImageBytes);
  for (std::size_t i = 0; i < images * 5; ++i) {
    RobotState s;
    s.stamp = robotTime(0.02 * static_cast<double>(i));
    s.world_T_robot.translation().x() = 0.02 * static_cast<double>(i);
    s.speed = 1.0;
    out.addPose(s);
    if (i % 5 != 0) continue;
    for (auto& b : bytes) b = static_cast<std::uint8_t>(random());
    out.addImage(s.stamp, i == 0 ? first : bytes, s.world_T_robot);
  }
  out.close();
}

const Session& session() {
  static const Session s = [] {
    Session made;
    const fs::path base =
        fs::temp_directory_path() / ("spir_log_bench_" + std::to_string(::getpid()));
    fs::create_directories(base);
    made.mcap = base / "session.mcap";
    made.dir = base / "session";
    made.images = sessionMegabytes() * 1000 * 1000 / kImageBytes;
    const CameraModel camera = CameraModel::fromVerticalFov(640, 480, 0.8);
    {
      McapLogWriter out(made.mcap, defaultRobotDescription(), camera, "bench");
      writeSession(out, made.images);
    }
    {
      LogWriter out(made.dir, defaultRobotDescription(), camera, "bench");
      writeSession(out, made.images);
    }
    made.mcap_bytes = fs::file_size(made.mcap);
    for (const auto& entry : fs::recursive_directory_iterator(made.dir)) {
      if (entry.is_regular_file()) made.dir_bytes += entry.file_size();
    }
    std::atexit([] {
      fs::remove_all(fs::temp_directory_path() / ("spir_log_bench_" + std::to_string(::getpid())));
    });
    return made;
  }();
  return s;
}

void firstFrame(benchmark::State& state, const fs::path& log_path, std::uint64_t bytes) {
  for (auto _ : state) {
    const Log log = readLog(log_path);
    const JpegDecodeResult decoded = decodeJpeg(readImageBytes(log.images.at(0)), JpegLimits{});
    if (!decoded.ok()) state.SkipWithError("the first image does not decode");
    benchmark::DoNotOptimize(decoded);
  }
  state.counters["file_MB"] = static_cast<double>(bytes) / 1e6;
  state.counters["images"] = static_cast<double>(session().images);
}

void BM_TimeToFirstFrameMcap(benchmark::State& state) {
  firstFrame(state, session().mcap, session().mcap_bytes);
}

void BM_TimeToFirstFrameDirectory(benchmark::State& state) {
  firstFrame(state, session().dir, session().dir_bytes);
}

void BM_ReadAllMcap(benchmark::State& state) {
  for (auto _ : state) {
    const mcap::Reader reader(session().mcap);
    std::uint64_t seen = 0;
    reader.forEachMessage(
        [&](const mcap::MessageView& m, const mcap::Reader::Location&) { seen += m.data.size(); });
    benchmark::DoNotOptimize(seen);
  }
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(session().mcap_bytes));
}

void BM_ReadAllDirectory(benchmark::State& state) {
  for (auto _ : state) {
    const Log log = readLog(session().dir);
    std::uint64_t seen = 0;
    for (const LogImage& image : log.images) seen += readImageBytes(image).size();
    benchmark::DoNotOptimize(seen);
  }
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(session().dir_bytes));
}

BENCHMARK(BM_TimeToFirstFrameMcap)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TimeToFirstFrameDirectory)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ReadAllMcap)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ReadAllDirectory)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
