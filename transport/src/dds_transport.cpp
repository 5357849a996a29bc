// Fast DDS behind the transport interface. Everything DDS stays in this file.
#include <fastdds/dds/core/condition/StatusCondition.hpp>
#include <fastdds/dds/core/condition/WaitSet.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/publisher/qos/PublisherQos.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/subscriber/qos/SubscriberQos.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/common/InstanceHandle.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

#include "cbtrl/transport/transport.h"
#include "cbtrl_messagesPubSubTypes.h"
#include "network_settings.h"

namespace cbtrl::transport {

namespace dds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

namespace {

constexpr const char* kTransitionsTopic = "cbtrl/transitions";
constexpr const char* kWeightsTopic = "cbtrl/weights";
constexpr const char* kControlTopic = "cbtrl/control";
constexpr const char* kStatsTopic = "cbtrl/stats";

// Local-only defaults when no XML profile is given: shared memory with a 32 MiB
// segment (8 MB weights in a few ms; toolchain.md) and UDP restricted to
// 127.0.0.1 with 4 MiB buffers, so that nothing leaves the host.
dds::DomainParticipantQos localParticipantQos(const std::string& name, bool shared_memory) {
  dds::DomainParticipantQos qos = dds::DomainParticipantFactory::get_instance()->get_default_participant_qos();
  qos.name(name);
  // A participant learns of one that was there before it only at that one's next
  // announcement (measured: a newcomer's own burst is not answered at once), and
  // until then endpoints do not match: every 3 s by default, half a second here,
  // so that a process joining a running run (a restart, a late actor) is found
  // within a second. A few hundred bytes a participant each time, on this host.
  qos.wire_protocol().builtin.discovery_config.leaseDuration_announcementperiod = eprosima::fastrtps::Duration_t(0, 500'000'000);
  // A participant that stops announcing (a killed process) is dropped after 5 s
  // (10 missed announcements), not the default 20 s: until then a reliable
  // writer's full history waits on the dead reader's acknowledgments, and an
  // actor stalled that long when its learner was killed and restarted.
  qos.wire_protocol().builtin.discovery_config.leaseDuration = eprosima::fastrtps::Duration_t(5, 0);
  qos.transport().use_builtin_transports = false;
  if (shared_memory) {
    auto shm = std::make_shared<eprosima::fastdds::rtps::SharedMemTransportDescriptor>();
    shm->segment_size(32 * 1024 * 1024);
    qos.transport().user_transports.push_back(shm);
  }
  auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
  udp->interfaceWhiteList.emplace_back("127.0.0.1");
  udp->sendBufferSize = 4 * 1024 * 1024;
  udp->receiveBufferSize = 4 * 1024 * 1024;
  qos.transport().user_transports.push_back(udp);
  return qos;
}

// The builtin plugins (PKI-DH, Access-Permissions, AES-GCM-GMAC) with the files
// scripts/make-certs.sh writes; each is checked first, so that a missing one is
// named instead of Fast DDS's bare "initialization error".
void addSecurity(dds::DomainParticipantQos& qos, const std::string& dir, const std::string& role) {
  auto file = [&](const std::string& name) {
    const std::filesystem::path p = std::filesystem::absolute(std::filesystem::path(dir) / name);
    if (!std::filesystem::is_regular_file(p)) {
      throw TransportError("DDS Security: " + p.string() + " is missing (role " + role + "; scripts/make-certs.sh makes it)");
    }
    return "file://" + p.string();  // Fast DDS takes file:// and the path after it
  };
  auto& props = qos.properties().properties();
  props.emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
  props.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_ca", file("ca.pem"));
  props.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_certificate", file(role + "_cert.pem"));
  props.emplace_back("dds.sec.auth.builtin.PKI-DH.private_key", file(role + "_key.pem"));
  props.emplace_back("dds.sec.access.plugin", "builtin.Access-Permissions");
  props.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions_ca", file("ca.pem"));
  props.emplace_back("dds.sec.access.builtin.Access-Permissions.governance", file("governance.p7s"));
  props.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions", file("permissions_" + role + ".p7s"));
  props.emplace_back("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
}

// A message type whose decoder never throws. fastddsgen's deserialize catches
// only a short buffer; any other bad payload from the network (a wrong
// encapsulation byte: found by fuzz_transition_sample) threw out of the reader's
// take() and ended the process. Returning false makes Fast DDS drop the sample.
template <class Base>
class CheckedType final : public Base {
 public:
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    try {
      return Base::deserialize(payload, data);
    } catch (const std::exception&) {  // fastcdr's exceptions, or an allocation refused
      return false;
    }
  }
};

template <class Seq, class Vec>
void copyIn(Seq& dst, const Vec& src) {
  dst.assign(src.begin(), src.end());
}

eprosima::fastrtps::Duration_t ddsDuration(std::chrono::milliseconds d) {
  const auto ms = std::max<std::chrono::milliseconds::rep>(0, d.count());
  return eprosima::fastrtps::Duration_t(static_cast<int32_t>(ms / 1000), static_cast<uint32_t>((ms % 1000) * 1000000));
}

void waitUpTo(dds::WaitSet& waitset, std::chrono::milliseconds wait) {
  if (wait.count() <= 0) return;
  dds::ConditionSeq active;
  waitset.wait(active, ddsDuration(wait));
}

// A participant's key: its GUID prefix, as Fast DDS prints it.
std::string participantKey(const eprosima::fastrtps::rtps::GuidPrefix_t& prefix) {
  std::ostringstream out;
  out << prefix;
  return out.str();
}

// The participants whose readers a writer is matched with, from its match events:
// Fast DDS 2.9 does not implement DataWriter::get_matched_subscriptions().
class MatchedParticipants : public dds::DataWriterListener {
 public:
  void on_publication_matched(dds::DataWriter*, const dds::PublicationMatchedStatus& status) override {
    const std::string key = participantKey(eprosima::fastrtps::rtps::iHandle2GUID(status.last_subscription_handle).guidPrefix);
    std::lock_guard lock(mutex_);
    if (status.current_count_change > 0) ++readers_[key];
    if (status.current_count_change < 0) {
      if (const auto it = readers_.find(key); it != readers_.end() && --it->second <= 0) readers_.erase(it);
    }
  }
  bool contains(const std::string& participant) const {
    std::lock_guard lock(mutex_);
    return readers_.contains(participant);
  }
  std::vector<std::string> list() const {
    std::lock_guard lock(mutex_);
    std::vector<std::string> out;
    for (const auto& [key, n] : readers_) out.push_back(key);
    return out;
  }

