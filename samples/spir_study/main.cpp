// spir_study: the paper's experiment (docs/study.md). Each trial drives the
// simulated robot once round the driving-school course, the operator's
// commands crossing the modelled uplink and the view as the condition
// prescribes (A front camera, B existing SPIR, C SPIR with zoom and lines, D
// C with prediction), in a counterbalanced order.
//
//   spir_study --protocol FILE --out DIR [--threads N]      modelled operators
//   spir_study --protocol person.yaml --out DIR [--joystick N]   a person
//   spir_study --list-inputs                                  joysticks and their axes
//
// Modelled operators are a model of an operator (operator_model.h), for
// testing the harness and comparing displays under stated assumptions; they
// run offscreen, as fast as the machine goes, `--threads` trials at once. A
// person drives in a window with a game controller, joystick or wheel and
// pedals (SDL2; axes mapped in the protocol's `input`) or the keyboard.
//
// Writes DIR/protocol.yaml, order.csv, trials.csv, logs/ (study.h); then
// `spir_stats DIR` and `spir_report DIR`.

#include "person.h"
#include "replay/display.h"
#include "replay/front_view.h"
#include "study/study.h"

#include <CLI/CLI.hpp>
#include <opencv2/highgui.hpp>

#include <chrono>
#include <cstdio>
#include <functional>
#include <optional>
#include <thread>

namespace {

// Prints the devices, then one device's axes for a few seconds, so that a
// protocol's `input` can be written for a wheel or a controller.
int listInputs(int index, double seconds) {
  spir::study::Joysticks joysticks;
  const auto devices = joysticks.list();
  if (devices.empty()) std::printf("no joystick, game controller or wheel attached\n");
  for (const auto& d : devices) {
    std::printf("joystick %d: %s, %d axes, %d buttons\n", d.index, d.name.c_str(), d.axes,
                d.buttons);
  }
  if (devices.empty() || !joysticks.open(index)) return devices.empty() ? 0 : 1;
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    joysticks.update();
    std::printf("axes:");
    for (double a : joysticks.axes()) std::printf(" %+.2f", a);
    std::printf("\n");
    std::fflush(stdout);
    std::this_thread::sleep_for(std::chrono::milliseconds(250));
  }
  return 0;
}

struct CommandLine {
  std::string protocol_file, out, model_render = "320x180";
  int threads = 2;
  int joystick = 0;
  bool list_inputs = false;
  bool force = false;
  std::optional<std::string> operators;
};

void addOptions(CLI::App& app, CommandLine& c) {
  app.add_option("--protocol", c.protocol_file, "study protocol (YAML)");
  app.add_option("--out", c.out, "output folder");
  app.add_flag("--force", c.force, "replace an earlier study at --out (never other files)");
  app.add_option("--threads", c.threads, "modelled trials at once")
      ->capture_default_str()
      ->check(CLI::Range(1, 64));
  app.add_option("--joystick", c.joystick, "SDL joystick to drive with (-1: the keyboard)")
      ->capture_default_str()
      ->check(CLI::Range(-1, 63));
  app.add_option("--operators", c.operators, "override the protocol: model or person")
      ->check(CLI::IsMember({"model", "person"}));
  app.add_option("--model-render", c.model_render,
                 "modelled operators' frames, WxH (sizes on screen refer to the protocol's "
                 "display; smaller is faster)")
      ->capture_default_str();
  app.add_flag("--list-inputs", c.list_inputs, "list joysticks and show one's axes for 10 s");
}

// A person at the controls: the joystick opened (or the keyboard), and a
// factory of their Operator for every subject.
std::function<std::unique_ptr<spir::study::Operator>(int)> personAt(
    const spir::study::Protocol& protocol, int joystick,
    std::optional<spir::study::Joysticks>& joysticks) {
  if (joystick >= 0) {
    joysticks.emplace();
    if (joysticks->open(joystick)) {
      std::printf("input: joystick %d, %s (%d axes)\n", joystick, joysticks->opened().name.c_str(),
                  joysticks->opened().axes);
    } else {
      std::printf("input: no joystick %d; the keyboard drives\n", joystick);
    }
  }
  const int per_subject = protocol.practice_laps + protocol.trials_per_condition *
                                                       static_cast<int>(protocol.conditions.size());
  return [&protocol, &joysticks, per_subject](int) -> std::unique_ptr<spir::study::Operator> {
    return std::make_unique<spir::study::PersonOperator>(
        protocol, joysticks ? &*joysticks : nullptr, per_subject);
  };
}

void printTrial(const spir::study::PlannedTrial&, const spir::study::TrialRow& r) {
  const auto& m = r.outcome.lap;
  std::printf(
      "%s order %d %s%s: %s, lap %.1f s, %.3f m/s, position error mean %.3f m "
      "(sum %.0f m), off road %.1f s (%d), %.1f s wall\n",
      r.subject.c_str(), r.order, r.condition.c_str(), r.practice ? " practice" : "",
      m.completed ? "completed" : "not completed", m.lap_time, m.average_speed,
      m.position_error_mean, m.position_error_sum, m.off_road_time, m.off_road_count,
      r.outcome.wall_seconds);
  std::fflush(stdout);
}

int runStudy(const CommandLine& c) {
  spir::study::Protocol protocol = spir::study::loadProtocol(c.protocol_file);
  if (c.operators) protocol.operators = *c.operators;
  spir::study::StudyOptions options;
  options.out = c.out;
  options.force = c.force;
  options.threads = c.threads;
  if (const std::string why = spir::samples::sizeRefusal(c.model_render, options.model_render_width,
                                                         options.model_render_height);
      !why.empty()) {
    std::fprintf(stderr, "spir_study: --model-render '%s': %s\n", c.model_render.c_str(),
                 why.c_str());
    return 2;
  }
  std::optional<spir::study::Joysticks> joysticks;
  if (const std::string why =
          spir::samples::displayRefusal("modelled operators (--operators model) need none");
      protocol.operators == "person" && !why.empty()) {
    std::fprintf(stderr, "spir_study: a person drives in a window: %s\n", why.c_str());
    return 2;
  }
  if (protocol.operators == "person") {
    options.person = personAt(protocol, c.joystick, joysticks);
    options.questionnaire = [&protocol, &joysticks](const spir::study::PlannedTrial& trial) {
      return spir::study::askQuestionnaires(trial, protocol, joysticks ? &*joysticks : nullptr);
    };
  } else {
    std::printf("modelled operators: a model of an operator, not people (docs/study.md)\n");
  }
  options.on_trial = printTrial;
  if (const std::string why = spir::study::studyBudgetRefusal(protocol); !why.empty()) {
    std::fprintf(stderr, "spir_study: %s\n", why.c_str());
    return 2;
  }
  std::printf("spir_study: %s\n", spir::study::describeWorkload(protocol).c_str());
  const auto rows = spir::study::runStudy(protocol, options);
  if (protocol.operators == "person") cv::destroyAllWindows();
  std::printf("spir_study: %zu trials in %s (next: spir_stats %s; spir_report %s)\n", rows.size(),
              c.out.c_str(), c.out.c_str(), c.out.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"spir_study: the paper's experiment, with modelled operators or a person"};
  CommandLine c;
  addOptions(app, c);
  CLI11_PARSE(app, argc, argv);
  try {
    if (c.list_inputs) return listInputs(std::max(0, c.joystick), 10.0);
    if (c.protocol_file.empty() || c.out.empty()) {
      std::fprintf(stderr, "spir_study: --protocol and --out are required\n");
      return 2;
    }
    return runStudy(c);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "spir_study: %s\n", e.what());
    return 1;
  }
}
