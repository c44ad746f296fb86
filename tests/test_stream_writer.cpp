// Topic kinds on the wire (participant.hpp). A Stream writer loses nothing a
// matched reader lacks:
// with a reader that stops acknowledging, the writer waits for room instead
// of overwriting what the reader has not got, and every sample arrives, in
// order, once the reader catches up. Two participants of this process, over
// the UDP profile (deploy/dds/udp.xml) on 127.0.0.1, with Fast DDS's delivery
// within a process off, so that they talk as two processes do: heartbeats
// and ACKNACKs on the wire. (With it on, a sample the reader refused was
// never sent again.) A Latest reader keeps what comes between two takes, each
// with its delivery time. The domain comes from the command line.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include <fastrtps/xmlparser/XMLProfileManager.h>

#include "kairos.h"
#include "kairosPubSubTypes.h"
#include "kairos/dds/participant.hpp"
#include "kairos/dds/topics.hpp"

namespace {

namespace dds = kairos::dds;
namespace msg = kairos::msg;
using namespace std::chrono_literals;

int g_domain = 0;

dds::ParticipantOptions options(const std::string& name) {
  dds::ParticipantOptions o;
  o.domain = g_domain;
  o.name = name;
  o.profiles_file = std::string(KAIROS_SOURCE_DIR) + "/deploy/dds/udp.xml";
  o.profile = "kairos";
  o.partition = "kairos.stream-writer-test";
  return o;
}

msg::Clock tick(long long step) {
  msg::Clock c;
  c.stamp().run_id(1);
  c.stamp().step(step);
  c.steps(step);
  return c;
}

// Waits up to 10 s for the writer and the reader to see each other.
bool matched(const dds::Writer<msg::Clock>& writer, const dds::Reader<msg::Clock>& reader) {
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while ((writer.matched() < 1 || reader.matched() < 1) && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(10ms);
  return writer.matched() == 1 && reader.matched() == 1;
}

// The recorder's reader (keep all) holds up to 5 000 samples that nobody
// takes; past them it refuses samples, and a refused sample is not
// acknowledged. So a writer that overwrote unacknowledged samples would run
// through all of them and the reader would miss the overwritten ones.
TEST(StreamWriter, AReaderThatFallsBehindHoldsTheWriterBackAndMissesNothing) {
  constexpr long long kSamples = 6000;
  dds::Participant writing(options("stream-writer"));
  dds::Participant reading(options("stream-reader"));
  auto reader = reading.reader<msg::Clock, msg::ClockPubSubType>(dds::topics::clock(), dds::TopicKind::Record);
  auto writer = writing.writer<msg::Clock, msg::ClockPubSubType>(dds::topics::clock(), dds::TopicKind::Stream);
  ASSERT_TRUE(matched(*writer, *reader)) << "the two participants did not match within 10 s";

  std::atomic<long long> written{0};
  std::atomic<bool> failed{false};
  std::thread writing_thread([&] {
    try {
      for (long long k = 0; k < kSamples; ++k) {
        writer->write(tick(k));
        written = k + 1;
      }
    } catch (const dds::TransportError&) {
      failed = true;
    }
  });

  // Wait until the writes stop moving: the reader's 5 000 and the writer's
  // own room are full.
  long long last = -1;
  const auto stall_deadline = std::chrono::steady_clock::now() + 4s;
  while (std::chrono::steady_clock::now() < stall_deadline) {
    std::this_thread::sleep_for(300ms);
    const long long now = written.load();
    if (now == last) break;
    last = now;
  }
  const long long held_at = written.load();
  EXPECT_LT(held_at, kSamples) << "the writer went through every sample while the reader refused them";

  // Catch up: every sample arrives, in order, none missing.
  long long expected = 0;
  long long first_wrong = -1;
  msg::Clock c;
  const auto take_deadline = std::chrono::steady_clock::now() + 20s;
  while (expected < kSamples && first_wrong < 0 && std::chrono::steady_clock::now() < take_deadline) {
    bool any = false;
    while (first_wrong < 0 && reader->take(c)) {
      if (c.stamp().step() != expected) first_wrong = c.stamp().step();
      else ++expected;
      any = true;
    }
    if (!any) std::this_thread::sleep_for(5ms);
  }
  writing_thread.join();  // a held write ends within kStreamWriteBlocking
  EXPECT_EQ(first_wrong, -1) << "step " << expected << " was lost: the next sample taken was step " << first_wrong
                             << " (the writer was held at " << held_at << " samples)";
  EXPECT_FALSE(failed.load()) << "a write gave up although the reader caught up within the blocking time";
  EXPECT_EQ(expected, kSamples);
}

// The real-time plant takes its commands once a period (plant_process.cpp):
// a late command and the next one, both delivered within the period, must
// both be there at its end, each with the time it was delivered, not the
// time it was taken.
TEST(LatestReader, KeepsWhatCameBetweenTwoTakesEachWithItsDeliveryTime) {
  constexpr long long kSamples = 3;
  static_assert(kSamples <= dds::kLatestReaderSamples);
  dds::Participant writing(options("latest-writer"));
  dds::Participant reading(options("latest-reader"));
  auto reader = reading.reader<msg::Clock, msg::ClockPubSubType>(dds::topics::clock(), dds::TopicKind::Latest);
  auto writer = writing.writer<msg::Clock, msg::ClockPubSubType>(dds::topics::clock(), dds::TopicKind::Latest);
  ASSERT_TRUE(matched(*writer, *reader)) << "the two participants did not match within 10 s";

  std::vector<long long> written_at;
  for (long long k = 0; k < kSamples; ++k) {
    written_at.push_back(dds::unix_now_ns());
    writer->write(tick(k));
    std::this_thread::sleep_for(30ms);
  }
  ASSERT_TRUE(writer->wait_acknowledged(5000ms)) << "the reader did not acknowledge the samples within 5 s";
  std::this_thread::sleep_for(100ms);  // taken well after the last delivery
  const long long taken_at = dds::unix_now_ns();

  msg::Clock c;
  long long received = 0;
  std::vector<long long> steps;
  while (reader->take(c, nullptr, nullptr, &received)) {
    steps.push_back(c.stamp().step());
    const auto k = static_cast<std::size_t>(c.stamp().step());
    ASSERT_LT(k, written_at.size());
    EXPECT_GE(received, written_at[k]) << "step " << k << " delivered before it was written";
    EXPECT_LT(received, taken_at - 50'000'000) << "step " << k << ": the time it was taken, not delivered";
  }
  EXPECT_EQ(steps, (std::vector<long long>{0, 1, 2})) << "a sample delivered before the take was overwritten unseen";
}

}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  for (int i = 1; i + 1 < argc; ++i)
    if (std::string(argv[i]) == "--domain") g_domain = std::atoi(argv[i + 1]);
  eprosima::fastrtps::LibrarySettingsAttributes settings;  // read when a participant is created
  settings.intraprocess_delivery = eprosima::fastrtps::INTRAPROCESS_OFF;
  eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings(settings);
  return RUN_ALL_TESTS();
}