 private:
  mutable std::mutex mutex_;
  std::map<std::string, int> readers_;
};

}  // namespace

struct Participant::Impl {
  std::unique_ptr<ServerDiscoveryListener> servers;  // a Discovery Server client's: outlives the participant
  // Listeners of this participant's writers: members outlive the entities, which ~Impl deletes first.
  std::vector<std::unique_ptr<MatchedParticipants>> writer_listeners;
  dds::DomainParticipant* participant = nullptr;
  dds::Publisher* publisher = nullptr;
  dds::Subscriber* subscriber = nullptr;
  dds::Topic* transitions = nullptr;
  dds::Topic* weights = nullptr;
  dds::Topic* control = nullptr;
  dds::Topic* stats = nullptr;

  ~Impl() {
    if (participant) {
      participant->delete_contained_entities();
      dds::DomainParticipantFactory::get_instance()->delete_participant(participant);
    }
  }
};

Participant::Participant(const TransportOptions& options) : impl_(std::make_unique<Impl>()) {
  auto* factory = dds::DomainParticipantFactory::get_instance();
  dds::DomainParticipantQos qos;
  if (!options.profiles_file.empty()) {
    if (factory->load_XML_profiles_file(options.profiles_file) != ReturnCode_t::RETCODE_OK) {
      throw TransportError("cannot load Fast DDS profiles from " + options.profiles_file);
    }
    qos = factory->get_default_participant_qos();  // after loading: the XML default profile
    qos.name(options.name);
  } else {
    qos = localParticipantQos(options.name, options.shared_memory);
  }
  applyNetworkSettings(qos, options);
  if (!options.security_dir.empty()) addSecurity(qos, options.security_dir, options.security_role);
  if (!options.discovery_servers.empty()) impl_->servers = std::make_unique<ServerDiscoveryListener>(options.discovery_servers);
  impl_->participant = factory->create_participant(options.domain_id, qos, impl_->servers.get(), dds::StatusMask::none());
  if (!impl_->participant) {
    throw TransportError("cannot create a DDS participant on domain " + std::to_string(options.domain_id) +
                         (options.security_dir.empty() ? std::string()
                                                       : " with the security files of role " + options.security_role + " in " +
                                                             options.security_dir + " (made by scripts/make-certs.sh?)"));
  }
  if (impl_->servers && !impl_->servers->waitForServer(options.discovery_timeout)) {
    std::string list;
    for (const DiscoveryServer& d : options.discovery_servers)
      list += (list.empty() ? "" : ", ") + d.ip + ":" + std::to_string(d.port);
    throw TransportError("no Fast DDS Discovery Server answered at " + list + " within " +
                         std::to_string(options.discovery_timeout.count()) + " s (is it running, and is UDP to it open?)");
  }
  auto topic = [&](const char* name, dds::TopicDataType* type) {
    dds::TypeSupport support(type);
    if (support.register_type(impl_->participant) != ReturnCode_t::RETCODE_OK) {
      throw TransportError(std::string("cannot register the message type of ") + name);
    }
    dds::Topic* t = impl_->participant->create_topic(name, support.get_type_name(), dds::TOPIC_QOS_DEFAULT);
    if (!t) throw TransportError(std::string("cannot create the topic ") + name);
    return t;
  };
  impl_->transitions = topic(kTransitionsTopic, new CheckedType<msg::TransitionBatchPubSubType>());
  impl_->weights = topic(kWeightsTopic, new CheckedType<msg::NetworkWeightsPubSubType>());
  impl_->control = topic(kControlTopic, new CheckedType<msg::RunControlPubSubType>());
  impl_->stats = topic(kStatsTopic, new CheckedType<msg::ProcessStatsPubSubType>());
  dds::PublisherQos publisher_qos = impl_->participant->get_default_publisher_qos();
  dds::SubscriberQos subscriber_qos = impl_->participant->get_default_subscriber_qos();
  if (!options.partition.empty()) {
    const std::string partition = literalPartition(options.partition);
    publisher_qos.partition().clear();
    publisher_qos.partition().push_back(partition.c_str());
    subscriber_qos.partition().clear();
    subscriber_qos.partition().push_back(partition.c_str());
  }
  impl_->publisher = impl_->participant->create_publisher(publisher_qos);
  impl_->subscriber = impl_->participant->create_subscriber(subscriber_qos);
  if (!impl_->publisher || !impl_->subscriber) throw TransportError("cannot create the DDS publisher or subscriber");
}

Participant::~Participant() = default;

std::string literalPartition(const std::string& name) {
  std::string out = name;
  for (char& c : out) {
    if (c == '*' || c == '?' || c == '[' || c == ']' || c == '\\') c = '_';
  }
  return out;
}

namespace {

// Writes, retrying while a reliable history is full (write() times out after
// max_blocking_time): a sample is never dropped; gives up after about 10 minutes.
template <class Msg>
void writeWithRetry(dds::DataWriter* writer, Msg& sample, const std::string& what) {
  for (int attempt = 0;; ++attempt) {
    if (writer->write(&sample)) return;
    if (attempt == 600) throw TransportError(what + " could not be written for 10 minutes");
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

// Reliable, TRANSIENT_LOCAL, KEEP_LAST 1 per instance: the newest of each key
// reaches late joiners (weights, control, statistics).
dds::DataWriterQos durableWriterQos(dds::Publisher* publisher) {
  dds::DataWriterQos qos = publisher->get_default_datawriter_qos();
  qos.reliability().kind = dds::RELIABLE_RELIABILITY_QOS;
  qos.durability().kind = dds::TRANSIENT_LOCAL_DURABILITY_QOS;
  qos.history().kind = dds::KEEP_LAST_HISTORY_QOS;
  qos.history().depth = 1;
  return qos;
}

// `depth` samples per instance: more than 1 where every writer shares an instance
// (weights by owner, control), so that a stranger's sample, which the receiver then
// drops, cannot take the place of the real one before it is taken.
dds::DataReaderQos durableReaderQos(dds::Subscriber* subscriber, int depth = 1) {
  dds::DataReaderQos qos = subscriber->get_default_datareader_qos();
  qos.reliability().kind = dds::RELIABLE_RELIABILITY_QOS;
  qos.durability().kind = dds::TRANSIENT_LOCAL_DURABILITY_QOS;
  qos.history().kind = dds::KEEP_LAST_HISTORY_QOS;
  qos.history().depth = depth;
  return qos;
}

dds::DataWriter* makeWriter(Participant& participant, dds::Topic* Participant::Impl::*topic, const dds::DataWriterQos& qos,
                            const char* what, MatchedParticipants* listener = nullptr) {
  auto& p = participant.impl();
  dds::DataWriter* writer = listener
                                ? p.publisher->create_datawriter(p.*topic, qos, listener, dds::StatusMask::publication_matched())
                                : p.publisher->create_datawriter(p.*topic, qos);
  if (!writer) throw TransportError(std::string("cannot create the ") + what + " writer");
  return writer;
}

// A reader that its owner's thread waits on (data-available), never a listener.
struct WaitingReader {
  dds::DataReader* reader = nullptr;
  dds::WaitSet waitset;

  WaitingReader(Participant& participant, dds::Topic* Participant::Impl::*topic, const dds::DataReaderQos& qos,
                const char* what) {
    auto& p = participant.impl();
    reader = p.subscriber->create_datareader(p.*topic, qos);
    if (!reader) throw TransportError(std::string("cannot create the ") + what + " reader");
    reader->get_statuscondition().set_enabled_statuses(dds::StatusMask::data_available());
    waitset.attach_condition(reader->get_statuscondition());
  }
  /// Waits up to `wait`, then calls f(sample) for every valid sample available.
  template <class Msg, class F>
  void takeAll(Msg& sample, std::chrono::milliseconds wait, F&& f) {
    waitUpTo(waitset, wait);
    dds::SampleInfo info;
    while (reader->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
      if (info.valid_data) f(sample);
    }
  }
};

}  // namespace

// ---- transitions ---------------------------------------------------------------

namespace {

// Each array of a batch beside the message's, in rl::forEachArray's order: f(batch
// array, message array). The IDL sequences are std::vectors of the same element
// types; the one difference in name is `value`, the IDL's `state_value`.
template <class Batch, class F>
void forEachArrayOf(Batch& b, msg::TransitionBatch& m, F&& f) {
  f(b.env, m.env());
  f(b.episode, m.episode());
  f(b.node, m.node());
  f(b.obs, m.obs());
  f(b.next_obs, m.next_obs());
  f(b.action, m.action());
  f(b.reward, m.reward());
  f(b.flags, m.flags());
  f(b.mask, m.mask());
  f(b.next_mask, m.next_mask());
  f(b.log_prob, m.log_prob());
  f(b.value, m.state_value());
  f(b.conditions, m.conditions());
  f(b.next_conditions, m.next_conditions());
  f(b.policy_version, m.policy_version());
  f(b.estimator_version, m.estimator_version());
}

void toMessage(const rl::TransitionBatch& b, const std::string& actor, std::uint64_t sequence, std::uint32_t stage,
               msg::TransitionBatch& m) {
  m.actor(actor);
  m.batch_seq(sequence);
  m.stage(stage);
  m.observations(static_cast<std::uint32_t>(b.observations));
  m.mask_words(static_cast<std::uint32_t>(b.mask_words));
  forEachArrayOf(b, m, [](const auto& from, auto& to) { copyIn(to, from); });
}

// Moves the arrays out of `m` into `b`: nothing is copied, and `m`'s arrays are left empty.
void takeBuffers(msg::TransitionBatch& m, rl::TransitionBatch& b) {
  forEachArrayOf(b, m, [](auto& to, auto& from) { to = std::move(from); });
}

ReceivedTransitions fromMessage(msg::TransitionBatch&& m) {
  ReceivedTransitions r;
  r.actor = m.actor();
  r.sequence = m.batch_seq();
  r.stage = m.stage();
  r.batch.observations = static_cast<int>(m.observations());
  r.batch.mask_words = static_cast<int>(m.mask_words());
  takeBuffers(m, r.batch);
  // Not checked here: every consumer puts each sample through its BatchGate
  // (TransitionBatch::problem), which drops a malformed one, names its sender and
  // counts it; a throw here would lose the samples taken with it.
  return r;
}

// The reverse: a batch's arrays become the message's. The reader lends a recycled
// batch's, so that deserialising reuses their memory instead of allocating; the
// writer lends the batch it sends, for the write.
void lendBuffers(rl::TransitionBatch&& b, msg::TransitionBatch& m) {
  forEachArrayOf(b, m, [](auto& from, auto& to) { to = std::move(from); });
}

}  // namespace

std::vector<std::uint8_t> encodeTransitionSample(const rl::TransitionBatch& batch, const std::string& actor,
                                                 std::uint64_t sequence, std::uint32_t stage) {
  checkTransitionBatch(batch, "actor " + actor + " batch " + std::to_string(sequence));
  msg::TransitionBatch m;
  toMessage(batch, actor, sequence, stage, m);
  msg::TransitionBatchPubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&m)());
  if (!type.serialize(&m, &payload)) throw TransportError("a TransitionBatch sample that does not serialize");
  return {payload.data, payload.data + payload.length};
}

ReceivedTransitions decodeTransitionSample(std::span<const std::uint8_t> serialized) {
  CheckedType<msg::TransitionBatchPubSubType> type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(serialized.size()));
  std::copy(serialized.begin(), serialized.end(), payload.data);
  payload.length = static_cast<std::uint32_t>(serialized.size());
  msg::TransitionBatch m;
  if (!type.deserialize(&payload, &m)) {
    throw TransportError("a TransitionBatch sample of " + std::to_string(serialized.size()) + " bytes that does not deserialize");
  }
  return fromMessage(std::move(m));
}

