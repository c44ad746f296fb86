#include "recording.hpp"

#include <sqlite3.h>

#include <filesystem>

namespace kairos::tools {

namespace {

// How long a statement waits for another connection's lock before it fails
// with "database is locked" (SQLite's default: not at all).
constexpr int kBusyTimeoutMs = 5000;

std::string sqlite_message(sqlite3* db, const std::string& path, const std::string& what) {
  return path + ": " + what + ": " + (db ? sqlite3_errmsg(db) : "out of memory");
}

}  // namespace

RecordingWriter::RecordingWriter(const std::string& path, const std::map<std::string, std::string>& meta,
                                 long long max_bytes)
    : path_(path), max_bytes_(max_bytes) {
  if (std::filesystem::exists(path)) throw RecordingError(path + ": exists; a recording is never overwritten");
  if (max_bytes <= 0) throw RecordingError(path + ": the size limit must be positive");
  if (sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr) != SQLITE_OK) {
    const std::string m = sqlite_message(db_, path, "cannot create");
    sqlite3_close(db_);
    db_ = nullptr;
    throw RecordingError(m);
  }
  // A reader of the recording as it is made (kairos-echo --from, a test's
  // poll) can hold a lock for a moment, while the file is set up or the log
  // checkpointed: wait for it rather than fail. With no timeout, a CI run
  // (of 0136efb) lost a recorder at "CREATE TABLE meta(...): database is locked".
  sqlite3_busy_timeout(db_, kBusyTimeoutMs);
  try {
    // WAL: a commit appends to the log, and a killed writer's committed
    // transactions are in the file when it is next opened. synchronous=NORMAL
    // gives up durability only against a power cut, not a killed process.
    exec("PRAGMA journal_mode=WAL");
    exec("PRAGMA synchronous=NORMAL");
    exec("CREATE TABLE meta(key TEXT PRIMARY KEY, value TEXT NOT NULL)");
    exec("CREATE TABLE samples(seq INTEGER PRIMARY KEY, topic TEXT NOT NULL, received_unix_ns INTEGER NOT NULL, "
         "step INTEGER NOT NULL, follower INTEGER NOT NULL, cdr BLOB NOT NULL, written_unix_ns INTEGER NOT NULL DEFAULT 0)");
    sqlite3_stmt* m = nullptr;
    if (sqlite3_prepare_v2(db_, "INSERT INTO meta VALUES(?, ?)", -1, &m, nullptr) != SQLITE_OK)
      throw RecordingError(sqlite_message(db_, path_, "prepare"));
    for (const auto& [k, v] : meta) {
      sqlite3_bind_text(m, 1, k.c_str(), -1, SQLITE_TRANSIENT);
      sqlite3_bind_text(m, 2, v.c_str(), -1, SQLITE_TRANSIENT);
      if (sqlite3_step(m) != SQLITE_DONE) {
        sqlite3_finalize(m);
        throw RecordingError(sqlite_message(db_, path_, "write meta"));
      }
      sqlite3_reset(m);
    }
    sqlite3_finalize(m);
    if (sqlite3_prepare_v2(db_, "INSERT INTO samples(topic, received_unix_ns, step, follower, cdr, written_unix_ns) VALUES(?, ?, ?, ?, ?, ?)",
                           -1, &insert_, nullptr) != SQLITE_OK)
      throw RecordingError(sqlite_message(db_, path_, "prepare"));
    committed_bytes_ = bytes();
  } catch (...) {
    sqlite3_finalize(insert_);
    sqlite3_close(db_);
    throw;
  }
}

RecordingWriter::~RecordingWriter() {
  try {
    commit();
  } catch (...) {
    // the destructor keeps what was committed; the caller saw commit() errors
  }
  sqlite3_finalize(insert_);
  sqlite3_close(db_);
}

void RecordingWriter::exec(const char* sql) {
  char* error = nullptr;
  if (sqlite3_exec(db_, sql, nullptr, nullptr, &error) != SQLITE_OK) {
    const std::string m = path_ + ": " + sql + ": " + (error ? error : "failed");
    sqlite3_free(error);
    throw RecordingError(m);
  }
}

long long RecordingWriter::bytes() const {
  namespace fs = std::filesystem;
  std::error_code ec;
  long long total = 0;
  for (const auto& p : {path_, path_ + "-wal"})
    if (const auto s = fs::file_size(p, ec); !ec) total += static_cast<long long>(s);
  return total;
}

