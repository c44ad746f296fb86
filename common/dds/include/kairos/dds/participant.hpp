#pragma once
// The transport adapter: one Fast DDS participant per process, created from
// a named XML profile, with one partition per run so that two runs on one
// domain never match. Readers only signal; the owning thread takes samples
// and waits with a deadline (there is no wait without one).
//
// QoS per topic kind (docs/runtime.md):
//   Stream   state, leader, status, cmd, attack, clock: RELIABLE,
//            TRANSIENT_LOCAL (a sample written just before a match still arrives);
//            writers KEEP_ALL with room for 256 samples (none is dropped before
//            every matched reader has it: a slow reader slows the run), readers
//            KEEP_LAST 64,
//            AUTOMATIC liveliness with a 2 s lease (a killed writer is noticed)
//   Latest   the same topics in real-time mode: RELIABLE, VOLATILE, writers
//            KEEP_LAST 1, readers KEEP_LAST 8, the same liveliness
//   Report   end-of-run reports: RELIABLE, KEEP_LAST 1, TRANSIENT_LOCAL
//   Observe  kairos-echo's readers: BEST_EFFORT, VOLATILE, KEEP_LAST 64, so
//            that watching a run never slows it down
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <atomic>
#include <cstdint>
#include <chrono>
#include <condition_variable>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "kairos/dds/wait.hpp"
#include "kairos/security/artifacts.hpp"