struct TransitionPublisher::Impl {
  dds::DataWriter* writer = nullptr;
  MatchedParticipants* readers = nullptr;  // owned by the participant
  std::string actor;
  std::uint64_t next = 0;
  msg::TransitionBatch sample;
};

TransitionPublisher::TransitionPublisher(Participant& participant, std::string actor, std::uint64_t first_sequence)
    : impl_(std::make_unique<Impl>()) {
  impl_->next = first_sequence;
  dds::DataWriterQos qos = participant.impl().publisher->get_default_datawriter_qos();
  qos.reliability().kind = dds::RELIABLE_RELIABILITY_QOS;
  qos.reliability().max_blocking_time = {1, 0};
  // Transient-local: the newest 64 batches reach a reader that joins late, so a
  // restarted feasibility trainer gets those its predecessor had received but not
  // yet logged (DDS acknowledged them on arrival); its log refuses the rest as
  // duplicates.
  qos.durability().kind = dds::TRANSIENT_LOCAL_DURABILITY_QOS;
  qos.history().kind = dds::KEEP_ALL_HISTORY_QOS;
  qos.resource_limits().max_samples = 64;
  qos.resource_limits().max_instances = 1;
  qos.resource_limits().max_samples_per_instance = 64;
  impl_->readers = participant.impl().writer_listeners.emplace_back(std::make_unique<MatchedParticipants>()).get();
  impl_->writer = makeWriter(participant, &Participant::Impl::transitions, qos, "transitions", impl_->readers);
  impl_->actor = std::move(actor);
}

