// spir_soak: drives the simulated robot lap after lap through a faulty link
// into the engine, with hostile messages mixed in, and watches resident
// memory and frame times (samples/replay/soak.h). Exits 1 when memory grows
// after the stores have filled, 0 otherwise.
//
//   spir_soak --duration 3600 --out soak.csv            # an hour of robot time
//   spir_soak --wall 60 --max-records 100               # CI's short run
#include "replay/soak.h"

#include <spir/engine/config.h>
#include <spir/log/link_scenario.h>
#include <spir/util/file.h>

#include <CLI/CLI.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

namespace {

struct Arguments {
  spir::samples::SoakOptions soak;
  std::string out;
  std::string link;
};

void addOptions(CLI::App& app, Arguments& a) {
  spir::samples::SoakOptions& o = a.soak;
  app.add_option("--duration", o.duration, "s of robot time to drive, (0, 1e7]")
      ->capture_default_str();
  app.add_option("--wall", o.wall_limit, "stop after this many s of wall time (0: none)");
  app.add_option("--speedup", o.speedup,
                 "at most this multiple of real time (0: as fast as it goes)");
  app.add_option("--fps", o.fps, "display frames per s of robot time, [1, 1000]")
      ->capture_default_str();
  app.add_option("--width", o.width, "display width, [16, 4096]")->capture_default_str();
  app.add_option("--height", o.height, "display height, [16, 4096]")->capture_default_str();
  app.add_option("--max-records", o.max_records, "the record store's count bound")
      ->capture_default_str();
  app.add_option("--sample-every", o.sample_every, "s of robot time between samples")
      ->capture_default_str();
  app.add_option("--link", a.link,
                 "a link scenario YAML instead of the soak's own (docs/link-faults.md)")
      ->check(CLI::ExistingFile);
  app.add_option("--out", a.out, "CSV of the samples");
}

// Each sample as a CSV row (when --out is given) and a progress line. The
// rows go to a temporary file beside --out as they come (a long run can be
// watched there), every write checked; finish() renames it into place.
class SampleWriter {
 public:
  explicit SampleWriter(const std::string& out) : out_(out) {
    if (out.empty()) return;
    std::error_code error;
    const std::filesystem::file_status status = std::filesystem::status(out, error);
    if (std::filesystem::exists(status) && !std::filesystem::is_regular_file(status)) {
      throw std::runtime_error("--out " + out + ": cannot write (not a regular file)");
    }
    temporary_ = spir::temporaryBeside(out_);
    csv_.open(temporary_);
    csv_ << "robot_s,wall_s,rss_mib,frames,window_p99_ms,records,record_bytes,cache_bytes,poses,"
            "rejected\n";
    check();
  }
  SampleWriter(const SampleWriter&) = delete;
  SampleWriter& operator=(const SampleWriter&) = delete;
  ~SampleWriter() {
    if (!temporary_.empty()) {
      std::error_code ignored;
      std::filesystem::remove(temporary_, ignored);
    }
  }

  void operator()(const spir::samples::SoakSample& s) {
    if (csv_.is_open()) {
      csv_ << s.robot_s << ',' << s.wall_s << ',' << s.rss_mib << ',' << s.frames << ','
           << s.window_p99_ms << ',' << s.records << ',' << s.record_bytes << ',' << s.cache_bytes
           << ',' << s.poses << ',' << s.rejected << '\n';
      check();
    }
    std::fprintf(stderr,
                 "spir_soak: %8.0f s robot, %6.0f s wall, RSS %7.1f MiB, %zu records, p99 %.2f "
                 "ms\r",
                 s.robot_s, s.wall_s, s.rss_mib, s.records, s.window_p99_ms);
  }

  /// The CSV whole at --out; throws std::runtime_error when it cannot be.
  void finish() {
    if (temporary_.empty()) return;
    csv_.close();
    if (!csv_) throw std::runtime_error("--out " + out_ + ": cannot write (closing it failed)");
    spir::replaceOutput(temporary_, out_);
    temporary_.clear();
  }

 private:
  void check() {
    csv_.flush();
    if (!csv_) throw std::runtime_error("--out " + out_ + ": cannot write (the disk full?)");
  }

  std::string out_;
  std::filesystem::path temporary_;
  std::ofstream csv_;
};

// The report, and the exit code: 0 when memory stayed flat after warm-up.
int report(const spir::samples::SoakReport& r, const spir::samples::SoakOptions& o) {
  std::printf("spir_soak: %.0f s of robot time in %.0f s (%.1fx real time), %llu frames at %dx%d\n",
              r.robot_s, r.wall_s, r.robot_s / r.wall_s, static_cast<unsigned long long>(r.frames),
              o.width, o.height);
  std::printf("spir_soak: frame ms p50 %.2f p99 %.2f max %.2f\n", r.p50_ms, r.p99_ms, r.max_ms);
  std::printf(
      "spir_soak: rejected %llu images, %llu states, %llu commands; %llu clock jumps followed\n",
      static_cast<unsigned long long>(r.images_rejected),
      static_cast<unsigned long long>(r.states_rejected),
      static_cast<unsigned long long>(r.commands_rejected),
      static_cast<unsigned long long>(r.clock_jumps));
  if (r.samples.empty() || r.rss_warm_mib == 0.0) {
    std::printf(
        "spir_soak: FAIL: the record store never filled (%zu of %zu records); run longer "
        "or lower --max-records\n",
        r.samples.empty() ? std::size_t{0} : r.samples.back().records, o.max_records);
    return 1;
  }
  std::printf(
      "spir_soak: RSS at start %.1f MiB, after warm-up (%.0f s) %.1f MiB, at end %.1f MiB: %s\n",
      r.samples.front().rss_mib, r.samples[r.warm_sample].robot_s, r.rss_warm_mib, r.rss_end_mib,
      r.flat ? "flat" : "GROWING");
  std::printf("spir_soak: %s\n", r.flat ? "PASS" : "FAIL: memory grew after warm-up");
  return r.flat ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"spir_soak: the engine under faults for a long run; memory must stay flat"};
  Arguments a;
  addOptions(app, a);
  CLI11_PARSE(app, argc, argv);
  try {
    if (!a.link.empty()) a.soak.link = spir::loadLinkScenario(a.link);
    SampleWriter writer(a.out);
    const spir::samples::SoakReport r = spir::samples::runSoak(
        a.soak, [&writer](const spir::samples::SoakSample& s) { writer(s); });
    std::fprintf(stderr, "\n");
    writer.finish();
    return report(r, a.soak);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "spir_soak: %s\n", e.what());
    return 2;
  }
}
