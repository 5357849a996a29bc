// The only Fast DDS code outside transport/, on purpose: it measures what the
// wrapper costs against DDS itself.
#include "bare_dds_pair.h"

#include <fastdds/dds/core/condition/WaitSet.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <chrono>
#include <stdexcept>
#include <thread>

#include "cbtrl_messagesPubSubTypes.h"

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

namespace {

struct Side {
  fdds::DomainParticipant* participant = nullptr;
  fdds::Topic* topic = nullptr;
  explicit Side(int domain) {
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    participant = factory->create_participant(domain, factory->get_default_participant_qos());
    if (!participant) throw std::runtime_error("bare DDS: no participant");
    fdds::TypeSupport type(new cbtrl::msg::TransitionBatchPubSubType());
    type.register_type(participant);
    topic = participant->create_topic("bench/bare_transitions", type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  }
  ~Side() {
    participant->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant);
  }
};

void loadProfiles(const std::string& profiles_file) {
  if (fdds::DomainParticipantFactory::get_instance()->load_XML_profiles_file(profiles_file) != ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error("bare DDS: cannot load " + profiles_file);
  }
}

// The transport's transitions QoS: reliable, keep-all, the writer's history 64 batches.
fdds::DataWriter* makeWriter(Side& side) {
  fdds::Publisher* publisher = side.participant->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  fdds::DataWriterQos wq = publisher->get_default_datawriter_qos();
  wq.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
  wq.reliability().max_blocking_time = {1, 0};
  wq.history().kind = fdds::KEEP_ALL_HISTORY_QOS;
  wq.resource_limits().max_samples = 64;
  wq.resource_limits().max_instances = 1;
  wq.resource_limits().max_samples_per_instance = 64;
  fdds::DataWriter* writer = publisher->create_datawriter(side.topic, wq);
  if (!writer) throw std::runtime_error("bare DDS: no writer");
  return writer;
}

fdds::DataReader* makeReader(Side& side) {
  fdds::Subscriber* subscriber = side.participant->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  fdds::DataReaderQos rq = subscriber->get_default_datareader_qos();
  rq.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
  rq.history().kind = fdds::KEEP_ALL_HISTORY_QOS;
  fdds::DataReader* reader = subscriber->create_datareader(side.topic, rq);
  if (!reader) throw std::runtime_error("bare DDS: no reader");
  return reader;
}

void waitForReader(fdds::DataWriter* writer) {
  for (fdds::PublicationMatchedStatus s; writer->get_publication_matched_status(s), s.current_count == 0;) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

// Filled once: the bare pair pays no conversion.
cbtrl::msg::TransitionBatch sampleOf(int transitions) {
  cbtrl::msg::TransitionBatch m;
  const auto n = static_cast<std::size_t>(transitions);
  m.actor("bare");
  m.observations(4);
  m.mask_words(1);
  m.env().assign(n, 0);
  m.episode().assign(n, 0);
  m.node().assign(n, 2);
  m.obs().assign(4 * n, 0.1f);
  m.next_obs().assign(4 * n, 0.2f);
  m.action().assign(n, 12);
  m.reward().assign(n, -0.01f);
  m.flags().assign(n, 0);
  m.mask().assign(n, (1u << 25) - 1);
  m.next_mask().assign(n, (1u << 25) - 1);
  m.log_prob().assign(n, -3.2f);
  m.state_value().assign(n, 0.5f);
  m.conditions().assign(n, 1);
  m.next_conditions().assign(n, 1);
  m.policy_version().assign(n, 1);
  m.estimator_version().assign(n, 1);
  return m;
}

void writeAll(fdds::DataWriter* writer, cbtrl::msg::TransitionBatch& m, int batches) {
  for (int k = 0; k < batches; ++k) {
    m.batch_seq(static_cast<std::uint64_t>(k));
    while (!writer->write(&m)) std::this_thread::sleep_for(std::chrono::milliseconds(1));  // full history: retry
  }
}

void takeAll(fdds::DataReader* reader, int batches) {
  fdds::WaitSet waitset;
  reader->get_statuscondition().set_enabled_statuses(fdds::StatusMask::data_available());
  waitset.attach_condition(reader->get_statuscondition());
  cbtrl::msg::TransitionBatch in;
  fdds::SampleInfo info;
  fdds::ConditionSeq active;
  for (int received = 0; received < batches;) {
    waitset.wait(active, eprosima::fastrtps::Duration_t(0, 100000000));
    while (reader->take_next_sample(&in, &info) == ReturnCode_t::RETCODE_OK) received += info.valid_data;
  }
}

}  // namespace

double bareDdsTransitionRate(int domain, int transitions, int batches, const std::string& profiles_file) {
  loadProfiles(profiles_file);
  Side writer_side(domain), reader_side(domain);
  fdds::DataWriter* writer = makeWriter(writer_side);
  fdds::DataReader* reader = makeReader(reader_side);
  waitForReader(writer);
  cbtrl::msg::TransitionBatch m = sampleOf(transitions);
  std::thread taker([&] { takeAll(reader, batches); });
  const auto start = std::chrono::steady_clock::now();
  writeAll(writer, m, batches);
  taker.join();
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return batches / s;
}

void bareDdsWriter(int domain, int transitions, int batches, const std::string& profiles_file,
                   const std::function<void()>& started) {
  loadProfiles(profiles_file);
  Side side(domain);
  fdds::DataWriter* writer = makeWriter(side);
  waitForReader(writer);
  cbtrl::msg::TransitionBatch m = sampleOf(transitions);
  started();
  writeAll(writer, m, batches);
  writer->wait_for_acknowledgments({60, 0});
}

void bareDdsReader(int domain, int batches, const std::string& profiles_file) {
  loadProfiles(profiles_file);
  Side side(domain);
  takeAll(makeReader(side), batches);
}
