// BackgroundFile (kairos/background_file.hpp): the newest submission reaches
// the file, a failed write is reported, and the file is never seen half-written.
#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <thread>

#include <sys/stat.h>
#include <unistd.h>

#include "kairos/background_file.hpp"

namespace fs = std::filesystem;
using kairos::BackgroundFile;
using namespace std::chrono_literals;

namespace {

std::string read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

fs::path fresh_dir(const std::string& name) {
  const auto d = fs::temp_directory_path() / ("kairos-bgfile-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// A text of ~100 KB that says which submission it is on every line.
std::string numbered(int i) {
  std::string s;
  for (int line = 0; line < 2000; ++line) s += "submission " + std::to_string(i) + " line " + std::to_string(line) + "\n";
  return s;
}

}  // namespace

TEST(BackgroundFile, WritesTheNewestSubmission) {
  const auto d = fresh_dir("newest");
  BackgroundFile f((d / "c.json").string());
  for (int i = 0; i < 50; ++i) f.submit(numbered(i));
  ASSERT_TRUE(f.flush(10s));
  EXPECT_EQ(read(d / "c.json"), numbered(49));
  EXPECT_GE(f.written(), 1);
  EXPECT_EQ(f.submitted(), 50);
  EXPECT_EQ(f.written() + f.superseded(), 50);  // each submission either written or replaced
  EXPECT_FALSE(fs::exists(d / "c.json.tmp"));
  fs::remove_all(d);
}

// The writer held inside its first write (its temporary file is a FIFO, whose
// open blocks until the test reads it): of the two submissions made
// meanwhile, the newer replaces the older, and the newest reaches the file.
TEST(BackgroundFile, ASubmissionWhileWritingReplacesTheOneWaiting) {
  const auto d = fresh_dir("replaces");
  const auto path = d / "c.json";
  ASSERT_EQ(::mkfifo((d / "c.json.tmp").c_str(), 0600), 0);
  BackgroundFile f(path.string());
  f.submit("first");
  std::this_thread::sleep_for(200ms);  // the writer takes "first" and blocks in the FIFO's open
  f.submit("second");
  f.submit("third");
  const std::string through_fifo = read(d / "c.json.tmp");  // unblocks the writer
  ASSERT_TRUE(f.flush(10s));
  EXPECT_EQ(f.written() + f.superseded(), 3);
  if (through_fifo == "first") {  // the case the sleep makes: "second" replaced, "third" written after
    EXPECT_EQ(f.superseded(), 1);
    EXPECT_EQ(read(path), "third");
  } else {  // the writer had not begun: "first" and "second" replaced, "third" went through the FIFO
    EXPECT_EQ(through_fifo, "third");
    EXPECT_EQ(f.superseded(), 2);
  }
  fs::remove_all(d);
}

// Writes at least min_interval apart: what comes in between waits, the
// newest replacing the rest, unless a flush or the destructor asks for it.
TEST(BackgroundFile, WritesAreSpacedByTheMinimumInterval) {
  const auto d = fresh_dir("spaced");
  const auto path = d / "c.json";
  const auto t0 = std::chrono::steady_clock::now();
  {
    BackgroundFile f(path.string(), 20s);
    EXPECT_TRUE(f.ready());
    f.submit("a");
    ASSERT_TRUE(f.flush(10s));  // the first write does not wait
    EXPECT_EQ(read(path), "a");
    EXPECT_FALSE(f.ready());  // 20 s have not passed
    f.submit("b");
    f.submit("c");
    std::this_thread::sleep_for(300ms);
    EXPECT_EQ(read(path), "a");  // within the interval: not yet
    EXPECT_EQ(f.superseded(), 1);
    EXPECT_FALSE(f.ready());
    ASSERT_TRUE(f.flush(10s));  // a flush does not wait for the interval
    EXPECT_EQ(read(path), "c");
    f.submit("d");
  }  // nor does the destructor
  EXPECT_EQ(read(path), "d");
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 15s);
  fs::remove_all(d);
}

TEST(BackgroundFile, NothingBeforeTheFirstSubmission) {
  const auto d = fresh_dir("nothing");
  {
    BackgroundFile f((d / "c.json").string());
    EXPECT_TRUE(f.flush(1s));
    EXPECT_EQ(f.written(), 0);
  }
  EXPECT_FALSE(fs::exists(d / "c.json"));
  fs::remove_all(d);
}

TEST(BackgroundFile, TheDestructorWritesWhatIsWaiting) {
  const auto d = fresh_dir("destructor");
  {
    BackgroundFile f((d / "c.json").string());
    f.submit(numbered(1));
    f.submit(numbered(2));
  }
  EXPECT_EQ(read(d / "c.json"), numbered(2));
  fs::remove_all(d);
}

TEST(BackgroundFile, AFailedWriteIsReportedOnceWithTheFileName) {
  const auto d = fresh_dir("fails");
  const auto path = (d / "missing-dir" / "c.json").string();
  BackgroundFile f(path);
  f.submit("x");
  try {
    f.flush(10s);
    FAIL() << "a write into a missing directory did not fail";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  EXPECT_TRUE(f.flush(1s));  // reported once, not again
  EXPECT_EQ(f.written(), 0);
  fs::create_directories(d / "missing-dir");
  f.submit("y");  // it recovers once the directory exists
  ASSERT_TRUE(f.flush(10s));
  EXPECT_EQ(read(path), "y");
  fs::remove_all(d);
}

TEST(BackgroundFile, AReaderSeesOnlyWholeSubmissions) {
  const auto d = fresh_dir("whole");
  const auto path = d / "c.json";
  std::set<std::string> texts;
  for (int i = 0; i < 20; ++i) texts.insert(numbered(i));
  std::atomic<bool> stop{false};
  std::atomic<int> reads{0}, torn{0};
  std::thread reader([&] {
    while (!stop) {
      if (!fs::exists(path)) continue;
      if (!texts.count(read(path))) ++torn;
      ++reads;
    }
  });
  {
    BackgroundFile f(path.string());
    for (int i = 0; i < 20; ++i) {
      f.submit(numbered(i));
      std::this_thread::sleep_for(1ms);
    }
    ASSERT_TRUE(f.flush(10s));
  }
  stop = true;
  reader.join();
  EXPECT_GT(reads, 0);
  EXPECT_EQ(torn, 0);
  fs::remove_all(d);
}
