#pragma once
// Participant settings for runs across hosts (Network::Udp): UDPv4 on a chosen
// interface with no shared memory, and discovery through Fast DDS Discovery
// Servers instead of multicast (docs/deploy.md).

#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>

#include <condition_variable>
#include <mutex>
#include <set>

#include "cbtrl/transport/transport.h"

namespace cbtrl::transport {

/// Applies Network::Udp and the discovery servers of `options` to `qos`.
void applyNetworkSettings(eprosima::fastdds::dds::DomainParticipantQos& qos, const TransportOptions& options);

/// Notes the discovery servers a client participant has found, so that its
/// creator can wait for one with a bound.
class ServerDiscoveryListener : public eprosima::fastdds::dds::DomainParticipantListener {
 public:
  explicit ServerDiscoveryListener(const std::vector<DiscoveryServer>& servers);
  void on_participant_discovery(eprosima::fastdds::dds::DomainParticipant* participant,
                                eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override;
  /// True once a server answered; false after `timeout` without one.
  bool waitForServer(std::chrono::seconds timeout);

 private:
  std::set<eprosima::fastrtps::rtps::GuidPrefix_t> prefixes_;
  std::mutex mutex_;
  std::condition_variable found_;
  bool answered_ = false;
};

}  // namespace cbtrl::transport