TransitionPublisher::~TransitionPublisher() = default;

void TransitionPublisher::publish(rl::TransitionBatch& b, std::uint32_t stage) {
  checkTransitionBatch(b, "actor " + impl_->actor + " batch " + std::to_string(impl_->next));
  msg::TransitionBatch& m = impl_->sample;
  m.actor(impl_->actor);
  m.batch_seq(impl_->next);
  m.stage(stage);
  m.observations(static_cast<std::uint32_t>(b.observations));
  m.mask_words(static_cast<std::uint32_t>(b.mask_words));
  lendBuffers(std::move(b), m);
  struct GiveBack {  // the arrays go back to the caller's batch, even if the write throws
    msg::TransitionBatch& m;
    rl::TransitionBatch& b;
    ~GiveBack() { takeBuffers(m, b); }
  } give_back{m, b};
  writeWithRetry(impl_->writer, m, "actor " + impl_->actor + ": transitions");
  ++impl_->next;
}

void TransitionPublisher::publish(const rl::TransitionBatch& b, std::uint32_t stage) {
  checkTransitionBatch(b, "actor " + impl_->actor + " batch " + std::to_string(impl_->next));
  msg::TransitionBatch& m = impl_->sample;
  toMessage(b, impl_->actor, impl_->next, stage, m);
  writeWithRetry(impl_->writer, m, "actor " + impl_->actor + ": transitions");
  ++impl_->next;
}

