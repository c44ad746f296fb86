#pragma once
// What DDS discovery says about a running system: every participant by name
// with the topics of its readers and writers, in one run's partition. This is
// how a test checks that the communication graph is the set of subscriptions.
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <nlohmann/json.hpp>

#include "kairos/dds/participant.hpp"
#include "kairos/dds/step_protocol.hpp"

namespace kairos::dds {

class DiscoveryObserver : public eprosima::fastdds::dds::DomainParticipantListener {
 public:
  /// Keeps only endpoints whose partitions include `partition` (empty: all).
  explicit DiscoveryObserver(std::string partition) : partition_(std::move(partition)) {}

  void on_participant_discovery(eprosima::fastdds::dds::DomainParticipant*,
                                eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override;
  void on_subscriber_discovery(eprosima::fastdds::dds::DomainParticipant*,
                               eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override;
  void on_publisher_discovery(eprosima::fastdds::dds::DomainParticipant*,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override;

  /// {"<participant name>": {"readers": [...], "writers": [...], "guid_prefix": "..."}, ...},
  /// with "left": "disposed" (it said goodbye) or "lease expired" (it went
  /// silent) for a participant that has gone.
  nlohmann::json graph() const;
  /// The name of the participant with this GUID prefix (as graph() writes
  /// it), empty when it was never discovered.
  std::string name_of(const std::string& guid_prefix) const;
  /// name_of each prefix (Writer::matched_reader_participants), in order.
  std::vector<std::string> names_of(const std::vector<std::string>& guid_prefixes) const;
  /// A participant of this name was discovered and has not left.
  bool present(const std::string& name) const;

 private:
  struct Node {
    std::string name;
    std::set<std::string> readers, writers;
    std::string left;
  };
  bool in_partition(const std::vector<std::string>& names) const;
  std::string partition_;
  mutable std::mutex mutex_;
  std::map<std::string, Node> nodes_;  ///< by GUID prefix
};

/// A start-up barrier's list for one writer: readers_not_matched
/// (step_protocol.hpp) of the participants `seen` names behind the readers
/// `writer` has matched.
template <class T>
std::vector<std::string> readers_not_matched(const Writer<T>& writer, const DiscoveryObserver& seen,
                                             const std::vector<std::string>& expected, int others = 0,
                                             const std::string& others_are = "other reader(s)") {
  return readers_not_matched(seen.names_of(writer.matched_reader_participants()), expected, writer.topic(), others, others_are);
}

}  // namespace kairos::dds
