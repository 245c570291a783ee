#include "live/dds.h"

#include <cmath>
#include <memory>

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

QosPtr qosFor(StreamQos stream) {
  QosPtr q(dds_create_qos());
  switch (stream) {
    case StreamQos::kStates:
      dds_qset_reliability(q.get(), DDS_RELIABILITY_BEST_EFFORT, 0);
      dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, 8);
      break;
    case StreamQos::kCommands:
      dds_qset_reliability(q.get(), DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
      dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, 8);
      break;
    case StreamQos::kImages:
      dds_qset_reliability(q.get(), DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
      dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, 1);
      break;
    case StreamQos::kClock:
      dds_qset_reliability(q.get(), DDS_RELIABILITY_BEST_EFFORT, 0);
      dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, 4);
      break;
  }
  dds_qset_durability(q.get(), DDS_DURABILITY_VOLATILE);
  return q;
}

}  // namespace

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

Participant::Participant(std::uint32_t domain)
    : entity_(checked(dds_create_participant(domain, nullptr, nullptr),
                      "dds_create_participant (domain " + std::to_string(domain) + ")")) {}

dds_entity_t Participant::topic(const dds_topic_descriptor_t& type, const std::string& name) {
  // DDS hands back the same topic for the same name and type.
  return checked(dds_create_topic(id(), &type, name.c_str(), nullptr, nullptr),
                 "dds_create_topic " + name);
}

RawWriter::RawWriter(Participant& participant, const dds_topic_descriptor_t& type,
                     const std::string& topic, StreamQos qos)
    : entity_(checked(dds_create_writer(participant.id(), participant.topic(type, topic),
                                        qosFor(qos).get(), nullptr),
                      "dds_create_writer " + topic)) {}

void RawWriter::write(const void* sample) {
  const dds_return_t r = dds_write(entity_.id(), sample);
  if (r < 0) throw DdsError(std::string("dds_write: ") + dds_strretcode(r));
}

RawReader::RawReader(Participant& participant, const dds_topic_descriptor_t& type,
                     const std::string& topic, StreamQos qos)
    : entity_(checked(dds_create_reader(participant.id(), participant.topic(type, topic),
                                        qosFor(qos).get(), nullptr),
                      "dds_create_reader " + topic)) {}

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
