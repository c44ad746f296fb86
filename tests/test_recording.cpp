// The recording file of kairos-record (tools/recording.hpp), without DDS:
// round trip, never overwritten, bounded, and readable after a SIGKILL.
#include <gtest/gtest.h>

#include <sqlite3.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <future>
#include <thread>
#include <sys/wait.h>
#include <unistd.h>

#include "recording.hpp"

using namespace kairos::tools;
namespace fs = std::filesystem;

namespace {

/// This test process's scratch directory, removed when the process exits.
struct ScratchDirectory {
  fs::path path = fs::temp_directory_path() / ("kairos-recording-test-" + std::to_string(::getpid()));
  ScratchDirectory() { fs::create_directories(path); }
  ~ScratchDirectory() {
    std::error_code ignored;
    fs::remove_all(path, ignored);
  }
};

std::string scratch(const std::string& name) {
  static const ScratchDirectory dir;
  const auto p = dir.path / name;
  fs::remove(p);
  fs::remove(p.string() + "-wal");
  fs::remove(p.string() + "-shm");
  return p.string();
}

std::vector<unsigned char> bytes(int n, unsigned char seed) {
  std::vector<unsigned char> b(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) b[static_cast<std::size_t>(i)] = static_cast<unsigned char>(seed + i);
  return b;
}

}  // namespace

TEST(Recording, ReadsBackWhatWasWrittenInOrder) {
  const auto path = scratch("roundtrip.sqlite");
  {
    RecordingWriter w(path, {{"run_id", "42"}}, 1 << 20);
    ASSERT_TRUE(w.add("kairos/clock", 10, 0, 0, bytes(8, 1)));
    ASSERT_TRUE(w.add("kairos/agent/2/cmd", 11, 0, 2, bytes(40, 7)));
    w.commit();
    ASSERT_TRUE(w.add("kairos/clock", 12, 1, 0, bytes(0, 0)));  // an empty payload is kept as such
  }  // the destructor commits the rest
  RecordingReader r(path);
  EXPECT_EQ(r.meta().at("run_id"), "42");
  std::vector<RecordedSample> all;
  r.for_each("", [&](const RecordedSample& s) { return all.push_back(s), true; });
  ASSERT_EQ(all.size(), 3u);
  EXPECT_EQ(all[1].topic, "kairos/agent/2/cmd");
  EXPECT_EQ(all[1].received_unix_ns, 11);
  EXPECT_EQ(all[1].follower, 2);
  EXPECT_EQ(all[1].cdr, bytes(40, 7));
  EXPECT_EQ(all[2].step, 1);
  EXPECT_TRUE(all[2].cdr.empty());
  EXPECT_LT(all[0].seq, all[1].seq);
  EXPECT_EQ(r.counts().at("kairos/clock"), 2);
  long clock = 0;
  r.for_each("kairos/clock", [&](const RecordedSample& s) { return clock += s.topic == "kairos/clock", true; });
  EXPECT_EQ(clock, 2);
}

TEST(Recording, NeverOverwritesAFile) {
  const auto path = scratch("exists.sqlite");
  { RecordingWriter w(path, {}, 1 << 20); }
  EXPECT_THROW(RecordingWriter(path, {}, 1 << 20), RecordingError);
}

TEST(Recording, RefusesSamplesPastItsSizeLimit) {
  const auto path = scratch("bounded.sqlite");
  RecordingWriter w(path, {}, 200'000);
  long added = 0;
  while (added < 10'000 && w.add("kairos/plant/state/1", added, added, 1, bytes(1000, 3))) {
    ++added;
    if (added % 16 == 0) w.commit();
  }
  w.commit();
  EXPECT_TRUE(w.full());
  EXPECT_GT(added, 50);
  EXPECT_LT(added, 200);  // 1000-byte samples in 200 kB
  EXPECT_FALSE(w.add("kairos/clock", 0, 0, 0, bytes(1, 0)));
  EXPECT_LE(w.bytes(), 200'000 + 64 * 1024);  // within a page or so of the bound once committed
}

TEST(Recording, HoldsEveryCommittedSampleAfterItsWriterIsKilled) {
  const auto path = scratch("killed.sqlite");
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    RecordingWriter w(path, {{"run_id", "7"}}, 1 << 24);
    for (int k = 0; k < 300; ++k) {
      w.add("kairos/clock", k, k, 0, bytes(16, static_cast<unsigned char>(k)));
      if (k % 10 == 9) w.commit();  // 300 committed
    }
    w.add("kairos/clock", 999, 999, 0, bytes(16, 0));  // not committed: lost with the process
    ::raise(SIGKILL);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status));
  RecordingReader r(path);
  long n = 0, last = -1;
  bool in_order = true;
  r.for_each("", [&](const RecordedSample& s) {
    in_order = in_order && s.step == last + 1 && s.cdr == bytes(16, static_cast<unsigned char>(s.step));
    last = s.step;
    return ++n, true;
  });
  EXPECT_EQ(n, 300);
  EXPECT_TRUE(in_order);
}

TEST(Recording, ANonRecordingIsRefusedWithItsName) {
  const auto path = scratch("not-a-recording.txt");
  { std::FILE* f = std::fopen(path.c_str(), "w"); std::fputs("hello", f); std::fclose(f); }
  try {
    RecordingReader r(path);
    FAIL() << "a text file was opened as a recording";
  } catch (const RecordingError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos);
  }
  EXPECT_THROW(RecordingReader(scratch("absent.sqlite")), RecordingError);
}

// A reader holding the file's lock for a moment (kairos-echo --from, a test
// polling the recording) delays the recorder's commit; it does not fail it
// ("database is locked" lost a recorder in CI before the busy timeout).
TEST(Recording, ACommitWaitsForAnotherConnectionsLock) {
  const auto path = scratch("locked.sqlite");
  RecordingWriter w(path, {{"run_id", "5"}}, 1 << 20);
  ASSERT_TRUE(w.add("kairos/clock", 1, 0, 0, bytes(8, 1)));
  w.commit();
  std::promise<bool> locked;
  std::thread other([&] {
    sqlite3* db = nullptr;
    const bool ok = sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READWRITE, nullptr) == SQLITE_OK &&
                    sqlite3_exec(db, "BEGIN EXCLUSIVE", nullptr, nullptr, nullptr) == SQLITE_OK;
    locked.set_value(ok);
    if (ok) std::this_thread::sleep_for(std::chrono::milliseconds(300));
    sqlite3_exec(db, "COMMIT", nullptr, nullptr, nullptr);
    sqlite3_close(db);
  });
  auto held = locked.get_future();
  ASSERT_EQ(held.wait_for(std::chrono::seconds(10)), std::future_status::ready);
  const bool lock_taken = held.get();
  EXPECT_TRUE(lock_taken);
  EXPECT_NO_THROW({
    ASSERT_TRUE(w.add("kairos/clock", 2, 1, 0, bytes(8, 2)));
    w.commit();
  });
  other.join();
  EXPECT_EQ(RecordingReader(path).counts().at("kairos/clock"), 2);
}
