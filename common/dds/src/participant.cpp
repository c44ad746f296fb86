#include "kairos/dds/participant.hpp"

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/publisher/qos/PublisherQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/subscriber/qos/SubscriberQos.hpp>
#include <fastdds/dds/log/Log.hpp>
#include <fastdds/dds/log/StdoutErrConsumer.hpp>
#include <fastrtps/xmlparser/XMLProfileManager.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <sstream>
#include <thread>

#include "kairos/dds/send_timeout.hpp"
#include "kairos/dds/thread_id.hpp"
#include "kairos/files.hpp"

namespace kairos::dds {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

void register_type_objects();  // type_objects.cpp

void Signal::on_data_available(fdds::DataReader*) { notify(); }
void Signal::on_subscription_matched(fdds::DataReader*, const fdds::SubscriptionMatchedStatus&) { notify(); }
void Signal::on_publication_matched(fdds::DataWriter* writer, const fdds::PublicationMatchedStatus& status) {
  // One call per match or unmatch (current_count_change +1 or -1), naming that reader.
  if (status.current_count_change != 0) {
    std::ostringstream prefix;
    prefix << eprosima::fastrtps::rtps::iHandle2GUID(status.last_subscription_handle).guidPrefix;
    std::lock_guard lock(matched_mutex_);
    auto& readers = matched_readers_[writer];
    if (status.current_count_change > 0) {
      readers.insert(prefix.str());
    } else if (auto it = readers.find(prefix.str()); it != readers.end()) {
      readers.erase(it);
    }
  }
  notify();
}

std::vector<std::string> Signal::matched_reader_participants(const fdds::DataWriter* writer) const {
  std::lock_guard lock(matched_mutex_);
  const auto it = matched_readers_.find(writer);
  return it == matched_readers_.end() ? std::vector<std::string>{} : std::vector<std::string>(it->second.begin(), it->second.end());
}
void Signal::on_liveliness_changed(fdds::DataReader*, const fdds::LivelinessChangedStatus&) { notify(); }

std::string profiles_file_for(const std::string& transport) {
  namespace fs = std::filesystem;
  if (fs::is_regular_file(transport)) return transport;
  std::string dir = KAIROS_SOURCE_DIR "/deploy/dds";
  if (const char* env = std::getenv("KAIROS_DDS_PROFILES")) dir = env;
  const std::string path = dir + "/" + transport + ".xml";
  if (!fs::is_regular_file(path))
    throw TransportError("unknown transport '" + transport + "': no profile file " + path +
                         " (known: default (UDP), udp, shm, discovery-client, or a path to an XML file)");
  return path;
}

Participant::Participant(const ParticipantOptions& o) : options_(o) {
  cached_thread_id();  // links the syscall() of thread_id.cpp into every process that talks DDS
  send_timeouts_refused();  // and the setsockopt() of send_timeout.cpp
  // Fast DDS's own warnings and errors (e.g. why a security peer was refused)
  // go to stderr, never into a tool's JSON on stdout.
  static std::once_flag process_once;
  std::call_once(process_once, [] {
    // The TypeObjects of kairos.idl into Fast DDS's type factory: from now on
    // every writer and reader announces its type's TypeObject in discovery.
    register_type_objects();
    auto consumer = std::make_unique<fdds::StdoutErrConsumer>();
    consumer->stderr_threshold(fdds::Log::Kind::Warning);
    fdds::Log::ClearConsumers();
    fdds::Log::RegisterConsumer(std::move(consumer));
    // KAIROS_DDS_LOG=warning|info: more of Fast DDS's own log (default: errors only).
    if (const char* level = std::getenv("KAIROS_DDS_LOG")) {
      const std::string l = level;
      if (l == "warning") fdds::Log::SetVerbosity(fdds::Log::Kind::Warning);
      if (l == "info") fdds::Log::SetVerbosity(fdds::Log::Kind::Info);
    }
  });
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  // A profiles file mounted from a ConfigMap (podman kube play) can be empty
  // or absent for a moment when the container starts (kairos/files.hpp):
  // it.containers' attacker once failed here ("Error opening") while its
  // scenario, from the same ConfigMap, had loaded. So a failed load is tried
  // again every 0.5 s: for up to 10 s while the file is empty or missing,
  // three times when it has content (a malformed file then fails in 1 s).
  auto load = [&] { return factory->load_XML_profiles_file(o.profiles_file) == ReturnCode_t::RETCODE_OK; };
  if (!load()) {
    spdlog::warn("cannot load Fast DDS profiles from {} yet; trying again (a mounted ConfigMap can be empty at first)",
                 o.profiles_file);
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    bool loaded = false;
    for (int tries = 1; !loaded && std::chrono::steady_clock::now() < until; ++tries) {
      if (tries > 3 && has_content(o.profiles_file)) break;  // it has content and still does not load: malformed
      std::this_thread::sleep_for(std::chrono::milliseconds(500));
      loaded = load();
    }
    if (!loaded) throw TransportError("cannot load Fast DDS profiles from " + o.profiles_file);
  }
  fdds::DomainParticipantQos qos;
  if (factory->get_participant_qos_from_profile(o.profile, qos) != ReturnCode_t::RETCODE_OK)
    throw TransportError("no participant profile '" + o.profile + "' in " + o.profiles_file);
  qos.name(o.name);
  if (auto& d = qos.wire_protocol().builtin.discovery_config;
      o.announcement_period_s && d.discoveryProtocol == eprosima::fastrtps::rtps::DiscoveryProtocol_t::SIMPLE)
    d.leaseDuration_announcementperiod = eprosima::fastrtps::Duration_t(*o.announcement_period_s);
  if (o.security) {
    security::check_identity(*o.security);  // a bad file is named here, not as "initialization error"
    auto& props = qos.properties().properties();
    auto put = [&props](const std::string& k, const std::string& v) { props.emplace_back(k, v); };
    const auto& f = *o.security;
    put("dds.sec.auth.plugin", "builtin.PKI-DH");
    put("dds.sec.auth.builtin.PKI-DH.identity_ca", "file://" + f.identity_ca);
    put("dds.sec.auth.builtin.PKI-DH.identity_certificate", "file://" + f.certificate);
    put("dds.sec.auth.builtin.PKI-DH.private_key", "file://" + f.private_key);
    if (!o.security_without_access_control) {
      put("dds.sec.access.plugin", "builtin.Access-Permissions");
      put("dds.sec.access.builtin.Access-Permissions.permissions_ca", "file://" + f.permissions_ca);
      put("dds.sec.access.builtin.Access-Permissions.governance", "file://" + f.governance);
      put("dds.sec.access.builtin.Access-Permissions.permissions", "file://" + f.permissions);
    }
    put("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
  }
  participant_ = factory->create_participant(static_cast<fdds::DomainId_t>(o.domain), qos, o.discovery_listener,
                                             fdds::StatusMask::none());
  if (!participant_)
    throw TransportError("cannot create a DDS participant on domain " + std::to_string(o.domain) + " with profile '" +
                         o.profile + "' of " + o.profiles_file +
                         (o.security ? " with DDS-Security as " + o.security->identity +
                                           " (its files passed Kairos's checks; Fast DDS's log above says more)"
                                     : std::string()));
  fdds::PublisherQos pq = fdds::PUBLISHER_QOS_DEFAULT;
  fdds::SubscriberQos sq = fdds::SUBSCRIBER_QOS_DEFAULT;
  if (!o.partition.empty()) {
    pq.partition().push_back(o.partition.c_str());
    sq.partition().push_back(o.partition.c_str());
  }
  publisher_ = participant_->create_publisher(pq);
  subscriber_ = participant_->create_subscriber(sq);
  if (!publisher_ || !subscriber_) throw TransportError("cannot create publisher/subscriber for " + o.name);
}

namespace {
std::atomic<int> g_quietly_left{0};
}  // namespace

int quietly_left_participants() { return g_quietly_left.load(); }

Participant::~Participant() {
  if (!participant_) return;
  if (!options_.leave_quietly) {
    participant_->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
    return;
  }
  // A writer that some matched reader has not acknowledged keeps its
  // periodic heartbeat running, and Fast DDS 2.9 deletes a writer by
  // releasing its history's samples one lock at a time while that heartbeat
  // may still fire between two of them: it then walks a history of released
  // samples and spins for good (seen once, in the 50th floor run of a
  // benchmark, with a Stream heartbeat every 50 ms). So such writers stay,
  // with the participant, until the process ends; the readers go, so peers
  // still see them unmatched at once.
  const bool keep_writers = !all_writers_acknowledged();
  if (keep_writers)
    spdlog::info("{}: leaving with its writers kept: a reader has not acknowledged everything (docs/runtime.md)",
                 options_.name);
  // Deleting endpoints can also deadlock in Fast DDS 2.9 (its event thread
  // checking a peer's lease against a receive thread removing a departed
  // peer's endpoint, docs/runtime.md): bounded, so that the process still ends.
  auto* const participant = participant_;
  auto* const subscriber = subscriber_;
  const bool deleted = finished_within(kTeardownBudget, [participant, subscriber, keep_writers] {
    if (keep_writers) subscriber->delete_contained_entities();
    else participant->delete_contained_entities();
  });
  if (!deleted)
    spdlog::error("{}: deleting its DDS endpoints did not end within {} s (a Fast DDS 2.9 deadlock, docs/runtime.md); "
                  "the process ends without waiting for it",
                  options_.name, std::chrono::duration<double>(kTeardownBudget).count());
  // No dispose: the DDS participant stays until the process ends
  // (participant.hpp), and so does the listener of what it kept. Its own
  // listener (the caller's discovery listener) goes, within a bound too: the
  // call waits for a callback in progress.
  if (participant_->set_listener(nullptr, std::chrono::seconds(1)) != ReturnCode_t::RETCODE_OK)
    spdlog::warn("{}: its discovery listener could not be removed within 1 s", options_.name);
  signal_.release();  // NOLINT(bugprone-unused-return-value): left allocated on purpose (Signal)
  ++g_quietly_left;
}

namespace {
// What an endpoint announces of its type in discovery (docs/interop.md):
// KAIROS_TYPE_ANNOUNCE=object (default: the XTypes 1.2 TypeObject and
// TypeIdentifier, PIDs 0x72 and 0x69), information (XTypes 1.3
// TypeInformation, PID 0x75, which Cyclone DDS 0.10 rejects as invalid, and
// then it discovers none of Kairos's endpoints), both, or none.
struct TypeAnnouncement {
  bool object, information;
};
TypeAnnouncement type_announcement() {
  const char* env = std::getenv("KAIROS_TYPE_ANNOUNCE");
  const std::string v = env && *env ? env : "object";
  if (v == "object") return {true, false};
  if (v == "information") return {false, true};
  if (v == "both") return {true, true};
  if (v == "none") return {false, false};
  throw TransportError("KAIROS_TYPE_ANNOUNCE='" + v + "': expected object (the default), information, both or none");
}
}  // namespace

fdds::Topic* Participant::topic(const std::string& name, const std::string& type) {
  auto it = topics_.find(name);
  if (it != topics_.end()) return it->second;
  if (fdds::TypeSupport ts = participant_->find_type(type); !ts.empty()) {
    const TypeAnnouncement a = type_announcement();
    ts->auto_fill_type_object(a.object);
    ts->auto_fill_type_information(a.information);
  }
  auto* t = participant_->create_topic(name, type, fdds::TOPIC_QOS_DEFAULT);
  if (!t) throw TransportError("cannot create topic " + name + " of type " + type);
  topics_[name] = t;
  return t;
}

namespace {
template <class Q>
void live(Q& q) {
  q.liveliness().kind = fdds::AUTOMATIC_LIVELINESS_QOS;
  q.liveliness().lease_duration = eprosima::fastrtps::Duration_t(2, 0);
  q.liveliness().announcement_period = eprosima::fastrtps::Duration_t(0, 500000000);
}
template <class Q>
void apply(Q& q, TopicKind kind) {
  // Data sharing (Fast DDS's zero-copy delivery through /dev/shm, on by
  // default for bounded types whatever the transport) is off: a SIGKILLed
  // peer can die holding a segment's interprocess mutex, and the survivors
  // then abort with "Interprocess mutex timeout when locking" (seen in the
  // kill-and-restart test). Every sample goes through the profile's transport.
  q.data_sharing().off();
  q.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
  q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  switch (kind) {
    case TopicKind::Stream:
      q.history().depth = 64;
      q.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
      live(q);
      break;
    case TopicKind::Latest:
      q.history().depth = 1;
      q.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
      live(q);
      break;
    case TopicKind::Report:
      q.history().depth = 1;
      q.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
      // One sample at a time, of up to 32 KiB: Fast DDS 2.9 otherwise
      // allocates (and zeroes) 100 of them per endpoint when it is enabled,
      // which was 3 % of the plant's CPU in a whole lockstep run.
      q.resource_limits().allocated_samples = 1;
      break;
    case TopicKind::Observe:
      q.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
      q.history().depth = 64;
      q.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
      break;
    case TopicKind::Record:
      q.history().kind = fdds::KEEP_ALL_HISTORY_QOS;
      q.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
      break;
    case TopicKind::Replay:
      q.history().kind = fdds::KEEP_ALL_HISTORY_QOS;
      q.resource_limits().max_samples = 256;
      q.resource_limits().allocated_samples = 64;
      q.reliability().max_blocking_time = eprosima::fastrtps::Duration_t(5, 0);
      q.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
      live(q);  // Kairos's own readers ask for a 2 s lease
      break;
  }
}
}  // namespace

fdds::DataWriter* Participant::create_writer(const std::string& name, const std::string& type, TopicKind kind) {
  fdds::DataWriterQos q = fdds::DATAWRITER_QOS_DEFAULT;
  apply(q, kind);
  q.publish_mode().kind = fdds::SYNCHRONOUS_PUBLISH_MODE;
  // A replay's writer blocks while its history is full of unacknowledged
  // samples, and a reader acknowledges on a heartbeat: Fast DDS's default
  // period (3 s) stalled a replay for seconds; 20 ms keeps it moving.
  if (kind == TopicKind::Replay) q.reliable_writer_qos().times.heartbeatPeriod = eprosima::fastrtps::Duration_t(0, 20000000);
  // A Stream writer's history is full from its 256th sample on, and
  // Fast DDS 2.9 then adds a heartbeat to every sample it sends, which every
  // reader answers with an ACKNACK: about 6 more deliveries a paper step
  // beside its 26 samples. Without them the floor ran 1.24x as fast
  // (docs/benchmarks.md). Readers acknowledge on a periodic heartbeat
  // instead, every 50 ms; a lost sample is then found within 50 ms, before
  // the step protocol's 100 ms repeat.
  if (kind == TopicKind::Stream) {
    // Nothing a matched reader lacks is overwritten: a reader that falls
    // behind (a recorder under load) holds the writer back instead of losing
    // samples; a killed one is unmatched by its lease within the blocking time.
    q.history().kind = fdds::KEEP_ALL_HISTORY_QOS;
    q.resource_limits().max_samples = kStreamWriterSamples;
    q.resource_limits().allocated_samples = 64;
    q.reliability().max_blocking_time = to_dds_duration(kStreamWriteBlocking);
    q.reliable_writer_qos().disable_heartbeat_piggyback = true;
    q.reliable_writer_qos().times.heartbeatPeriod = eprosima::fastrtps::Duration_t(0, 50000000);
  }
  auto* w = publisher_->create_datawriter(topic(name, type), q, signal_.get());
  if (!w) throw TransportError("cannot create a writer on " + name + " (not permitted, or bad QoS)");
  return w;
}

fdds::DataReader* Participant::create_reader(const std::string& name, const std::string& type, TopicKind kind) {
  fdds::DataReaderQos q = fdds::DATAREADER_QOS_DEFAULT;
  apply(q, kind);
  if (kind == TopicKind::Latest) q.history().depth = kLatestReaderSamples;
  auto* r = subscriber_->create_datareader(topic(name, type), q, signal_.get());
  if (!r) throw TransportError("cannot create a reader on " + name + " (not permitted, or bad QoS)");
  return r;
}

bool Participant::all_writers_acknowledged() {
  // Each writer asked on its own: the publisher's wait_for_acknowledgments
  // subtracts each writer's time from the timeout and, given none, reports
  // a timeout after the first writer whatever the others' state.
  std::vector<fdds::DataWriter*> writers;
  if (!publisher_ || !publisher_->get_datawriters(writers)) return true;
  return std::all_of(writers.begin(), writers.end(), [](fdds::DataWriter* w) {
    return w->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(0, 0)) ==
           eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK;
  });
}

bool Participant::wait_acknowledged(std::chrono::milliseconds timeout) {
  return publisher_->wait_for_acknowledgments(to_dds_duration(timeout)) ==
         eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK;
}

void Signal::notify() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ++generation_;
  }
  cv_.notify_all();
}

bool Signal::wait_until(const std::function<bool()>& ready, Clock::time_point deadline, const std::atomic<bool>* stop) {
  for (;;) {
    unsigned long seen;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      seen = generation_;
    }
    if (ready()) return true;
    if (stop && stop->load()) return false;
    const auto now = Clock::now();
    if (now >= deadline) return ready();
    std::unique_lock<std::mutex> lock(mutex_);
    cv_.wait_until(lock, std::min(deadline, now + std::chrono::milliseconds(20)),
                   [&] { return generation_ != seen; });
  }
}

bool Participant::wait_until(const std::function<bool()>& ready, Clock::time_point deadline,
                             const std::atomic<bool>* stop) {
  return signal_->wait_until(ready, deadline, stop);
}

}  // namespace kairos::dds