std::uint64_t TransitionPublisher::published() const { return impl_->next; }

bool TransitionPublisher::waitForAcknowledgments(std::chrono::milliseconds limit) {
  return impl_->writer->wait_for_acknowledgments(ddsDuration(limit)) == ReturnCode_t::RETCODE_OK;
}

std::vector<std::string> TransitionPublisher::readerParticipants() const { return impl_->readers->list(); }

int TransitionPublisher::matchedReaders() const {
  dds::PublicationMatchedStatus s;
  impl_->writer->get_publication_matched_status(s);
  return s.current_count;
}

namespace {
dds::DataReaderQos transitionsReaderQos(Participant& participant) {
  dds::DataReaderQos qos = participant.impl().subscriber->get_default_datareader_qos();
  qos.reliability().kind = dds::RELIABLE_RELIABILITY_QOS;
  qos.durability().kind = dds::TRANSIENT_LOCAL_DURABILITY_QOS;
  qos.history().kind = dds::KEEP_ALL_HISTORY_QOS;
  return qos;
}
}  // namespace

struct TransitionSubscriber::Impl {
  explicit Impl(Participant& p) : in(p, &Participant::Impl::transitions, transitionsReaderQos(p), "transitions") {}
  WaitingReader in;
  msg::TransitionBatch sample;
  bool sample_has_buffers = false;         ///< false after its arrays were moved into a taken batch
  std::vector<rl::TransitionBatch> spare;  ///< recycled batches whose memory the next samples reuse
};

