// spir_log: a session log in either of its two formats (docs/log-format.md).
// MCAP is the primary one, what spir records and what ROS 2 users record
// (rosbag2); the directory format stays readable and writable.
//
//   spir_log info LOG                     what a log holds
//   spir_log convert IN OUT [--compression zstd|lz4|none]
//
// LOG, IN and OUT are a directory or a FILE.mcap. Converting a ROS 2
// recording takes --topic ROLE=TOPIC and --robot FILE as spir_replay does.
#include <spir/engine/robot_file.h>
#include <spir/log/mcap.h>
#include <spir/log/mcap_log.h>

#include <CLI/CLI.hpp>

#include <cstdio>
#include <exception>

namespace {

struct CommandLine {
  std::string in, out, compression = "zstd", robot;
  std::vector<std::string> topics;
  std::vector<std::filesystem::path> package_path;
};

spir::Log readAny(const CommandLine& c) {
  if (!spir::isMcapPath(c.in)) return spir::readLog(c.in);
  spir::McapReadOptions options;
  for (const std::string& t : c.topics) spir::addMcapTopic(t, options.topics);
  options.package_path = c.package_path;
  if (!c.robot.empty()) options.robot = spir::loadRobot(c.robot, spir::defaultRobotDescription());
  return spir::readMcapLog(c.in, options);
}

// The file's channels (for an MCAP), then what it holds as a session.
void info(const CommandLine& c) {
  if (spir::isMcapPath(c.in)) {
    const spir::mcap::Reader reader(c.in);
    std::printf("%s: MCAP, profile '%s', %zu chunks, %s\n", c.in.c_str(), reader.profile().c_str(),
                reader.chunks().size(),
                reader.indexed() ? "indexed (summary)" : "scanned (no summary)");
    for (const auto& [id, channel] : reader.channels()) {
      const auto count = reader.statistics().channel_message_counts.find(id);
      const auto schema = reader.schemas().find(channel.schema_id);
      std::printf("    %-36s %-34s %8llu\n", channel.topic.c_str(),
                  schema == reader.schemas().end() ? "" : schema->second.name.c_str(),
                  count == reader.statistics().channel_message_counts.end()
                      ? 0ull
                      : static_cast<unsigned long long>(count->second));
    }
  }
  spir::Log log;
  try {
    log = readAny(c);
  } catch (const spir::InputError& e) {
    if (!spir::isMcapPath(c.in)) throw;
    std::printf("  not a session: %s\n", e.what());  // a frames file, say
    return;
  }
  std::printf("  session  %s\n", log.source.c_str());
  const auto span = [](auto first, auto last) {
    return spir::toSeconds(last) - spir::toSeconds(first);
  };
  std::printf("  poses    %zu over %.3f s\n", log.poses.size(),
              log.poses.empty() ? 0.0 : span(log.poses.front().stamp, log.poses.back().stamp));
  std::printf("  images   %zu, %dx%d\n", log.images.size(), log.camera.width(),
              log.camera.height());
  std::printf("  commands %zu\n", log.commands.size());
  std::printf("  robot    %s, wheelbase %.3f m\n", log.robot.name.c_str(),
              log.robot.kinematics.wheelbase);
  for (const auto& [reason, count] : log.refused) {
    std::printf("  skipped  %llu messages: %s\n", static_cast<unsigned long long>(count),
                reason.c_str());
  }
}

void convert(const CommandLine& c) {
  const spir::Log log = readAny(c);
  if (spir::isMcapPath(c.out)) {
    spir::McapLogOptions options;
    options.compression = spir::mcap::compressionNamed(c.compression);
    spir::writeMcapLog(log, c.out, options);
  } else {
    spir::writeDirectoryLog(log, c.out);
  }
  std::printf("%s -> %s: %zu poses, %zu images, %zu commands\n", c.in.c_str(), c.out.c_str(),
              log.poses.size(), log.images.size(), log.commands.size());
}

void addReadOptions(CLI::App& app, CommandLine& c) {
  app.add_option("--topic", c.topics, "for a ROS 2 recording: ROLE=TOPIC (as spir_replay)");
  app.add_option("--robot", c.robot, "for a ROS 2 recording without a URDF: the robot's file");
  app.add_option("--package-path", c.package_path, "folders holding the URDF's ROS packages");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"spir_log: a session log in either format (docs/log-format.md)"};
  app.require_subcommand(1);
  CommandLine c;
  CLI::App* info_command = app.add_subcommand("info", "what a log holds");
  info_command->add_option("log", c.in, "a log directory or FILE.mcap")->required();
  addReadOptions(*info_command, c);
  CLI::App* convert_command = app.add_subcommand("convert", "a log into the other format");
  convert_command->add_option("in", c.in, "a log directory or FILE.mcap")->required();
  convert_command->add_option("out", c.out, "a directory to create, or FILE.mcap")->required();
  convert_command->add_option("--compression", c.compression, "MCAP chunks: zstd, lz4 or none")
      ->capture_default_str();
  addReadOptions(*convert_command, c);
  CLI11_PARSE(app, argc, argv);
  try {
    if (info_command->parsed()) info(c);
    if (convert_command->parsed()) convert(c);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "spir_log: %s\n", e.what());
    return 1;
  }
  return 0;
}