namespace kairos::dds {

// Stream: lockstep samples (reliable, transient-local; a writer keeps every
//   sample until each matched reader has acknowledged it, up to
//   kStreamWriterSamples, then waits; a reader keeps its last 64).
// Latest: real-time samples (reliable, volatile; a writer keeps its last
//   sample, a reader its last kLatestReaderSamples).
// Report: end-of-run records (reliable, transient-local, keep last 1).
// Observe: a watcher's reader (best effort, volatile, keep last 64).
// Record: a recorder's reader that loses nothing it is sent (reliable,
//   transient-local, keep all).
// Replay: a writer that blocks (up to 5 s) instead of overwriting what its
//   readers have not acknowledged (reliable, transient-local, keep all, 256).
enum class TopicKind { Stream, Latest, Report, Observe, Record, Replay };

struct ParticipantOptions {
  int domain = 0;
  std::string name;           ///< participant name, e.g. "kairos-agent-2"
  std::string profiles_file;  ///< Fast DDS XML profiles
  std::string profile;        ///< participant profile name in that file
  std::string partition;      ///< e.g. "kairos.<run id>"; "kairos.*" matches every run (observers)
  /// DDS-Security on: the process's identity, permissions and the CAs. They
  /// are checked first (security::check_identity) and then loaded through
  /// the builtin plugins PKI-DH, Access-Permissions and AES-GCM-GMAC.
  std::optional<security::IdentityFiles> security;
  /// Only with `security`: authentication and encryption but no access
  /// control plugin (kairos-intruder uses it to show that peers still refuse it).
  bool security_without_access_control = false;
  /// With multicast discovery: announce this participant every this many
  /// seconds instead of the profile's period (1 s). Fast DDS 2.9 can miss
  /// the one directed announcement a waiting participant sends a process
  /// that has just started, which then learns of it only at its next
  /// periodic announcement, up to 1 s (500 lockstep steps) later
  /// (docs/interop.md). Tools that join a run use 0.1 s; the run's
  /// processes a period that grows with the run (announcement_period_for
  /// in process.hpp).
  std::optional<double> announcement_period_s;
  /// Optional: told about every participant, reader and writer discovered.
  eprosima::fastdds::dds::DomainParticipantListener* discovery_listener = nullptr;
  /// Leave without disposing the participant. Fast DDS 2.9 can abort a
  /// process that removes a participant on its dispose while that
  /// participant's lease timer fires (the assertion in
  /// PDP::check_remote_participant_liveliness, docs/runtime.md); a
  /// participant that is never disposed is removed by its peers' lease
  /// timers, on the timer's own thread, which cannot race. The destructor
  /// then deletes the readers and writers (peers see them unmatched at once;
  /// writers a reader has not acknowledged are kept; the deletion waited
  /// for at most kTeardownBudget, as Fast DDS can deadlock in it) and keeps
  /// the DDS participant until the process ends: the
  /// process must end with end_process() (process.hpp), before static
  /// destructors would dispose it. The run's processes set this.
  bool leave_quietly = false;
};

/// Fast DDS's reliable-writer heartbeat period (its default, kept for the
/// Latest and Report topics; Stream writers send one every 50 ms, replays
/// every 20 ms): the longest a lost last sample waits for its repair.
inline constexpr std::chrono::milliseconds kHeartbeatPeriod{3000};

/// A Latest reader's history. Writers keep their newest sample only; a
/// reader keeps a few, so that what comes between two of its drains is all
/// seen: the real-time plant takes its commands once a period, at its end,
/// and a late command followed by the next one in the same period is then
/// timed and used as late, not overwritten unseen (plant_process.cpp).
inline constexpr int kLatestReaderSamples = 8;

/// How long a run process waits at its end for every reader to acknowledge
/// what its writers wrote: one heartbeat period, for the repair of a lost
/// last sample, and a second (acknowledge_before_leaving, process.hpp).
inline constexpr std::chrono::milliseconds kEndOfRunAcknowledgment = kHeartbeatPeriod + std::chrono::milliseconds(1000);

/// A Stream writer's history: it holds what some matched reader has not
/// acknowledged, and the newest of the rest, up to this many samples; a late
/// reader gets them first. Readers acknowledge on the 50 ms heartbeat, so at
/// 1 200 steps/s about 60 are unacknowledged in the normal course.
inline constexpr int kStreamWriterSamples = 256;

/// How long a Stream write waits for room in a full history (its oldest
/// sample acknowledged by every matched reader) before it fails: longer than
/// the 3 s participant lease (deploy/dds/*.xml), after which a killed
/// reader is unmatched and waited for no more.
inline constexpr std::chrono::milliseconds kStreamWriteBlocking{5000};

/// How long a quietly leaving participant waits for Fast DDS to delete its
/// readers and writers (~Participant) before the process goes on without it.
inline constexpr std::chrono::milliseconds kTeardownBudget{10000};

/// A non-negative timeout as Fast DDS's Duration_t (seconds, nanoseconds).
inline eprosima::fastrtps::Duration_t to_dds_duration(std::chrono::milliseconds timeout) {
  const auto ms = timeout.count();
  return eprosima::fastrtps::Duration_t(static_cast<int32_t>(ms / 1000), static_cast<uint32_t>((ms % 1000) * 1000000));
}

/// How many participants left quietly and are still open (see leave_quietly).
int quietly_left_participants();

/// The transport failed (a participant, topic or endpoint could not be
/// created): what() says which and why.
class TransportError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Wakes the participant's waiters when data arrives or a match changes:
/// the listener of every reader and writer, and what Participant::wait_until
/// waits on. The participant owns it, except when it leaves quietly: then the
/// readers and writers it keeps (or whose deletion Fast DDS blocked) may
/// still call it, so it is left allocated until the process ends.
class Signal : public eprosima::fastdds::dds::DataReaderListener,
               public eprosima::fastdds::dds::DataWriterListener {
 public:
  void on_data_available(eprosima::fastdds::dds::DataReader*) override;
  void on_subscription_matched(eprosima::fastdds::dds::DataReader*,
                               const eprosima::fastdds::dds::SubscriptionMatchedStatus&) override;
  void on_publication_matched(eprosima::fastdds::dds::DataWriter*,
                              const eprosima::fastdds::dds::PublicationMatchedStatus&) override;
  void on_liveliness_changed(eprosima::fastdds::dds::DataReader*,
                             const eprosima::fastdds::dds::LivelinessChangedStatus&) override;

  void notify();
  /// As Participant::wait_until.
  bool wait_until(const std::function<bool()>& ready, Clock::time_point deadline, const std::atomic<bool>* stop);
  /// The GUID prefixes (as DiscoveryObserver names them) of the participants
  /// whose readers `writer` has matched now, one entry per matched reader: a
  /// writer's side of each match, which its matched count cannot name
  /// (Fast DDS 2.9 has no get_matched_subscriptions).
  std::vector<std::string> matched_reader_participants(const eprosima::fastdds::dds::DataWriter* writer) const;

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  unsigned long generation_ = 0;
  mutable std::mutex matched_mutex_;
  std::map<const eprosima::fastdds::dds::DataWriter*, std::multiset<std::string>> matched_readers_;
};

template <class T>
class Writer {
 public:
  Writer(eprosima::fastdds::dds::DataWriter* w, std::string topic, const Signal* signal = nullptr)
      : w_(w), topic_(std::move(topic)), signal_(signal) {}
  /// Throws TransportError when the write is refused: for a Stream writer,
  /// when its history stayed full of samples some matched reader had not
  /// acknowledged for kStreamWriteBlocking.
  void write(const T& sample) {
    if (!w_->write(const_cast<T*>(&sample)))
      throw TransportError("write to " + topic_ +
                           " failed (refused, or no room: a matched reader acknowledged nothing for the writer's "
                           "blocking time, docs/runtime.md)");
  }
  int matched() const {
    eprosima::fastdds::dds::PublicationMatchedStatus s;
    w_->get_publication_matched_status(s);
    return s.current_count;
  }
  /// Signal::matched_reader_participants of this writer (empty without a signal).
  std::vector<std::string> matched_reader_participants() const {
    return signal_ ? signal_->matched_reader_participants(w_) : std::vector<std::string>{};
  }
  /// Waits until every matched reader acknowledged what was written.
  bool wait_acknowledged(std::chrono::milliseconds timeout) {
    return w_->wait_for_acknowledgments(to_dds_duration(timeout)) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK;
  }
  const std::string& topic() const { return topic_; }

