#pragma once
// A bus recording: every sample kairos-record took, in one SQLite file
// (the storage rosbag2 began with), in the order received.
//
//   meta(key TEXT PRIMARY KEY, value TEXT)        run_id, domain, started_unix_ns, ...
//   samples(seq INTEGER PRIMARY KEY,              order of reception
//           topic TEXT, received_unix_ns INTEGER,
//           step INTEGER, follower INTEGER,       from the sample's stamp (follower 0: none)
//           cdr BLOB)                             the sample as Fast DDS serializes it (XCDR1)
//
// Safe to kill: the file is in WAL mode and every commit() is a transaction,
// so a recorder cut by SIGKILL leaves a file that opens and holds every sample
// up to its last commit. Bounded: add() refuses once the file (database and
// write-ahead log) would pass its size limit. No DDS in here.
#include <cstdint>
#include <functional>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

struct sqlite3;
struct sqlite3_stmt;

namespace kairos::tools {

struct RecordingError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct RecordedSample {
  long long seq = 0;
  std::string topic;
  long long received_unix_ns = 0;
  long long step = 0;
  int follower = 0;
  std::vector<unsigned char> cdr;
};

class RecordingWriter {
 public:
  /// Creates `path` (an existing file is refused: a recording is never
  /// overwritten) with `meta`. `max_bytes` bounds database plus WAL.
  RecordingWriter(const std::string& path, const std::map<std::string, std::string>& meta, long long max_bytes);
  ~RecordingWriter();
  RecordingWriter(const RecordingWriter&) = delete;
  RecordingWriter& operator=(const RecordingWriter&) = delete;

  /// Adds one sample to the open transaction. False (and nothing added) once
  /// the size limit is reached.
  bool add(const std::string& topic, long long received_unix_ns, long long step, int follower,
           const std::vector<unsigned char>& cdr, long long written_unix_ns = 0);
  /// Commits what was added since the last commit; cheap when nothing was.
  void commit();
  long long samples() const { return samples_; }
  long long bytes() const;
  bool full() const { return full_; }

 private:
  void exec(const char* sql);
  sqlite3* db_ = nullptr;
  sqlite3_stmt* insert_ = nullptr;
  std::string path_;
  long long max_bytes_;
  long long samples_ = 0, pending_ = 0, pending_bytes_ = 0, committed_bytes_ = 0;
  bool in_transaction_ = false, full_ = false;
};

class RecordingReader {
 public:
  /// Opens an existing recording read-only; a file that is not one is refused
  /// with a message saying so.
  explicit RecordingReader(const std::string& path);
  ~RecordingReader();
  RecordingReader(const RecordingReader&) = delete;
  RecordingReader& operator=(const RecordingReader&) = delete;

  const std::map<std::string, std::string>& meta() const { return meta_; }
  /// Calls `f` for every sample in order of reception (of `topic` only, when
  /// not empty) until `f` returns false.
  void for_each(const std::string& topic, const std::function<bool(const RecordedSample&)>& f) const;
  /// Samples per topic.
  std::map<std::string, long long> counts() const;

 private:
  sqlite3* db_ = nullptr;
  std::string path_;
  std::map<std::string, std::string> meta_;
};

}  // namespace kairos::tools
