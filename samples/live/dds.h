#pragma once
// A thin C++ layer over Cyclone DDS's C API (Debian's cyclonedds-dev): a
// participant, typed writers and readers of the idlc-generated C structs,
// and the QoS each of spir's streams uses (docs/live-link.md), chosen to
// match what ROS 2 publishers and subscribers use:
//
//   writers    reliable (a reliable writer serves reliable and best-effort
//              readers alike), volatile, except the latched ones;
//   readers    best effort for odometry, images and camera_info (they match
//              the reliable writers of ROS 2's default QoS and the
//              best-effort ones of its sensor-data QoS); reliable for
//              commands;
//   kStates    keep last 8 (a lost odometry sample is replaced 20 ms later);
//   kImages    keep last 1 on both sides: an image not yet delivered when
//              the next is written is dropped, never queued behind it;
//   kCameraInfo keep last 1;
//   kCommands  reliable on both sides, keep last 8: every command reaches
//              the robot, a backlog bounded by dropping the oldest;
//   kLatched   reliable, transient local (a late joiner gets the last
//              sample): /tf_static and /robot_description, as tf2's static
//              broadcaster and robot_state_publisher write them; the reader
//              keeps the last 16 (several static broadcasters);
//   kClock     best effort, keep last 4: a lost probe is simply not answered.
//
// Types are matched by name, as rmw_cyclonedds matches them: spir's
// endpoints send no XTypes type information (a peer that sends its own, with
// other member names or extensibility, still matches).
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
#include <dds/ddsi/ddsi_serdata.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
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

enum class StreamQos { kStates, kCommands, kImages, kCameraInfo, kLatched, kClock };
enum class Endpoint { kReader, kWriter };

/// The QoS spir gives `stream`'s readers or writers (above).
struct QosSettings {
  bool reliable = false;
  bool transient_local = false;
  int depth = 1;
};
QosSettings qosSettings(StreamQos stream, Endpoint endpoint);

/// `type` without its XTypes type information, so that DDS matches it by
/// type name alone (a copy kept for the life of the process).
const dds_topic_descriptor_t& withoutTypeInformation(const dds_topic_descriptor_t& type);

/// What DDS dropped before a reader saw it, as running totals: samples lost
/// on the way (sample-lost status), samples rejected for resource limits
/// (sample-rejected status), and samples over Internal/MaxSampleSize, which
/// Cyclone drops on receipt with a warning and no status (counted from that
/// warning: see countOversizeDrops()).
struct ReaderLosses {
  std::uint64_t lost = 0;
  std::uint64_t rejected = 0;
  std::string last_rejected_reason;  ///< "instances_limit", "samples_limit", ... or empty
  std::uint64_t oversize = 0;
};

/// Installs (once per process) a Cyclone log sink that counts the "dropping
/// oversize" warnings by DDS topic and writes every message to stderr as
/// Cyclone's own sink does. Thread-safe.
void countOversizeDrops();
/// The oversize samples dropped on `topic` since countOversizeDrops().
std::uint64_t oversizeDrops(const std::string& topic);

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

/// DDS Security for one participant: an identity folder as scripts/live-keys
/// makes it (identity_ca.pem, identity.pem, identity_key.pem,
/// permissions_ca.pem, governance.p7s, permissions.p7s, and crl.pem when the
/// authority has revoked anyone). Cyclone's own plugins (authentication,
/// access control, cryptography) do the work; `plugins` is the folder that
/// holds them (Debian: /usr/lib/<arch>/libddsc0debian).
struct SecurityFiles {
  std::filesystem::path dir;
  std::filesystem::path plugins;
};

/// `dir` checked: every file present, a regular file of at most 1 MiB.
/// `plugins` is $SPIR_DDS_SECURITY_PLUGINS or the one found at build time.
/// Throws std::invalid_argument naming the option, file and what is wrong.
SecurityFiles securityFiles(const std::filesystem::path& dir);

/// The participant QoS properties ("dds.sec.*") that turn security on for
/// `files`, as name-value pairs in the order they are set.
std::vector<std::pair<std::string, std::string>> securityProperties(const SecurityFiles& files);

class Participant {
 public:
  /// Throws DdsError when DDS cannot start (e.g. a broken CYCLONEDDS_URI, or
  /// an identity the security plugins refuse: expired, not signed by its
  /// authority, permissions that do not match it). Installs
  /// countOversizeDrops() first. Without `security` the participant is plain
  /// DDS, which a secured peer neither hears nor answers.
  explicit Participant(std::uint32_t domain, const std::optional<SecurityFiles>& security = {});
  /// Plain DDS when `security_dir` is empty, else secured by that identity
  /// folder (securityFiles(); throws std::invalid_argument as it does).
  Participant(std::uint32_t domain, const std::filesystem::path& security_dir);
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
  /// How many readers this writer has matched now (0 on error).
  int matchedReaders() const;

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
  int matchedReaders() const { return raw_.matchedReaders(); }

 private:
  RawWriter raw_;
};

class RawReader {
 public:
  RawReader(Participant& participant, const dds_topic_descriptor_t& type, const std::string& topic,
            StreamQos qos);
  dds_entity_t id() const { return entity_.id(); }
  const std::string& topic() const { return topic_; }
  /// DDS's sample-lost and sample-rejected totals for this reader.
  ReaderLosses losses() const;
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
  /// As take(), but each valid sample's CDR as it arrived (its 4-byte
  /// encapsulation header first) goes to tap(std::string_view) before the
  /// sample, deserialised from those bytes, goes to f(const void*).
  template <class F, class Tap>
  int takeWithBytes(F&& f, Tap&& tap, int max = 32) {
    ddsi_serdata* serdata[64] = {};
    dds_sample_info_t infos[64];
    const int n = std::min(max, 64);
    const dds_return_t got = dds_takecdr(entity_.id(), serdata, static_cast<uint32_t>(n), infos, 0);
    if (got < 0) throw DdsError(std::string("dds_takecdr: ") + dds_strretcode(got));
    std::string bytes;
    for (dds_return_t i = 0; i < got; ++i) {
      if (infos[i].valid_data) {
        bytes.resize(ddsi_serdata_size(serdata[i]));
        ddsi_serdata_to_ser(serdata[i], 0, bytes.size(), bytes.data());
        tap(std::string_view(bytes));
        void* sample = dds_alloc(type_->m_size);
        if (ddsi_serdata_to_sample(serdata[i], sample, nullptr, nullptr)) f(sample);
        dds_sample_free(sample, type_, DDS_FREE_ALL);
      }
      ddsi_serdata_unref(serdata[i]);
    }
    return got;
  }

 private:
  std::string topic_;
  const dds_topic_descriptor_t* type_;
  Entity entity_;
};

template <class T>
class Reader {
 public:
  Reader(Participant& participant, const dds_topic_descriptor_t& type, const std::string& topic,
         StreamQos qos)
      : raw_(participant, type, topic, qos) {}
  dds_entity_t id() const { return raw_.id(); }
  ReaderLosses losses() const { return raw_.losses(); }
  template <class F>
  int take(F&& f, int max = 32) {
    if (tap_) {
      return raw_.takeWithBytes([&](const void* s) { f(*static_cast<const T*>(s)); }, tap_, max);
    }
    return raw_.take([&](const void* s) { f(*static_cast<const T*>(s)); }, max);
  }
  /// From now on each sample's bytes as they arrived go to `tap` first (a
  /// recorder); an empty function stops that.
  void setTap(std::function<void(std::string_view)> tap) { tap_ = std::move(tap); }

 private:
  RawReader raw_;
  std::function<void(std::string_view)> tap_;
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