 private:
  eprosima::fastdds::dds::DataWriter* w_;
  std::string topic_;
  const Signal* signal_;  ///< the participant's, which records this writer's matches
};

/// This host's system clock [ns since the Unix epoch]: the clock of the DDS
/// source and reception timestamps (one host: one clock).
inline long long unix_now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}
/// A DDS timestamp [ns since the Unix epoch].
inline long long unix_ns(const eprosima::fastrtps::rtps::Time_t& t) {
  return static_cast<long long>(t.seconds()) * 1000000000LL + t.nanosec();
}

template <class T>
class Reader {
 public:
  Reader(eprosima::fastdds::dds::DataReader* r, std::string topic) : r_(r), topic_(std::move(topic)) {}
  /// Takes the next valid sample, if any; `writer` identifies who wrote it,
  /// `written_unix_ns` is the writer's clock when it wrote (DDS source
  /// timestamp), `received_unix_ns` this process's clock when the transport
  /// delivered it into the reader (DDS reception timestamp; both the system
  /// clock, one host: one clock).
  bool take(T& out, std::uint64_t* writer = nullptr, long long* written_unix_ns = nullptr, long long* received_unix_ns = nullptr) {
    eprosima::fastdds::dds::SampleInfo info;
    while (r_->take_next_sample(&out, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK)
      if (info.valid_data) {
        if (written_unix_ns) *written_unix_ns = unix_ns(info.source_timestamp);
        if (received_unix_ns) *received_unix_ns = unix_ns(info.reception_timestamp);
        if (writer) {
          std::uint64_t h = 1469598103934665603ULL;  // FNV-1a of the writer's instance handle
          for (std::size_t q = 0; q < sizeof(info.publication_handle.value); ++q)
            h = (h ^ static_cast<std::uint8_t>(info.publication_handle.value[q])) * 1099511628211ULL;
          *writer = h;
        }
        return true;
      }
    return false;
  }
  /// Some matched writer has not lost liveliness (DDS: a killed writer stops
  /// asserting it and is declared lost after its 2 s lease, then unmatched
  /// when its participant's lease ends). A writer matched but not yet heard
  /// from counts as alive: it is joining.
  bool alive() const {
    eprosima::fastdds::dds::LivelinessChangedStatus s;
    r_->get_liveliness_changed_status(s);
    if (s.not_alive_count_change > 0) lost_events_ += s.not_alive_count_change;
    return matched() > 0 && !(s.alive_count == 0 && s.not_alive_count > 0);
  }
  /// How many writers of this topic were lost so far: liveliness lost (seen
  /// by alive()), or gone (their participant's lease ended, or the transport
  /// saw the process die).
  long liveliness_losses() const {
    alive();
    eprosima::fastdds::dds::SubscriptionMatchedStatus m;
    r_->get_subscription_matched_status(m);
    return lost_events_ + (m.total_count - m.current_count);
  }
  int matched() const {
    eprosima::fastdds::dds::SubscriptionMatchedStatus s;
    r_->get_subscription_matched_status(s);
    return s.current_count;
  }
  /// Every writer this reader ever matched (a restarted process counts
  /// again; an intruder that DDS-Security refused never counts).
  int writers_matched_total() const {
    eprosima::fastdds::dds::SubscriptionMatchedStatus s;
    r_->get_subscription_matched_status(s);
    return s.total_count;
  }
  const std::string& topic() const { return topic_; }

 private:
  eprosima::fastdds::dds::DataReader* r_;
  std::string topic_;
  mutable long lost_events_ = 0;
};

class Participant {
 public:
  explicit Participant(const ParticipantOptions& options);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  template <class T, class PubSubType>
  std::unique_ptr<Writer<T>> writer(const std::string& topic, TopicKind kind) {
    return std::make_unique<Writer<T>>(create_writer(topic, register_type<PubSubType>(), kind), topic, signal_.get());
  }
  template <class T, class PubSubType>
  std::unique_ptr<Reader<T>> reader(const std::string& topic, TopicKind kind) {
    return std::make_unique<Reader<T>>(create_reader(topic, register_type<PubSubType>(), kind), topic);
  }

