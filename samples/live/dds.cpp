#include "live/dds.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>

#if defined(__SANITIZE_ADDRESS__)
// LeakSanitizer's built-in suppressions for the programs on DDS: what Cyclone
// DDS (an uninstrumented system library) keeps until exit is its own; leaks
// in spir's code are still reported.
extern "C" const char* __lsan_default_suppressions() {
  return "leak:libddsc.so\n";
}
#endif

namespace spir::live {
namespace {

struct QosDeleter {
  void operator()(dds_qos_t* q) const { dds_delete_qos(q); }
};
using QosPtr = std::unique_ptr<dds_qos_t, QosDeleter>;

QosPtr qosFor(StreamQos stream, Endpoint endpoint) {
  const QosSettings settings = qosSettings(stream, endpoint);
  QosPtr q(dds_create_qos());
  if (settings.reliable) {
    dds_qset_reliability(q.get(), DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  } else {
    dds_qset_reliability(q.get(), DDS_RELIABILITY_BEST_EFFORT, 0);
  }
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, settings.depth);
  dds_qset_durability(
      q.get(), settings.transient_local ? DDS_DURABILITY_TRANSIENT_LOCAL : DDS_DURABILITY_VOLATILE);
  return q;
}

}  // namespace

QosSettings qosSettings(StreamQos stream, Endpoint endpoint) {
  const bool writer = endpoint == Endpoint::kWriter;
  switch (stream) {
    case StreamQos::kStates:
      return {writer, false, 8};
    case StreamQos::kImages:
    case StreamQos::kCameraInfo:
      return {writer, false, 1};
    case StreamQos::kCommands:
      return {true, false, 8};
    case StreamQos::kLatched:
      return {true, true, writer ? 1 : 16};
    case StreamQos::kClock:
      return {false, false, 4};
  }
  return {};
}

const dds_topic_descriptor_t& withoutTypeInformation(const dds_topic_descriptor_t& type) {
  static std::mutex mutex;
  static std::map<const dds_topic_descriptor_t*, std::unique_ptr<dds_topic_descriptor_t>> copies;
  std::lock_guard lock(mutex);
  std::unique_ptr<dds_topic_descriptor_t>& copy = copies[&type];
  if (!copy) {
    copy.reset(new dds_topic_descriptor_t{type.m_size,
                                          type.m_align,
                                          type.m_flagset & ~DDS_TOPIC_XTYPES_METADATA,
                                          type.m_nkeys,
                                          type.m_typename,
                                          type.m_keys,
                                          type.m_nops,
                                          type.m_ops,
                                          type.m_meta,
                                          {nullptr, 0},
                                          {nullptr, 0},
                                          type.restrict_data_representation});
  }
  return *copy;
}

dds_entity_t checked(dds_entity_t result, const std::string& what) {
  if (result < 0) throw DdsError(what + ": " + dds_strretcode(result));
  return result;
}

Entity& Entity::operator=(Entity&& o) noexcept {
  if (this != &o) {
    if (id_ > 0) dds_delete(id_);
    id_ = std::exchange(o.id_, 0);
  }
  return *this;
}

Entity::~Entity() {
  if (id_ > 0) dds_delete(id_);
}

namespace {

constexpr std::uintmax_t kMaxSecurityFile = std::uintmax_t{1} << 20;

std::filesystem::path securityFile(const std::filesystem::path& dir, const char* name,
                                   bool required) {
  namespace fs = std::filesystem;
  const fs::path file = fs::absolute(dir / name);
  std::error_code error;
  const fs::file_status status = fs::status(file, error);
  if (!fs::exists(status)) {
    if (!required) return {};
    throw std::invalid_argument("--security " + dir.string() + ": no " + name +
                                " (make the folder with scripts/live-keys)");
  }
  if (!fs::is_regular_file(status)) {
    throw std::invalid_argument("--security " + dir.string() + ": " + name +
                                " is not a regular file");
  }
  if (fs::file_size(file, error) > kMaxSecurityFile) {
    throw std::invalid_argument("--security " + dir.string() + ": " + name +
                                " is larger than 1 MiB");
  }
  return file;
}

// The sink goes in before DDS starts, so that no warning is missed.
dds_entity_t createParticipant(std::uint32_t domain, const std::optional<SecurityFiles>& security) {
  countOversizeDrops();
  std::unique_ptr<dds_qos_t, void (*)(dds_qos_t*)> qos(dds_create_qos(), dds_delete_qos);
  if (security) {
    for (const auto& [name, value] : securityProperties(*security)) {
      dds_qset_prop(qos.get(), name.c_str(), value.c_str());
    }
  }
  return checked(dds_create_participant(domain, qos.get(), nullptr),
                 "dds_create_participant (domain " + std::to_string(domain) +
                     (security ? ", secured by " + security->dir.string() : std::string()) + ")");
}

}  // namespace

SecurityFiles securityFiles(const std::filesystem::path& dir) {
  if (!std::filesystem::is_directory(dir)) {
    throw std::invalid_argument("--security " + dir.string() + ": not a folder");
  }
  for (const char* name : {"identity_ca.pem", "identity.pem", "identity_key.pem",
                           "permissions_ca.pem", "governance.p7s", "permissions.p7s"}) {
    securityFile(dir, name, true);
  }
  securityFile(dir, "crl.pem", false);
  SecurityFiles files;
  files.dir = std::filesystem::absolute(dir);
  const char* plugins = std::getenv("SPIR_DDS_SECURITY_PLUGINS");
  files.plugins = plugins && *plugins ? plugins : SPIR_DDS_SECURITY_PLUGIN_DIR;
  if (!std::filesystem::is_regular_file(files.plugins / "libdds_security_auth.so")) {
    throw std::invalid_argument("--security: Cyclone DDS's security plugins are not in " +
                                files.plugins.string() +
                                " (Debian's libddsc0debian; or set SPIR_DDS_SECURITY_PLUGINS)");
  }
  return files;
}

std::vector<std::pair<std::string, std::string>> securityProperties(const SecurityFiles& files) {
  const auto uri = [&](const char* name) {
    return "file:" + securityFile(files.dir, name, true).string();
  };
  const auto plugin = [&](const char* name) { return (files.plugins / name).string(); };
  std::vector<std::pair<std::string, std::string>> p = {
      {"dds.sec.auth.library.path", plugin("libdds_security_auth.so")},
      {"dds.sec.auth.library.init", "init_authentication"},
      {"dds.sec.auth.library.finalize", "finalize_authentication"},
      {"dds.sec.crypto.library.path", plugin("libdds_security_crypto.so")},
      {"dds.sec.crypto.library.init", "init_crypto"},
      {"dds.sec.crypto.library.finalize", "finalize_crypto"},
      {"dds.sec.access.library.path", plugin("libdds_security_ac.so")},
      {"dds.sec.access.library.init", "init_access_control"},
      {"dds.sec.access.library.finalize", "finalize_access_control"},
      {"dds.sec.auth.identity_ca", uri("identity_ca.pem")},
      {"dds.sec.auth.identity_certificate", uri("identity.pem")},
      {"dds.sec.auth.private_key", uri("identity_key.pem")},
      {"dds.sec.access.permissions_ca", uri("permissions_ca.pem")},
      {"dds.sec.access.governance", uri("governance.p7s")},
      {"dds.sec.access.permissions", uri("permissions.p7s")},
  };
  const std::filesystem::path crl = securityFile(files.dir, "crl.pem", false);
  if (!crl.empty()) p.emplace_back("org.eclipse.cyclonedds.sec.auth.crl", "file:" + crl.string());
  return p;
}

Participant::Participant(std::uint32_t domain, const std::optional<SecurityFiles>& security)
    : entity_(createParticipant(domain, security)) {}

Participant::Participant(std::uint32_t domain, const std::filesystem::path& security_dir)
    : Participant(domain, security_dir.empty() ? std::optional<SecurityFiles>()
                                               : securityFiles(security_dir)) {}

dds_entity_t Participant::topic(const dds_topic_descriptor_t& type, const std::string& name) {
  // DDS hands back the same topic for the same name and type.
  return checked(
      dds_create_topic(id(), &withoutTypeInformation(type), name.c_str(), nullptr, nullptr),
      "dds_create_topic " + name);
}

RawWriter::RawWriter(Participant& participant, const dds_topic_descriptor_t& type,
                     const std::string& topic, StreamQos qos)
    : entity_(checked(dds_create_writer(participant.id(), participant.topic(type, topic),
                                        qosFor(qos, Endpoint::kWriter).get(), nullptr),
                      "dds_create_writer " + topic)) {}

void RawWriter::write(const void* sample) {
  const dds_return_t r = dds_write(entity_.id(), sample);
  if (r < 0) throw DdsError(std::string("dds_write: ") + dds_strretcode(r));
}

int RawWriter::matchedReaders() const {
  dds_publication_matched_status_t status{};
  if (dds_get_publication_matched_status(entity_.id(), &status) < 0) return 0;
  return static_cast<int>(status.current_count);
}

RawReader::RawReader(Participant& participant, const dds_topic_descriptor_t& type,
                     const std::string& topic, StreamQos qos)
    : topic_(topic),
      type_(&type),
      entity_(checked(dds_create_reader(participant.id(), participant.topic(type, topic),
                                        qosFor(qos, Endpoint::kReader).get(), nullptr),
                      "dds_create_reader " + topic)) {}

namespace {

std::mutex oversize_mutex;
std::map<std::string, std::uint64_t>& oversizeCounts() {
  static std::map<std::string, std::uint64_t> counts;  // DDS topic -> drops
  return counts;
}

// Cyclone's warning reads "... dropping oversize (N > M) sample ... from
// remote writer GUID rt/topic/name/pkg::msg::dds_::Type_".
void logSink(void*, const dds_log_data_t* data) {
  const std::string message(data->message, data->size);
  std::fwrite(data->message, 1, data->size, stderr);
  if (message.find("dropping oversize") == std::string::npos) return;
  const std::size_t type = message.find("::");
  const std::size_t begin = message.rfind(' ', type);
  const std::size_t end = message.rfind('/', type);
  if (type == std::string::npos || begin == std::string::npos || end == std::string::npos ||
      end <= begin) {
    return;
  }
  std::lock_guard lock(oversize_mutex);
  ++oversizeCounts()[message.substr(begin + 1, end - begin - 1)];
}

}  // namespace

void countOversizeDrops() {
  static std::once_flag once;
  std::call_once(once, [] { dds_set_log_sink(&logSink, nullptr); });
}

std::uint64_t oversizeDrops(const std::string& topic) {
  std::lock_guard lock(oversize_mutex);
  const auto it = oversizeCounts().find(topic);
  return it == oversizeCounts().end() ? 0 : it->second;
}

ReaderLosses RawReader::losses() const {
  ReaderLosses out;
  out.oversize = oversizeDrops(topic_);
  dds_sample_lost_status_t lost{};
  if (dds_get_sample_lost_status(entity_.id(), &lost) == DDS_RETCODE_OK) {
    out.lost = lost.total_count;
  }
  dds_sample_rejected_status_t rejected{};
  if (dds_get_sample_rejected_status(entity_.id(), &rejected) == DDS_RETCODE_OK) {
    out.rejected = rejected.total_count;
    switch (rejected.last_reason) {
      case DDS_REJECTED_BY_INSTANCES_LIMIT:
        out.last_rejected_reason = "instances_limit";
        break;
      case DDS_REJECTED_BY_SAMPLES_LIMIT:
        out.last_rejected_reason = "samples_limit";
        break;
      case DDS_REJECTED_BY_SAMPLES_PER_INSTANCE_LIMIT:
        out.last_rejected_reason = "samples_per_instance_limit";
        break;
      default:
        break;
    }
  }
  return out;
}

WaitSet::WaitSet(Participant& participant)
    : waitset_(checked(dds_create_waitset(participant.id()), "dds_create_waitset")),
      guard_(checked(dds_create_guardcondition(participant.id()), "dds_create_guardcondition")) {
  checked(dds_waitset_attach(waitset_.id(), guard_.id(), 0), "dds_waitset_attach");
}

void WaitSet::attach(dds_entity_t reader) {
  Entity condition(checked(dds_create_readcondition(reader, DDS_ANY_STATE), "readcondition"));
  checked(dds_waitset_attach(waitset_.id(), condition.id(), reader), "dds_waitset_attach");
  conditions_.push_back(std::move(condition));
}

bool WaitSet::wait(double timeout_s) {
  dds_attach_t triggered[8];
  const auto timeout = static_cast<dds_duration_t>(std::max(0.0, timeout_s) * 1e9);
  const dds_return_t n = dds_waitset_wait(waitset_.id(), triggered, 8, timeout);
  if (n < 0) throw DdsError(std::string("dds_waitset_wait: ") + dds_strretcode(n));
  bool data = false;
  for (dds_return_t i = 0; i < std::min<dds_return_t>(n, 8); ++i) {
    if (triggered[i] == 0) {
      dds_set_guardcondition(guard_.id(), false);
    } else {
      data = true;
    }
  }
  return data;
}

void WaitSet::wake() {
  dds_set_guardcondition(guard_.id(), true);
}

}  // namespace spir::live
