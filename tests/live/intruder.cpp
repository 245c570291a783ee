// live_intruder: a would-be participant of a secured live link, for the
// SecureLink tests. It joins the domain (plain DDS, or with the identity
// folder it is given), listens to the robot's odometry and images, and
// when asked publishes drive commands at 20 Hz; then it writes what it
// heard as JSON. One process per identity, as on separate machines.
//
//   live_intruder --domain D --seconds S --out FILE [--security DIR] [--drive]
//
// Exit 0 after a run (even one that heard nothing); 3 when DDS refused the
// participant, 4 when it refused the command writer (both recorded in FILE).
#include "live/dds.h"
#include "live/messages.h"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <thread>

namespace {

using namespace spir::live;

struct Options {
  std::uint32_t domain = 0;
  double seconds = 10.0;
  std::filesystem::path out;
  std::filesystem::path security;
  bool drive = false;
};

bool parse(int argc, char** argv, Options& o) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--drive") {
      o.drive = true;
    } else if (a == "--domain" && has_value) {
      o.domain = static_cast<std::uint32_t>(std::stoul(argv[++i]));
    } else if (a == "--seconds" && has_value) {
      o.seconds = std::stod(argv[++i]);
    } else if (a == "--out" && has_value) {
      o.out = argv[++i];
    } else if (a == "--security" && has_value) {
      o.security = argv[++i];
    } else {
      return false;
    }
  }
  return !o.out.empty();
}

int finish(const Options& o, nlohmann::json j, int code) {
  const std::filesystem::path tmp = o.out.string() + ".tmp";
  std::ofstream(tmp) << j.dump() << "\n";
  std::filesystem::rename(tmp, o.out);
  return code;
}

int run(const Options& o) {
  nlohmann::json j = {{"participant", "refused"},
                      {"writer", "none"},
                      {"states", 0},
                      {"images", 0},
                      {"commands_written", 0}};
  std::optional<Participant> participant;
  try {
    participant.emplace(o.domain, o.security);
  } catch (const std::exception& e) {
    j["error"] = e.what();
    return finish(o, j, 3);
  }
  j["participant"] = "created";
  const Topics topics = topicsFor();
  Reader<nav_msgs_msg_dds__Odometry_> states(*participant, nav_msgs_msg_dds__Odometry__desc,
                                             topics.states, StreamQos::kStates);
  Reader<sensor_msgs_msg_dds__CompressedImage_> images(
      *participant, sensor_msgs_msg_dds__CompressedImage__desc, topics.images, StreamQos::kImages);
  std::optional<Writer<geometry_msgs_msg_dds__Twist_>> commands;
  if (o.drive) {
    try {
      commands.emplace(*participant, geometry_msgs_msg_dds__Twist__desc, topics.commands,
                       StreamQos::kCommands);
      j["writer"] = "created";
    } catch (const DdsError& e) {
      j["writer"] = "refused";
      j["error"] = e.what();
      return finish(o, j, 4);
    }
  }
  int heard_states = 0, heard_images = 0, written = 0;
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(o.seconds);
  while (std::chrono::steady_clock::now() < end) {
    states.take([&](const nav_msgs_msg_dds__Odometry_&) { ++heard_states; });
    images.take([&](const sensor_msgs_msg_dds__CompressedImage_&) { ++heard_images; });
    if (commands) {
      geometry_msgs_msg_dds__Twist_ go{};
      go.linear.x = 1.0;
      go.angular.z = 0.2;
      commands->write(go);
      ++written;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  j["states"] = heard_states;
  j["images"] = heard_images;
  j["commands_written"] = written;
  if (commands) j["matched_readers"] = commands->matchedReaders();
  return finish(o, j, 0);
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  if (!parse(argc, argv, o)) {
    std::fprintf(stderr,
                 "usage: live_intruder --domain D --seconds S --out FILE [--security DIR] "
                 "[--drive]\n");
    return 2;
  }
  return run(o);
}
