#pragma once
// A thin C++ layer over Cyclone DDS's C API (Debian's cyclonedds-dev): a
// participant, typed writers and readers of the idlc-generated C structs,
// and the QoS each of spir's streams uses (docs/live-link.md):
//
//   kStates    best effort, keep last 8: a lost odometry sample is replaced by
//              the next 20 ms later; nothing is retransmitted behind it.
//   kCommands  reliable, keep last 8: every command reaches the robot, and a
//              backlog is bounded by dropping the oldest.
//   kImages    reliable, keep last 1 on both sides: a JPEG's fragments are
//              repaired, but an image not yet delivered when the next is
//              written is dropped, never queued behind it.
//   kClock     best effort, keep last 4: a lost probe is simply not answered.
//
// Each stream has its own writer, so states never wait behind an image.
// Domain: the constructor's id (ROS 2's ROS_DOMAIN_ID convention); the
// network comes from Cyclone's own configuration (CYCLONEDDS_URI), e.g.
// config/cyclonedds-loopback.xml.
//
// Ownership: each object owns its DDS entity and deletes it (and its
// children) when destroyed. Thread safety: DDS calls are thread-safe; a
// Reader's take() is called by one thread at a time.
#include <dds/dds.h>

#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace spir::live {

/// A DDS call that failed, with DDS's own message.
class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Throws DdsError naming `what` when `result` is a DDS error code.
dds_entity_t checked(dds_entity_t result, const std::string& what);

enum class StreamQos { kStates, kCommands, kImages, kClock };

/// An owned DDS entity (deleted on destruction; move-only).
class Entity {
 public:
  Entity() = default;
  explicit Entity(dds_entity_t id) : id_(id) {}
  Entity(Entity&& o) noexcept : id_(std::exchange(o.id_, 0)) {}
  Entity& operator=(Entity&& o) noexcept;
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;
  ~Entity();
  dds_entity_t id() const { return id_; }

 private:
  dds_entity_t id_ = 0;
};

class Participant {
 public:
  /// Throws DdsError when DDS cannot start (e.g. a broken CYCLONEDDS_URI).
  explicit Participant(std::uint32_t domain);
  dds_entity_t id() const { return entity_.id(); }
  /// The topic `name` of `type` (one per name and participant).
  dds_entity_t topic(const dds_topic_descriptor_t& type, const std::string& name);

 private:
  Entity entity_;
};

class RawWriter {
 public:
  RawWriter(Participant& participant, const dds_topic_descriptor_t& type, const std::string& topic,
            StreamQos qos);
  /// Writes one sample (`sample` points at the generated struct). Throws
  /// DdsError when DDS refuses it.
  void write(const void* sample);

 private:
  Entity entity_;
};

template <class T>
class Writer {
 public:
  Writer(Participant& participant, const dds_topic_descriptor_t& type, const std::string& topic,
         StreamQos qos)
      : raw_(participant, type, topic, qos) {}
  void write(const T& sample) { raw_.write(&sample); }

 private:
  RawWriter raw_;
};

class RawReader {
 public:
  RawReader(Participant& participant, const dds_topic_descriptor_t& type, const std::string& topic,
            StreamQos qos);
  dds_entity_t id() const { return entity_.id(); }
  /// Takes up to `max` samples, loaned from DDS: f(const void* sample) for
  /// each valid one (disposals and other non-data samples skipped). Returns
  /// the number taken.
  template <class F>
  int take(F&& f, int max = 32) {
    void* samples[64] = {};
    dds_sample_info_t infos[64];
    const int n = std::min(max, 64);
    const dds_return_t got = dds_take(entity_.id(), samples, infos, n, static_cast<uint32_t>(n));
    if (got < 0) throw DdsError(std::string("dds_take: ") + dds_strretcode(got));
    for (dds_return_t i = 0; i < got; ++i) {
      if (infos[i].valid_data) f(samples[i]);
    }
    if (got > 0) dds_return_loan(entity_.id(), samples, got);
    return got;
  }

 private:
  Entity entity_;
};

template <class T>
class Reader {
 public:
  Reader(Participant& participant, const dds_topic_descriptor_t& type, const std::string& topic,
         StreamQos qos)
      : raw_(participant, type, topic, qos) {}
  dds_entity_t id() const { return raw_.id(); }
  template <class F>
  int take(F&& f, int max = 32) {
    return raw_.take([&](const void* s) { f(*static_cast<const T*>(s)); }, max);
  }

 private:
  RawReader raw_;
};

/// Blocks until one of the attached readers has data, the guard is
/// triggered, or the timeout passes.
class WaitSet {
 public:
  explicit WaitSet(Participant& participant);
  void attach(dds_entity_t reader);
  /// Returns false on timeout or when woken by wake().
  bool wait(double timeout_s);
  /// Wakes a wait() from another thread.
  void wake();

 private:
  Entity waitset_;
  Entity guard_;
  std::vector<Entity> conditions_;
};

}  // namespace spir::live
