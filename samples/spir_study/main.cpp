// spir_study: run a study protocol (samples/spir_study/*.yaml).
#include "study.h"

#include <CLI/CLI.hpp>

#include <cstdio>

int main(int argc, char** argv) {
  CLI::App app{"spir_study: the paper's experiment, with modelled operators or a person"};
  std::string protocol_file;
  std::string out;
  int threads = 2;
  app.add_option("--protocol", protocol_file, "study protocol (YAML)")->required();
  app.add_option("--out", out, "output folder")->required();
  app.add_option("--threads", threads, "modelled trials at once")->check(CLI::Range(1, 64));
  CLI11_PARSE(app, argc, argv);
  try {
    const spir::study::Protocol protocol = spir::study::loadProtocol(protocol_file);
    spir::study::StudyOptions options;
    options.out = out;
    options.threads = threads;
    options.on_trial = [](const spir::study::PlannedTrial&, const spir::study::TrialRow& r) {
      const auto& m = r.outcome.lap;
      std::printf("%s order %d %s: %s lap %.1f s, %.3f m/s, error mean %.3f m, off road %.1f s "
                  "(%d), %.1f s wall\n",
                  r.subject.c_str(), r.order, r.condition.c_str(),
                  m.completed ? "done" : "NOT DONE", m.lap_time, m.average_speed,
                  m.position_error_mean, m.off_road_time, m.off_road_count,
                  r.outcome.wall_seconds);
      std::fflush(stdout);
    };
    spir::study::runStudy(protocol, options);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "spir_study: %s\n", e.what());
    return 1;
  }
  return 0;
}