  /// Blocks until `ready()` is true or the deadline passes; `ready` is
  /// evaluated on this thread after every signal and at least every 20 ms.
  /// Returns the final value of ready(). Also returns early (false) when
  /// `stop` becomes true.
  bool wait_until(const std::function<bool()>& ready, Clock::time_point deadline,
                  const std::atomic<bool>* stop = nullptr);

  /// Waits until every reliable reader matched to any of this participant's
  /// writers acknowledged everything written, or the timeout passes; true
  /// when all did. Call it before leaving: deleting a writer drops what a
  /// reader (kairos-record, say) has not acknowledged, and a last sample
  /// lost on the wire is re-sent only after the writer's next periodic
  /// heartbeat, up to kHeartbeatPeriod later.
  bool wait_acknowledged(std::chrono::milliseconds timeout);
  /// True when every matched reader acknowledged everything written (no wait).
  bool all_writers_acknowledged();

  eprosima::fastdds::dds::DomainParticipant* native() { return participant_; }
  const ParticipantOptions& options() const { return options_; }

 private:
  template <class PubSubType>
  std::string register_type() {
    eprosima::fastdds::dds::TypeSupport type(new PubSubType());
    const std::string name = type.get_type_name();
    if (!registered_.count(name)) {
      if (type.register_type(participant_) != eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK)
        throw TransportError("cannot register type " + name);
      registered_[name] = true;
    }
    return name;
  }
  eprosima::fastdds::dds::Topic* topic(const std::string& name, const std::string& type);
  eprosima::fastdds::dds::DataWriter* create_writer(const std::string& topic, const std::string& type, TopicKind kind);
  eprosima::fastdds::dds::DataReader* create_reader(const std::string& topic, const std::string& type, TopicKind kind);

  ParticipantOptions options_;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  std::map<std::string, eprosima::fastdds::dds::Topic*> topics_;
  std::map<std::string, bool> registered_;
  std::unique_ptr<Signal> signal_ = std::make_unique<Signal>();
};

/// The XML profiles file for a transport name (default, udp, discovery-client)
/// under deploy/dds/, or the path itself when it names a file.
std::string profiles_file_for(const std::string& transport);

}  // namespace kairos::dds