TransitionSubscriber::TransitionSubscriber(Participant& participant) : impl_(std::make_unique<Impl>(participant)) {}

TransitionSubscriber::~TransitionSubscriber() = default;

std::vector<ReceivedTransitions> TransitionSubscriber::take(std::chrono::milliseconds wait) {
  std::vector<ReceivedTransitions> out;
  Impl& i = *impl_;
  waitUpTo(i.in.waitset, wait);
  dds::SampleInfo info;
  for (;;) {
    if (!i.sample_has_buffers && !i.spare.empty()) {
      lendBuffers(std::move(i.spare.back()), i.sample);
      i.spare.pop_back();
    }
    i.sample_has_buffers = true;
    if (i.in.reader->take_next_sample(&i.sample, &info) != ReturnCode_t::RETCODE_OK) break;
    if (!info.valid_data) continue;
    out.push_back(fromMessage(std::move(i.sample)));
    i.sample_has_buffers = false;
  }
  return out;
}

void TransitionSubscriber::recycle(rl::TransitionBatch&& batch) {
  // Enough for a take's worth of batches; beyond it the memory goes back to the heap.
  constexpr std::size_t kSpareBatches = 64;
  if (impl_->spare.size() < kSpareBatches) impl_->spare.push_back(std::move(batch));
}

namespace {
int matchedWritersOf(dds::DataReader* reader) {
  dds::SubscriptionMatchedStatus s;
  reader->get_subscription_matched_status(s);
  return s.current_count;
}
}  // namespace

int TransitionSubscriber::matchedWriters() const { return matchedWritersOf(impl_->in.reader); }

// ---- weights -------------------------------------------------------------------

struct WeightsPublisher::Impl {
  dds::DataWriter* writer = nullptr;
  msg::NetworkWeights sample;
};

WeightsPublisher::WeightsPublisher(Participant& participant) : impl_(std::make_unique<Impl>()) {
  impl_->writer = makeWriter(participant, &Participant::Impl::weights, durableWriterQos(participant.impl().publisher), "weights");
}