bool RecordingWriter::add(const std::string& topic, long long received_unix_ns, long long step, int follower,
                          const std::vector<unsigned char>& cdr, long long written_unix_ns) {
  // Bound: what is on disk plus what this transaction adds (with ~64 bytes
  // of row and index overhead each) must stay within the limit.
  const long long row = static_cast<long long>(cdr.size() + topic.size()) + 64;
  if (full_ || committed_bytes_ + pending_bytes_ + row > max_bytes_) {
    full_ = true;
    return false;
  }
  if (!in_transaction_) {
    exec("BEGIN");
    in_transaction_ = true;
  }
  sqlite3_bind_text(insert_, 1, topic.c_str(), static_cast<int>(topic.size()), SQLITE_STATIC);
  sqlite3_bind_int64(insert_, 2, received_unix_ns);
  sqlite3_bind_int64(insert_, 3, step);
  sqlite3_bind_int(insert_, 4, follower);
  if (cdr.empty()) sqlite3_bind_zeroblob(insert_, 5, 0);  // a null pointer would bind NULL
  else sqlite3_bind_blob(insert_, 5, cdr.data(), static_cast<int>(cdr.size()), SQLITE_STATIC);
  sqlite3_bind_int64(insert_, 6, written_unix_ns);
  const int rc = sqlite3_step(insert_);
  sqlite3_reset(insert_);
  if (rc != SQLITE_DONE) throw RecordingError(sqlite_message(db_, path_, "insert"));
  ++samples_;
  ++pending_;
  pending_bytes_ += row;
  return true;
}

void RecordingWriter::commit() {
  if (!in_transaction_) return;
  exec("COMMIT");
  in_transaction_ = false;
  pending_ = 0;
  pending_bytes_ = 0;
  committed_bytes_ = bytes();
}

RecordingReader::RecordingReader(const std::string& path) : path_(path) {
  if (!std::filesystem::is_regular_file(path)) throw RecordingError(path + ": no such recording");
  // Read-write open (never written): a WAL left by a killed recorder is
  // only read back when the reader may create the -shm index beside it.
  if (sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READWRITE, nullptr) != SQLITE_OK &&
      sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
    const std::string m = sqlite_message(db_, path, "cannot open");
    sqlite3_close(db_);
    db_ = nullptr;
    throw RecordingError(m);
  }
  sqlite3_busy_timeout(db_, kBusyTimeoutMs);  // the recorder may be writing it
  sqlite3_stmt* s = nullptr;
  if (sqlite3_prepare_v2(db_, "SELECT key, value FROM meta", -1, &s, nullptr) != SQLITE_OK) {
    const std::string m = path + ": not a Kairos recording (" + sqlite3_errmsg(db_) + ")";
    sqlite3_close(db_);
    db_ = nullptr;
    throw RecordingError(m);
  }
  while (sqlite3_step(s) == SQLITE_ROW)
    meta_[reinterpret_cast<const char*>(sqlite3_column_text(s, 0))] = reinterpret_cast<const char*>(sqlite3_column_text(s, 1));
  sqlite3_finalize(s);
}

RecordingReader::~RecordingReader() { sqlite3_close(db_); }

void RecordingReader::for_each(const std::string& topic, const std::function<bool(const RecordedSample&)>& f) const {
  sqlite3_stmt* s = nullptr;
  const char* sql = topic.empty()
                        ? "SELECT seq, topic, received_unix_ns, step, follower, cdr FROM samples ORDER BY seq"
                        : "SELECT seq, topic, received_unix_ns, step, follower, cdr FROM samples WHERE topic = ? ORDER BY seq";
  if (sqlite3_prepare_v2(db_, sql, -1, &s, nullptr) != SQLITE_OK)
    throw RecordingError(sqlite_message(db_, path_, "read samples"));
  if (!topic.empty()) sqlite3_bind_text(s, 1, topic.c_str(), -1, SQLITE_TRANSIENT);
  RecordedSample r;
  int rc;
  while ((rc = sqlite3_step(s)) == SQLITE_ROW) {
    r.seq = sqlite3_column_int64(s, 0);
    r.topic = reinterpret_cast<const char*>(sqlite3_column_text(s, 1));
    r.received_unix_ns = sqlite3_column_int64(s, 2);
    r.step = sqlite3_column_int64(s, 3);
    r.follower = sqlite3_column_int(s, 4);
    const auto* blob = static_cast<const unsigned char*>(sqlite3_column_blob(s, 5));
    if (blob) r.cdr.assign(blob, blob + sqlite3_column_bytes(s, 5));
    else r.cdr.clear();
    if (!f(r)) break;
  }
  sqlite3_finalize(s);
  if (rc != SQLITE_ROW && rc != SQLITE_DONE) throw RecordingError(sqlite_message(db_, path_, "read samples"));
}

std::map<std::string, long long> RecordingReader::counts() const {
  std::map<std::string, long long> out;
  sqlite3_stmt* s = nullptr;
  if (sqlite3_prepare_v2(db_, "SELECT topic, COUNT(*) FROM samples GROUP BY topic", -1, &s, nullptr) != SQLITE_OK)
    throw RecordingError(sqlite_message(db_, path_, "count samples"));
  while (sqlite3_step(s) == SQLITE_ROW)
    out[reinterpret_cast<const char*>(sqlite3_column_text(s, 0))] = sqlite3_column_int64(s, 1);
  sqlite3_finalize(s);
  return out;
}

}  // namespace kairos::tools
