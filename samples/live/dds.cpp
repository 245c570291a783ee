#include "live/dds.h"

#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <mutex>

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

// The sink goes in before DDS starts, so that no warning is missed.
dds_entity_t createParticipant(std::uint32_t domain) {
  countOversizeDrops();
  return checked(dds_create_participant(domain, nullptr, nullptr),
                 "dds_create_participant (domain " + std::to_string(domain) + ")");
}

}  // namespace

Participant::Participant(std::uint32_t domain) : entity_(createParticipant(domain)) {}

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