WeightsPublisher::~WeightsPublisher() = default;

void WeightsPublisher::publish(const std::string& owner, const nn::ParameterSnapshot& s, std::uint32_t stage) {
  msg::NetworkWeights& m = impl_->sample;
  m.owner(owner);
  m.version(s.version);
  m.signature(s.signature);
  m.stage(stage);
  copyIn(m.values(), s.values);
  writeWithRetry(impl_->writer, m, "weights of " + owner);
}

struct WeightsSubscriber::Impl {
  // 4 an owner: an actor waiting for a version would otherwise wait for ever if a
  // stranger's sample took its place. They are taken at once, so the depth bounds
  // memory only in bursts.
  explicit Impl(Participant& p) : in(p, &Participant::Impl::weights, durableReaderQos(p.impl().subscriber, 4), "weights") {}
  WaitingReader in;
  msg::NetworkWeights sample;
};

WeightsSubscriber::WeightsSubscriber(Participant& participant) : impl_(std::make_unique<Impl>(participant)) {}

WeightsSubscriber::~WeightsSubscriber() = default;

int WeightsSubscriber::matchedWriters() const { return matchedWritersOf(impl_->in.reader); }

std::vector<ReceivedWeights> WeightsSubscriber::take(std::chrono::milliseconds wait) {
  std::vector<ReceivedWeights> out;
  impl_->in.takeAll(impl_->sample, wait, [&](const msg::NetworkWeights& m) {
    ReceivedWeights r;
    r.owner = m.owner();
    r.stage = m.stage();
    r.snapshot.version = m.version();
    r.snapshot.signature = m.signature();
    copyIn(r.snapshot.values, m.values());
    out.push_back(std::move(r));
  });
  return out;
}

// ---- run control ---------------------------------------------------------------

struct ControlPublisher::Impl {
  dds::DataWriter* writer = nullptr;
  msg::RunControl sample;
};

ControlPublisher::ControlPublisher(Participant& participant) : impl_(std::make_unique<Impl>()) {
  impl_->writer = makeWriter(participant, &Participant::Impl::control, durableWriterQos(participant.impl().publisher), "control");
}

ControlPublisher::~ControlPublisher() = default;

void ControlPublisher::publish(const RunControl& c) {
  msg::RunControl& m = impl_->sample;
  m.run(c.run);
  m.stage(c.stage);
  m.learning_controller(c.learning_controller);
  m.stop(c.stop);
  m.controllers().clear();
  m.policy_versions().clear();
  for (const auto& [controller, version] : c.policy_versions) {
    m.controllers().push_back(controller);
    m.policy_versions().push_back(version);
  }
  m.learner_incarnation(c.learner_incarnation);
  writeWithRetry(impl_->writer, m, "run control");
}

struct ControlSubscriber::Impl {
  // 16: control is one topic instance for every writer (it has no key).
  explicit Impl(Participant& p) : in(p, &Participant::Impl::control, durableReaderQos(p.impl().subscriber, 16), "control") {}
  WaitingReader in;
  msg::RunControl sample;
  long malformed = 0;
};

ControlSubscriber::ControlSubscriber(Participant& participant) : impl_(std::make_unique<Impl>(participant)) {}

ControlSubscriber::~ControlSubscriber() = default;

long ControlSubscriber::malformed() const { return impl_->malformed; }

int ControlSubscriber::matchedWriters() const { return matchedWritersOf(impl_->in.reader); }

std::vector<RunControl> ControlSubscriber::take(std::chrono::milliseconds wait) {
  std::vector<RunControl> out;
  impl_->in.takeAll(impl_->sample, wait, [&](const msg::RunControl& m) {
    if (m.controllers().size() != m.policy_versions().size()) {
      ++impl_->malformed;  // cannot be read as a RunControl: dropped, counted
      return;
    }
    RunControl c;
    c.run = m.run();
    c.stage = m.stage();
    c.learning_controller = m.learning_controller();
    c.stop = m.stop();
    c.learner_incarnation = m.learner_incarnation();
    for (std::size_t i = 0; i < m.controllers().size(); ++i)
      c.policy_versions.emplace_back(m.controllers()[i], m.policy_versions()[i]);
    out.push_back(std::move(c));
  });
  return out;
}

