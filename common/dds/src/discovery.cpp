#include "kairos/dds/discovery.hpp"

#include <algorithm>

#include <fastdds/rtps/builtin/data/ParticipantProxyData.h>
#include <fastdds/rtps/builtin/data/ReaderProxyData.h>
#include <fastdds/rtps/builtin/data/WriterProxyData.h>
#include <fastdds/rtps/participant/ParticipantDiscoveryInfo.h>
#include <fastdds/rtps/reader/ReaderDiscoveryInfo.h>
#include <fastdds/rtps/writer/WriterDiscoveryInfo.h>

#include <sstream>

namespace kairos::dds {
namespace rtps = eprosima::fastrtps::rtps;

namespace {
std::string prefix_of(const rtps::GuidPrefix_t& p) {
  std::ostringstream s;
  s << p;
  return s.str();
}
bool matches(const std::string& pattern, const std::string& name) {
  // Fast DDS partitions accept fnmatch patterns; Kairos uses only "kairos.*" and exact names.
  if (!pattern.empty() && pattern.back() == '*') return name.rfind(pattern.substr(0, pattern.size() - 1), 0) == 0;
  return pattern == name;
}
}  // namespace

bool DiscoveryObserver::in_partition(const std::vector<std::string>& names) const {
  if (partition_.empty()) return true;
  for (const auto& n : names)
    if (matches(partition_, n) || matches(n, partition_)) return true;
  return false;
}

void DiscoveryObserver::on_participant_discovery(eprosima::fastdds::dds::DomainParticipant*,
                                                 rtps::ParticipantDiscoveryInfo&& info) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto& node = nodes_[prefix_of(info.info.m_guid.guidPrefix)];
  node.name = info.info.m_participantName.to_string();
  if (info.status == rtps::ParticipantDiscoveryInfo::REMOVED_PARTICIPANT) node.left = "disposed";
  if (info.status == rtps::ParticipantDiscoveryInfo::DROPPED_PARTICIPANT) node.left = "lease expired";
}

void DiscoveryObserver::on_subscriber_discovery(eprosima::fastdds::dds::DomainParticipant*,
                                                rtps::ReaderDiscoveryInfo&& info) {
  if (info.status != rtps::ReaderDiscoveryInfo::DISCOVERED_READER) return;
  if (!in_partition(info.info.m_qos.m_partition.names())) return;
  std::lock_guard<std::mutex> lock(mutex_);
  nodes_[prefix_of(info.info.guid().guidPrefix)].readers.insert(info.info.topicName().to_string());
}

void DiscoveryObserver::on_publisher_discovery(eprosima::fastdds::dds::DomainParticipant*,
                                               rtps::WriterDiscoveryInfo&& info) {
  if (info.status != rtps::WriterDiscoveryInfo::DISCOVERED_WRITER) return;
  if (!in_partition(info.info.m_qos.m_partition.names())) return;
  std::lock_guard<std::mutex> lock(mutex_);
  nodes_[prefix_of(info.info.guid().guidPrefix)].writers.insert(info.info.topicName().to_string());
}

std::string DiscoveryObserver::name_of(const std::string& guid_prefix) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = nodes_.find(guid_prefix);
  return it == nodes_.end() ? std::string() : it->second.name;
}

std::vector<std::string> DiscoveryObserver::names_of(const std::vector<std::string>& guid_prefixes) const {
  std::vector<std::string> out;
  for (const auto& p : guid_prefixes) out.push_back(name_of(p));
  return out;
}

bool DiscoveryObserver::present(const std::string& name) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return std::any_of(nodes_.begin(), nodes_.end(), [&](const auto& n) { return n.second.name == name && n.second.left.empty(); });
}

nlohmann::json DiscoveryObserver::graph() const {
  std::lock_guard<std::mutex> lock(mutex_);
  nlohmann::json g = nlohmann::json::object();
  for (const auto& [prefix, node] : nodes_) {
    if (node.readers.empty() && node.writers.empty()) continue;
    const std::string name = node.name.empty() ? prefix : node.name;
    g[name] = {{"readers", node.readers}, {"writers", node.writers}, {"guid_prefix", prefix}};
    if (!node.left.empty()) g[name]["left"] = node.left;
  }
  return g;
}

}  // namespace kairos::dds
