// The study harness: protocols and their order, the lap measures against
// laps whose answers are known, modelled operators' perception, and short
// trials and studies end to end (the modelled operators are models, see
// operator_model.h).

#include "study/study.h"
#include <spir/log/log.h>
#include "sim/course.h"
#include "sim/simulator.h"
#include "study/analysis.h"
#include "study/operator_model.h"
#include "study/protocol.h"
#include "test_support.h"

#include <spir/util/file.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <system_error>
#include <vector>

namespace {

namespace fs = std::filesystem;
using namespace spir::study;

// The folders scratch() made, removed when the test process ends (they
// used to be left in the temporary directory, a dozen per run).
struct ScratchFolders {
  std::vector<fs::path> made;
  ~ScratchFolders() {
    std::error_code ignored;
    for (const fs::path& dir : made) fs::remove_all(dir, ignored);
  }
};

fs::path scratch(const std::string& name) {
  static ScratchFolders folders;
  const fs::path dir = spir::test::scratchPath("spir_study_test_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  folders.made.push_back(dir);
  return dir;
}

TEST(Protocol, ParsesEveryKeyAndReadsItsOwnYamlBack) {
  const Protocol p = parseProtocol(R"(
name: pilot
seed: 42
operators: person
subjects: 6
conditions: [C, A, B]
trials_per_condition: 3
practice_laps: 2
time_limit: 600
front_link: paper-front
spir_link: ideal
display: {width: 800, height: 600, rate: 25}
log_images: false
input: {steering_axis: 0, throttle_axis: 2, brake_axis: 3, pedals: true, deadzone: 0.1}
)");
  EXPECT_EQ(p.name, "pilot");
  EXPECT_EQ(p.seed, 42u);
  EXPECT_EQ(p.operators, "person");
  EXPECT_EQ(p.subjects, 6);
  ASSERT_EQ(p.conditions.size(), 3u);
  EXPECT_EQ(p.conditions[0], Condition::kSpir);
  EXPECT_EQ(p.trials_per_condition, 3);
  EXPECT_EQ(p.spir_link, "ideal");
  EXPECT_EQ(p.display_width, 800);
  EXPECT_EQ(p.display_rate, 25.0);
  EXPECT_FALSE(p.log_images);
  EXPECT_EQ(p.input.brake_axis, 3);
  EXPECT_TRUE(p.input.pedals);
  const Protocol q = parseProtocol(toYaml(p));
  EXPECT_EQ(toYaml(q), toYaml(p));
  EXPECT_EQ(q.input.deadzone, 0.1);
}

TEST(Protocol, RefusesWhatItDoesNotKnowNamingTheKey) {
  const auto refuses = [](const std::string& text, const std::string& says) {
    try {
      parseProtocol(text);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
    }
  };
  refuses("subjects: 0", "subjects: must lie in [1, 1000]");
  refuses("subject: 8", "subject: unknown key");
  refuses("conditions: [A, E]", "unknown condition 'E'");
  refuses("conditions: [A, A]", "a condition repeats");
  refuses("spir_link: dialup", "unknown link preset 'dialup'");
  refuses("time_limit: .nan", "time_limit: must lie in");
  refuses("operators: robot", "operators: must be 'model' or 'person'");
  refuses("display: {width: 10}", "display.width");
  refuses("input: {axis: 1}", "input.axis: unknown key");
  refuses("seed: [1", "YAML syntax error at line 1");
  refuses("subjects: 2\nsubjects: 3", "protocol: subjects: key given twice");
  refuses("display: {width: 640, width: 800}", "protocol: display.width: key given twice");
  refuses("name: \"a\\x1fb\"", "name: must be 1 to 100 bytes of UTF-8 text");  // found by fuzzing
}

// The study's size is budgeted before a trial is planned: 1000 subjects x 4
// conditions x 100 trials at 7200 s each (400 000 trials, 800 000 h) used to
// be accepted without a word. Each refusal names the keys to lower; a study
// within the budget says its workload before it starts.
TEST(Protocol, AStudyBeyondItsBudgetIsRefusedBeforeItIsPlanned) {
  const auto refusal = [](const std::string& text) {
    try {
      parseProtocol(text);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  EXPECT_NE(refusal("subjects: 1000\ntrials_per_condition: 100\ntime_limit: 7200")
                .find("= 400000 trials, beyond the budget of 20000: lower subjects or "
                      "trials_per_condition"),
            std::string::npos)
      << refusal("subjects: 1000\ntrials_per_condition: 100");
  // 20 000 trials x 900 s is 5000 h of robot time.
  EXPECT_NE(refusal("subjects: 1000\ntrials_per_condition: 5")
                .find("20000 trials x time_limit 900 s = up to 5000.0 h of robot time, beyond "
                      "the budget of 1000.0 h"),
            std::string::npos)
      << refusal("subjects: 1000\ntrials_per_condition: 5");
  // A person drives 4 x 10 + 2 laps of up to 900 s: 10.5 h in one session.
  EXPECT_NE(refusal("operators: person\ntrials_per_condition: 10\npractice_laps: 2")
                .find("a person's session of 42 trials x time_limit 900 s = up to 10.5 h, "
                      "beyond 4.0 h"),
            std::string::npos)
      << refusal("operators: person\ntrials_per_condition: 10\npractice_laps: 2");
  // The same as modelled operators is within budget, and the library entry
  // point holds a protocol changed after parsing to the same rule.
  Protocol p = parseProtocol("trials_per_condition: 10\npractice_laps: 2");
  EXPECT_EQ(plannedTrialCount(p), 8 * 42);
  EXPECT_EQ(describeWorkload(p),
            "336 trials (8 subjects x (2 practice + 4 conditions x 10)); each lap ends by "
            "time_limit 900 s: at most 84.0 h of robot time, 10.5 h per subject");
  EXPECT_TRUE(studyBudgetRefusal(p).empty());
  p.operators = "person";
  EXPECT_FALSE(studyBudgetRefusal(p).empty());
  StudyOptions options;
  options.out = scratch("budget");
  fs::remove_all(options.out);
  options.person = [](int) -> std::unique_ptr<Operator> { return nullptr; };
  EXPECT_THROW(runStudy(p, options), std::invalid_argument);
  EXPECT_FALSE(std::filesystem::exists(options.out)) << "refused before anything was written";
}

// Williams' design: each condition once per row and column, and each
// ordered pair of neighbours once over the square (twice with the mirror
// for odd sizes, once in each direction).
TEST(Protocol, LatinSquaresAreBalanced) {
  for (int k = 1; k <= 6; ++k) {
    const auto rows = balancedLatinSquare(k);
    ASSERT_EQ(rows.size(), static_cast<std::size_t>(k % 2 ? 2 * k : k)) << k;
    std::map<std::pair<int, int>, int> neighbours;
    for (const auto& row : rows) {
      ASSERT_EQ(std::set<int>(row.begin(), row.end()).size(), static_cast<std::size_t>(k));
      for (int j = 0; j + 1 < k; ++j) ++neighbours[{row[j], row[j + 1]}];
    }
    for (int col = 0; col < k; ++col) {
      std::set<int> seen;
      for (int r = 0; r < k; ++r) seen.insert(rows[r][col]);
      EXPECT_EQ(seen.size(), static_cast<std::size_t>(k)) << "k " << k << " column " << col;
    }
    for (int a = 0; a < k; ++a) {
      for (int b = 0; b < k; ++b) {
        if (a != b) {
          EXPECT_EQ((neighbours[{a, b}]), k % 2 ? 2 : 1) << k << ": " << a << b;
        }
      }
    }
  }
  EXPECT_EQ(balancedLatinSquare(4)[0], (std::vector<int>{0, 1, 3, 2}));
}

TEST(Protocol, PlanRunsPracticeFirstAndEachConditionTrialsTimes) {
  Protocol p;
  p.subjects = 5;
  p.trials_per_condition = 2;
  p.practice_laps = 1;
  const auto plan = planStudy(p);
  ASSERT_EQ(plan.size(), 5u * 9u);
  std::set<std::uint64_t> seeds;
  for (int s = 0; s < 5; ++s) {
    const auto row = balancedLatinSquare(4)[s % 4];
    std::map<Condition, int> count;
    for (int i = 0; i < 9; ++i) {
      const PlannedTrial& t = plan[s * 9 + i];
      EXPECT_EQ(t.subject, s);
      EXPECT_EQ(t.order, i + 1);
      EXPECT_EQ(t.practice, i == 0);
      EXPECT_EQ(t.condition, p.conditions[row[(i == 0 ? 0 : i - 1) % 4]]);
      if (!t.practice) {
        EXPECT_EQ(t.repetition, ++count[t.condition]);
      }
      seeds.insert(t.seed);
    }
    for (const auto& [c, n] : count) EXPECT_EQ(n, 2);
  }
  EXPECT_EQ(seeds.size(), plan.size());  // every trial its own seed
}

spir::RobotState stateAt(double t, const Eigen::Vector2d& p, double yaw) {
  spir::RobotState s;
  s.stamp = spir::robotTime(t);
  s.world_T_robot = spir::planarPose(p.x(), p.y(), yaw);
  return s;
}

TEST(Lap, OnTheCentreLineTakesLengthOverSpeedWithNoError) {
  const auto course = spir::samples::Course::drivingSchool();
  LapMeter meter(course, 0.35);
  const double v = 1.0, dt = 0.02;
  for (int n = 0; n < 3; ++n) {  // standing on the line first
    meter.add(stateAt(n * dt, course.poseAt(0).translation().head<2>(), 0), dt);
  }
  double t = 3 * dt;
  for (double s = 0.0; !meter.done() && t < 400.0; t += dt) {
    s += v * dt;
    const auto pose = spir::toPlanar(course.poseAt(s));
    meter.add(stateAt(t, {pose.x, pose.y}, pose.yaw), dt);
  }
  ASSERT_TRUE(meter.done());
  const LapMeasures m = meter.measures();
  // Left the line in the first moving tick; the lap is L / v within a tick.
  EXPECT_NEAR(m.lap_time, course.length() / v, 0.03);
  EXPECT_NEAR(m.average_speed, v, 1e-3);
  EXPECT_NEAR(m.path_speed, v, 0.01);  // chords of the curves
  EXPECT_LT(m.position_error_mean, 0.01);
  EXPECT_EQ(m.off_road_count, 0);
  EXPECT_NEAR(m.samples, course.length() / (v * dt), 2);
}

// The lap ends at the sample that is back at the start, whatever the
// rounding of the progress summed along the way. With an exact comparison of
// the point-by-point progress, a progress one ulp below the course length
// ended the lap one centre-line point late. Here: laps of 400 to 700
// samples, each exactly on the centre line at k * L / N.
TEST(Lap, TheLapEndsAtTheSampleBackAtTheStartWhateverTheRounding) {
  const auto course = spir::samples::Course::drivingSchool();
  const double L = course.length(), dt = 0.02;
  int late = 0;
  for (int n = 400; n <= 700; ++n) {
    LapMeter meter(course, 0.35);
    meter.add(stateAt(0.0, course.poseAt(0).translation().head<2>(), 0), dt);
    int ended_at = -1;
    for (int k = 1; k <= n + 2 && ended_at < 0; ++k) {
      const auto pose = spir::toPlanar(course.poseAt(k * (L / n)));
      meter.add(stateAt(k * dt, {pose.x, pose.y}, pose.yaw), dt);
      if (meter.done()) ended_at = k;
    }
    if (ended_at != n) ++late;
    EXPECT_EQ(ended_at, n) << n << " samples a lap";
    EXPECT_NEAR(meter.measures().lap_time, n * dt, 1e-6) << n << " samples a lap";
  }
  EXPECT_EQ(late, 0);
}

TEST(Lap, AnOffsetPathHasThatErrorAndCountsExcursions) {
  const auto course = spir::samples::Course::drivingSchool();
  LapMeter meter(course, 0.35);
  const double dt = 0.02;
  double t = 0.0;
  for (double s = 0.0; !meter.done() && t < 400.0; t += dt, s += 0.02) {
    const spir::Pose3 pose = course.poseAt(s);
    // 0.5 m left of the line, except 1.8 m (off the road: > 2 - 0.35) over
    // two stretches of 10 m on the first straight.
    const bool off = (s > 20.0 && s < 30.0) || (s > 50.0 && s < 60.0);
    const Eigen::Vector3d left = pose.rotation().col(1);
    const Eigen::Vector3d p = pose.translation() + (off ? 1.8 : 0.5) * left;
    meter.add(stateAt(t, p.head<2>(), spir::toPlanar(pose).yaw), dt);
  }
  ASSERT_TRUE(meter.done());
  const LapMeasures m = meter.measures();
  EXPECT_EQ(m.off_road_count, 2);
  EXPECT_NEAR(m.off_road_time, 20.0, 0.1);  // 20 m at 1 m/s
  const double expected = (0.5 * (course.length() - 20.0) + 1.8 * 20.0) / course.length();
  EXPECT_NEAR(m.position_error_mean, expected, 0.01);
  EXPECT_NEAR(m.position_error_sum, m.position_error_mean * m.samples, 1e-6);
}

TEST(Lap, DrivingBackwardsUndoesProgressAndAShortCutIsNoLap) {
  const auto course = spir::samples::Course::drivingSchool();
  LapMeter meter(course, 0.35);
  double t = 0.0;
  for (double s = 0.0; s < 20.0; s += 0.02, t += 0.02) {
    const auto pose = spir::toPlanar(course.poseAt(s));
    meter.add(stateAt(t, {pose.x, pose.y}, pose.yaw), 0.02);
  }
  EXPECT_NEAR(meter.progress(), 20.0, 0.05);
  for (double s = 20.0; s > -5.0; s -= 0.02, t += 0.02) {  // back over the start line
    const auto pose = spir::toPlanar(course.poseAt(s));
    meter.add(stateAt(t, {pose.x, pose.y}, pose.yaw), 0.02);
  }
  EXPECT_NEAR(meter.progress(), -5.0, 0.05);
  EXPECT_FALSE(meter.done());
}

// A display the model reads: a SPIR frame with the robot drawn at `pose`.
struct FakeFrame {
  spir::FrameInfo info;
  Display display;
  FakeFrame(double t, const spir::Pose3& pose, double mpp, bool lines) {
    info.has_background = true;
    info.robot_pixels = 2000;
    info.world_T_robot = pose;
    info.pose_stamp = spir::robotTime(t - 0.5);
    display.t = t;
    display.condition = lines ? Condition::kSpir : Condition::kExistingSpir;
    display.info = &info;
    display.metres_per_pixel = mpp;
    display.guide_lines = lines;
  }
};

// The model's commands over a still scene: it steers back towards the line
// and its speed falls as the robot is read less precisely.
double meanSpeed(double mpp, bool lines) {
  const auto course = spir::samples::Course::drivingSchool();
  const OperatorModelParams params;
  ModelledOperator op(course, params, 3);
  PlannedTrial trial;
  op.begin(trial, spir::samples::Simulator(spir::samples::SimSettings{}).robot());
  double sum = 0.0;
  int n = 0;
  for (double t = 0.0; t < 20.0; t += 1.0 / 30) {
    FakeFrame f(t, course.poseAt(5.0), mpp, lines);
    const spir::DriveInputs u = op.act(f.display);
    if (t > 2.0) sum += u.speed, ++n;
  }
  return sum / n;
}

TEST(OperatorModel, ReadsAFarRobotLessPreciselyAndSlowsDown) {
  const double near = meanSpeed(0.005, false);  // zoomed: 5 mm a pixel
  const double far = meanSpeed(0.05, false);    // a small robot far away
  EXPECT_GT(near, far + 0.1) << near << " vs " << far;
  EXPECT_GT(meanSpeed(0.05, true), far) << "guide lines steady the heading it reads";
}

TEST(OperatorModel, StopsWithoutAPictureAndSteersTowardsTheLine) {
  const auto course = spir::samples::Course::drivingSchool();
  ModelledOperator op(course, OperatorModelParams{}, 3);
  PlannedTrial trial;
  op.begin(trial, spir::samples::Simulator(spir::samples::SimSettings{}).robot());
  Display waiting;
  waiting.condition = Condition::kSpir;
  spir::FrameInfo none;
  waiting.info = &none;
  for (double t = 0.0; t < 2.0; t += 0.1) {
    waiting.t = t;
    EXPECT_EQ(op.act(waiting).speed, 0.0);
  }
  // Drawn 1 m right of the line on the first straight (heading +x): steer left.
  spir::Pose3 right = course.poseAt(10.0);
  right.translation() -= right.rotation().col(1);
  spir::DriveInputs u;
  for (double t = 2.0; t < 4.0; t += 1.0 / 30) u = op.act(FakeFrame(t, right, 0.005, true).display);
  EXPECT_GT(u.steering, 0.1);
  EXPECT_GT(u.speed, 0.3);
}

// The paper's explanation of B's lower speed, built into the model as an
// assumption: a background switch that redraws the robot at another size
// slows it down for a while; one that keeps the size (C's zoom) does not.
TEST(OperatorModel, ASwitchThatResizesTheRobotSlowsItDown) {
  const auto course = spir::samples::Course::drivingSchool();
  const auto speedAfterSwitch = [&](double mpp_after) {
    ModelledOperator op(course, OperatorModelParams{}, 3);
    PlannedTrial trial;
    op.begin(trial, spir::samples::Simulator(spir::samples::SimSettings{}).robot());
    double speed = 0.0;
    for (double t = 0.0; t < 6.0; t += 1.0 / 30) {
      FakeFrame f(t, course.poseAt(5.0), t < 3.0 ? 0.008 : mpp_after, false);
      f.info.record_id = t < 3.0 ? 1 : 2;
      const spir::DriveInputs u = op.act(f.display);
      if (t < 3.0 + OperatorModelParams{}.reaction_delay + 0.1) speed = u.speed;
    }
    return speed;
  };
  const double same_size = speedAfterSwitch(0.008);
  const double four_times_larger = speedAfterSwitch(0.002);
  EXPECT_LT(four_times_larger, 0.7 * same_size) << four_times_larger << " vs " << same_size;
}

TEST(OperatorModel, SubjectsDifferAndAreReproducible) {
  const OperatorModelParams m;
  const auto a = sampleSubject(m, 0.3, 1, 0);
  const auto b = sampleSubject(m, 0.3, 1, 1);
  EXPECT_NE(a.reaction_delay, b.reaction_delay);
  EXPECT_EQ(a.pixel_noise, sampleSubject(m, 0.3, 1, 0).pixel_noise);
  EXPECT_GE(a.reaction_delay, 0.7 * m.reaction_delay);
  EXPECT_LE(a.reaction_delay, 1.3 * m.reaction_delay);
  EXPECT_THROW(sampleSubject(m, 1.0, 1, 0), std::invalid_argument);
}

// An earlier study's rows are never lost unasked: --out over one is refused
// without --force (before anything is written), replaced with it, and a
// folder of other files is refused even then.
TEST(Study, AnEarlierStudyIsReplacedOnlyWithForceAndOtherFilesNever) {
  const fs::path out = scratch("earlier");
  spir::writeFileAtomically(out / "trials.csv", "a person's rows\n");
  spir::writeFileAtomically(out / "notes.txt", "kept unless forced");
  Protocol p;
  p.subjects = 1;
  p.conditions = {Condition::kSpir};
  p.trials_per_condition = 1;
  p.practice_laps = 0;
  p.time_limit = 1.0;
  StudyOptions o;
  o.out = out;
  try {
    runStudy(p, o);
    ADD_FAILURE() << "an earlier study was replaced without --force";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("exists (--force replaces an earlier study)"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(spir::readBoundedFile(out / "trials.csv", 100), "a person's rows\n");
  o.force = true;
  EXPECT_EQ(runStudy(p, o).size(), 1u);
  EXPECT_FALSE(fs::exists(out / "notes.txt"));
  EXPECT_EQ(readTrials(out / "trials.csv").size(), 1u);

  const fs::path other = scratch("not_a_study");
  spir::writeFileAtomically(other / "thesis.tex", "years of work");
  o.out = other;
  EXPECT_THROW(runStudy(p, o), std::invalid_argument);
  EXPECT_TRUE(fs::exists(other / "thesis.tex"));
}

// A short study end to end: two modelled subjects, two conditions, 40 s laps
// cut by the time limit; the robot must move along the road under the
// model's commands, and every output must read back.
TEST(Study, ShortModelledStudyWritesLogsRowsAndOrder) {
  const fs::path out = scratch("short");
  Protocol p;
  p.subjects = 2;
  p.conditions = {Condition::kFrontCamera, Condition::kSpir};
  p.time_limit = 40.0;
  StudyOptions o;
  o.out = out;
  const std::vector<TrialRow> rows = runStudy(p, o);
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_EQ(rows[0].condition, "A");  // S1 takes row 0 of the square: A, C
  EXPECT_EQ(rows[2].condition, "C");  // S2 row 1: C, A
  for (const TrialRow& r : rows) {
    EXPECT_EQ(r.operator_kind, "model");
    EXPECT_FALSE(r.outcome.lap.completed);
    EXPECT_GT(r.outcome.lap.progress, 8.0) << r.subject << " " << r.condition;
    EXPECT_LT(r.outcome.lap.max_position_error, 1.65) << "stayed on the road";
    EXPECT_GT(r.outcome.images_received, 10);
    const spir::Log log = spir::readLog(out / r.log);
    // Logged as sent; the last one or two may still be on the way at the end.
    EXPECT_GE(log.images.size(), static_cast<std::size_t>(r.outcome.images_received));
    EXPECT_LE(log.images.size(), static_cast<std::size_t>(r.outcome.images_received) + 2);
    EXPECT_EQ(log.poses.size(), 2000u);     // 40 s at 50 Hz
    EXPECT_EQ(log.commands.size(), 1000u);  // 25 Hz
    EXPECT_FALSE(log.centre_line.empty());
    // What the operator saw, a row a display frame (30 Hz), beside the log.
    std::ifstream display(out / r.log / "display.csv");
    std::string header;
    std::getline(display, header);
    EXPECT_EQ(header, kDisplayCsvHeader);
    int frames = 0;
    for (std::string line; std::getline(display, line);) ++frames;
    EXPECT_EQ(frames, r.outcome.frames);
    EXPECT_NEAR(frames, 40 * 30, 2);
    // The log's true path is what was measured.
    EXPECT_NEAR((log.poses.back().world_T_robot.translation() -
                 log.poses.front().world_T_robot.translation())
                    .norm(),
                r.outcome.lap.progress, 1.0);
  }
  const auto back = readTrials(out / "trials.csv");
  ASSERT_EQ(back.size(), rows.size());
  EXPECT_NEAR(back[1].outcome.lap.position_error_mean, rows[1].outcome.lap.position_error_mean,
              1e-5);
  EXPECT_EQ(toYaml(loadProtocol(out / "protocol.yaml")), toYaml(p));
  EXPECT_TRUE(fs::exists(out / "order.csv"));
  // Every parameter of every modelled subject, one row each.
  std::ifstream operators(out / "operators.csv");
  std::string header;
  std::getline(operators, header);
  EXPECT_EQ(std::count(header.begin(), header.end(), ','), 14) << header;
  int subjects = 0;
  for (std::string line; std::getline(operators, line);) ++subjects;
  EXPECT_EQ(subjects, 2);
}

std::string readAll(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Every trial is seeded and stands alone: the same protocol gives the same
// trials.csv however many run at once.
TEST(Study, IsReproducibleWhateverTheThreads) {
  Protocol p;
  p.subjects = 2;
  p.conditions = {Condition::kExistingSpir, Condition::kSpirPredict};
  p.time_limit = 10.0;  // short: TSan runs this too
  p.display_rate = 10.0;
  p.log_images = false;
  StudyOptions o;
  o.threads = 1;
  const fs::path serial_dir = o.out = scratch("serial");
  runStudy(p, o);
  o.threads = 3;
  o.out = scratch("parallel");
  runStudy(p, o);
  const std::string serial = readAll(serial_dir / "trials.csv");
  EXPECT_EQ(serial, readAll(o.out / "trials.csv"));
  EXPECT_GT(std::count(serial.begin(), serial.end(), '\n'), 4);
}

TEST(Study, TrialsCsvRefusesWhatCannotBeItsOwn) {
  const fs::path dir = scratch("bad_csv");
  const auto refuses = [&](const std::string& row, const std::string& says) {
    std::ofstream(dir / "trials.csv")
        << "subject,condition,order,practice,completed,average_speed,position_error_sum,"
           "position_error_mean\n"
        << row << "\n";
    try {
      readTrials(dir / "trials.csv");
      ADD_FAILURE() << "accepted: " << row;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
    }
  };
  // Each found by the trials_csv fuzz target.
  refuses("S1,A,5.5e10,0,1,0.5,1,0.1", "trials.csv:2: column 'order': not a whole number");
  refuses("S1,A,1,0,1,1e300,1,0.1", "column 'average_speed': not a number within +-1e12");
  refuses("S\xff,A,1,0,1,0.5,1,0.1", "column 'subject': not UTF-8 text");
  refuses("S1,A,1,0,1,nan,1,0.1", "column 'average_speed'");
  EXPECT_THROW(readTrials(dir), std::runtime_error);  // a folder is not a file
  // Budgets: 64 conditions, 10000 subjects (3000 conditions made spir_stats
  // abort at 6.6 GB; 200 000 subjects kept spir_report busy past 120 s).
  std::ostringstream conditions, subjects;  // streams: GCC 12's -Wrestrict misfires on +
  for (int c = 0; c <= 64; ++c) conditions << (c ? "\n" : "") << "S1,C" << c << ",1,0,1,0.5,1,0.1";
  refuses(conditions.str(), "trials.csv:66: condition: more than 64 conditions");
  for (int i = 0; i <= 10000; ++i) subjects << (i ? "\n" : "") << "S" << i << ",A,1,0,1,0.5,1,0.1";
  refuses(subjects.str(), "trials.csv:10002: subject: more than 10000 subjects");
  // A column given twice was read silently, the last copy winning.
  std::ofstream(dir / "trials.csv")
      << "subject,condition,order,practice,completed,average_speed,position_error_sum,"
         "position_error_mean,average_speed\nS1,A,1,0,1,0.5,1,0.1,9\n";
  try {
    readTrials(dir / "trials.csv");
    ADD_FAILURE() << "a duplicated column was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("trials.csv:1: average_speed: column given twice"),
              std::string::npos)
        << e.what();
  }
}

TEST(Study, AnalysisUsesSubjectMeansAndLeavesOutIncompleteSubjects) {
  std::vector<TrialRow> rows;
  const auto add = [&](const std::string& s, const std::string& c, double v, bool done,
                       bool practice = false) {
    TrialRow r;
    r.subject = s;
    r.condition = c;
    r.practice = practice;
    r.operator_kind = "model";
    r.outcome.lap.completed = done;
    r.outcome.lap.average_speed = v;
    rows.push_back(r);
  };
  // Hand data (stats_test): S1..S4 x A, B, C, with S1's A split in two trials.
  add("S1", "A", 2, true), add("S1", "A", 4, true), add("S1", "B", 5, true),
      add("S1", "C", 7, true);
  add("S2", "A", 4, true), add("S2", "B", 6, true), add("S2", "C", 9, true);
  add("S3", "A", 2, true), add("S3", "B", 5, true), add("S3", "C", 6, true);
  add("S4", "A", 5, true), add("S4", "B", 7, true), add("S4", "C", 10, true);
  add("S4", "C", 99, true, true);                     // practice: not analysed
  add("S5", "A", 1, true), add("S5", "B", 1, false);  // incomplete: S5 left out
  const StudyAnalysis a = analyse(rows);
  EXPECT_EQ(a.practice, 1);
  EXPECT_EQ(a.incomplete, 1);
  const MeasureAnalysis& speed = a.measures[0];
  EXPECT_EQ(speed.name, "average_speed");
  EXPECT_EQ(speed.dropped, std::vector<std::string>{"S5"});
  ASSERT_TRUE(speed.analysed);
  EXPECT_NEAR(speed.anova.condition.f, 81.0, 1e-9);
  const std::string md = toMarkdown(a);
  EXPECT_NE(md.find(kModelDisclaimer), std::string::npos);
  EXPECT_NE(md.find("| A (conditions) | 40.5000 | 2 |"), std::string::npos) << md;
  EXPECT_EQ(toJson(a)["measures"]["average_speed"]["anova"]["conditions"]["df"], 2);
}

}  // namespace