// ---- statistics ----------------------------------------------------------------

struct StatsPublisher::Impl {
  dds::DataWriter* writer = nullptr;
  MatchedParticipants* readers = nullptr;  // owned by the participant
  msg::ProcessStats sample;
};

StatsPublisher::StatsPublisher(Participant& participant) : impl_(std::make_unique<Impl>()) {
  impl_->readers = participant.impl().writer_listeners.emplace_back(std::make_unique<MatchedParticipants>()).get();
  impl_->writer =
      makeWriter(participant, &Participant::Impl::stats, durableWriterQos(participant.impl().publisher), "stats", impl_->readers);
}

bool StatsPublisher::acknowledgedBy(const std::vector<std::string>& participants, std::chrono::milliseconds limit) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  auto allMatched = [&] {
    return std::all_of(participants.begin(), participants.end(),
                       [&](const std::string& p) { return impl_->readers->contains(p); });
  };
  while (!allMatched()) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  // Matched on this side; an acknowledgment comes only from a reader that matched this writer too.
  const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
  return impl_->writer->wait_for_acknowledgments(ddsDuration(left)) == ReturnCode_t::RETCODE_OK;
}

StatsPublisher::~StatsPublisher() = default;

void StatsPublisher::publish(const ProcessStats& s) {
  msg::ProcessStats& m = impl_->sample;
  m.process(s.process);
  m.run(s.run);
  m.stage(s.stage);
  m.env_steps(s.env_steps);
  m.episodes(s.episodes);
  m.successes(s.successes);
  m.violations(s.violations);
  m.policy_version(s.policy_version);
  m.estimator_version(s.estimator_version);
  m.batches_published(s.batches_published);
  m.controller_steps(s.controller_steps);
  m.stage_steps(s.stage_steps);
  m.eval_success(s.eval_success);
  m.steps_per_second(s.steps_per_second);
  m.finished(s.finished);
  m.episode_return_sum(s.episode_return_sum);
  m.mask_fallbacks(s.mask_fallbacks);
  m.violations_by_stage(s.violations_by_stage);
  m.active_nodes(s.active_nodes);
  m.node_steps(s.node_steps);
  m.queue_depth(s.queue_depth);
  m.supersedes(s.supersedes);
  writeWithRetry(impl_->writer, m, "statistics of " + s.process);
}

struct StatsSubscriber::Impl {
  explicit Impl(Participant& p) : in(p, &Participant::Impl::stats, durableReaderQos(p.impl().subscriber), "stats") {}
  WaitingReader in;
  msg::ProcessStats sample;
};

StatsSubscriber::StatsSubscriber(Participant& participant) : impl_(std::make_unique<Impl>(participant)) {}

StatsSubscriber::~StatsSubscriber() = default;

std::vector<ProcessStats> StatsSubscriber::take(std::chrono::milliseconds wait) {
  std::vector<ProcessStats> out;
  impl_->in.takeAll(impl_->sample, wait, [&](const msg::ProcessStats& m) {
    ProcessStats s;
    s.process = m.process();
    s.run = m.run();
    s.stage = m.stage();
    s.env_steps = m.env_steps();
    s.episodes = m.episodes();
    s.successes = m.successes();
    s.violations = m.violations();
    s.policy_version = m.policy_version();
    s.estimator_version = m.estimator_version();
    s.batches_published = m.batches_published();
    s.controller_steps = m.controller_steps();
    s.stage_steps = m.stage_steps();
    s.eval_success = m.eval_success();
    s.steps_per_second = m.steps_per_second();
    s.finished = m.finished();
    s.episode_return_sum = m.episode_return_sum();
    s.mask_fallbacks = m.mask_fallbacks();
    s.violations_by_stage = m.violations_by_stage();
    s.active_nodes = m.active_nodes();
    s.node_steps = m.node_steps();
    s.queue_depth = m.queue_depth();
    s.supersedes = m.supersedes();
    out.push_back(std::move(s));
  });
  return out;
}

}  // namespace cbtrl::transport
