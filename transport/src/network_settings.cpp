#include "network_settings.h"

#include <fastdds/rtps/attributes/ServerAttributes.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

#include <arpa/inet.h>
#include <netdb.h>

#include <cctype>
#include <charconv>
#include <sstream>

namespace cbtrl::transport {

namespace rtps = eprosima::fastrtps::rtps;

Network parseNetwork(const std::string& word) {
  if (word == "local") return Network::Local;
  if (word == "udp") return Network::Udp;
  throw TransportError("network '" + word + "': expected local (this host: shared memory + 127.0.0.1) or udp (across hosts)");
}

namespace {
bool isIpv4(const std::string& text) {
  in_addr a{};
  return ::inet_pton(AF_INET, text.c_str(), &a) == 1;
}

// A host name (a Kubernetes Service, a compose service) as its first IPv4 address; empty if it does not resolve.
std::string resolveIpv4(const std::string& host) {
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_DGRAM;
  addrinfo* found = nullptr;
  if (::getaddrinfo(host.c_str(), nullptr, &hints, &found) != 0 || !found) return {};
  char text[INET_ADDRSTRLEN] = {};
  ::inet_ntop(AF_INET, &reinterpret_cast<sockaddr_in*>(found->ai_addr)->sin_addr, text, sizeof text);
  ::freeaddrinfo(found);
  return text;
}

bool isHostName(const std::string& text) {
  if (text.empty() || text.size() > 253) return false;
  for (const char c : text) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '.') return false;
  }
  return true;
}
}  // namespace

std::vector<DiscoveryServer> parseDiscoveryServers(const std::string& list) {
  std::vector<DiscoveryServer> out;
  std::string entry;
  std::istringstream in(list);
  int id = 0;
  while (std::getline(in, entry, list.find(';') != std::string::npos ? ';' : ',')) {
    const std::size_t b = entry.find_first_not_of(" \t"), e = entry.find_last_not_of(" \t");
    entry = b == std::string::npos ? "" : entry.substr(b, e - b + 1);
    if (entry.empty()) {  // ROS_DISCOVERY_SERVER's ";;" skips an id
      ++id;
      continue;
    }
    DiscoveryServer s;
    s.id = id++;
    const std::size_t colon = entry.rfind(':');
    s.ip = entry.substr(0, colon);
    if (colon != std::string::npos) {
      const std::string port = entry.substr(colon + 1);
      const auto [end, ec] = std::from_chars(port.data(), port.data() + port.size(), s.port);
      if (ec != std::errc() || end != port.data() + port.size() || s.port < 1 || s.port > 65535) {
        throw TransportError("discovery server '" + entry + "': the port must be 1..65535");
      }
    }
    if (!isIpv4(s.ip)) {
      if (!isHostName(s.ip)) throw TransportError("discovery server '" + entry + "': expected HOST:PORT, e.g. 10.0.0.5:11811");
      const std::string ip = resolveIpv4(s.ip);
      if (ip.empty())
        throw TransportError("discovery server '" + entry + "': the name " + s.ip + " does not resolve to an IPv4 address");
      s.ip = ip;
    }
    if (s.id > 255) throw TransportError("discovery server list '" + list + "': at most 256 servers");
    out.push_back(s);
  }
  if (out.empty()) throw TransportError("discovery server list '" + list + "' names no server");
  return out;
}

void applyNetworkSettings(eprosima::fastdds::dds::DomainParticipantQos& qos, const TransportOptions& o) {
  if (o.network == Network::Local) {
    if (!o.discovery_servers.empty())
      throw TransportError("a Discovery Server needs network udp (it is not on this host's shared memory)");
    return;
  }
  if (!o.interface_address.empty() && !isIpv4(o.interface_address)) {
    throw TransportError("interface '" + o.interface_address + "': expected an IPv4 address of this host");
  }
  // Shared memory only reaches this host; across hosts every byte goes by UDP.
  qos.transport().use_builtin_transports = false;
  qos.transport().user_transports.clear();
  auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
  if (!o.interface_address.empty()) {
    udp->interfaceWhiteList.emplace_back(o.interface_address);
    // Fast DDS sends to a peer on this host by 127.0.0.1 (it rewrites the host's own
    // addresses to loopback): without it, processes sharing a host never meet.
    if (o.interface_address != "127.0.0.1") udp->interfaceWhiteList.emplace_back("127.0.0.1");
  }
  udp->sendBufferSize = 4 * 1024 * 1024;
  udp->receiveBufferSize = 4 * 1024 * 1024;
  qos.transport().user_transports.push_back(udp);
  if (o.discovery_servers.empty()) return;
  auto& discovery = qos.wire_protocol().builtin.discovery_config;
  discovery.discoveryProtocol = rtps::DiscoveryProtocol_t::CLIENT;
  // Ask the servers again soon after a network cut: the default is every 450 ms.
  discovery.discoveryServer_client_syncperiod = eprosima::fastrtps::Duration_t(0, 250'000'000);
  for (const DiscoveryServer& s : o.discovery_servers) {
    rtps::RemoteServerAttributes server;
    if (!rtps::get_server_client_default_guidPrefix(s.id, server.guidPrefix)) {
      throw TransportError("discovery server id " + std::to_string(s.id) + " has no default GUID prefix");
    }
    rtps::Locator_t locator;
    rtps::IPLocator::setIPv4(locator, s.ip);
    locator.port = static_cast<std::uint32_t>(s.port);
    server.metatrafficUnicastLocatorList.push_back(locator);
    discovery.m_DiscoveryServers.push_back(server);
  }
}

ServerDiscoveryListener::ServerDiscoveryListener(const std::vector<DiscoveryServer>& servers) {
  for (const DiscoveryServer& s : servers) {
    rtps::GuidPrefix_t prefix;
    if (rtps::get_server_client_default_guidPrefix(s.id, prefix)) prefixes_.insert(prefix);
  }
}

void ServerDiscoveryListener::on_participant_discovery(eprosima::fastdds::dds::DomainParticipant*,
                                                       rtps::ParticipantDiscoveryInfo&& info) {
  if (info.status != rtps::ParticipantDiscoveryInfo::DISCOVERED_PARTICIPANT) return;
  if (!prefixes_.count(info.info.m_guid.guidPrefix)) return;
  std::lock_guard lock(mutex_);
  answered_ = true;
  found_.notify_all();
}

bool ServerDiscoveryListener::waitForServer(std::chrono::seconds timeout) {
  std::unique_lock lock(mutex_);
  return found_.wait_for(lock, timeout, [&] { return answered_; });
}

}  // namespace cbtrl::transport
