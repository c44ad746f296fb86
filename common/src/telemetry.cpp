#include "kairos/telemetry.hpp"

#include "kairos/graph.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <cstring>
#include <deque>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <thread>

namespace kairos {

StreamingHistogram::StreamingHistogram(double resolution, double range)
    : resolution_(resolution), bins_(static_cast<std::size_t>(std::ceil(range / resolution)) + 1, 0) {}

void StreamingHistogram::add(double v) {
  if (!(v >= 0)) v = 0;
  const auto bin = std::min(bins_.size() - 1, static_cast<std::size_t>(v / resolution_));
  ++bins_[bin];
  ++count_;
  max_ = std::max(max_, v);
}

double StreamingHistogram::quantile(double q) const {
  if (count_ == 0) return std::nan("");
  const long target = static_cast<long>(std::ceil(q * static_cast<double>(count_)));
  long seen = 0;
  for (std::size_t b = 0; b < bins_.size(); ++b) {
    seen += bins_[b];
    if (seen >= std::max(1L, target)) return b + 1 == bins_.size() ? max_ : std::min(max_, static_cast<double>(b) * resolution_);
  }
  return max_;
}

std::vector<std::string> telemetry_header(int followers, int n, int m, int basis) {
  std::vector<std::string> h{"t"};
  for (int c = 0; c < n; ++c) h.push_back("x0_" + std::to_string(c));
  for (int i = 1; i <= followers; ++i) {
    const auto id = std::to_string(i);
    for (int c = 0; c < n; ++c) h.push_back("x" + id + "_" + std::to_string(c));
    for (int c = 0; c < m; ++c) h.push_back("uc" + id + "_" + std::to_string(c));
    for (int c = 0; c < m; ++c) h.push_back("ua" + id + "_" + std::to_string(c));
    for (int c = 0; c < m; ++c) h.push_back("w" + id + "_" + std::to_string(c));
    for (int c = 0; c < n; ++c) h.push_back("chi" + id + "_" + std::to_string(c));
    for (int c = 0; c < basis; ++c) h.push_back("W" + id + "_" + std::to_string(c));
    h.push_back("residual" + id);
    h.push_back("sigma" + id);
    h.push_back("handovers" + id);
    h.push_back("cost" + id);
  }
  return h;
}

void append_number(std::string& out, double v) {
  char buf[32];
  if (std::isnan(v)) {
    out += "nan";
    return;
  }
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, res.ptr);
}

namespace {

// The text of a column's number, kept from the row before: in most runs many
// columns (a fixed critic's weights, counts, a zero attack) repeat row after
// row, and the shortest-form conversion is the writer's whole cost.
struct Cell {
  std::uint64_t bits = 0;
  bool valid = false;
  unsigned char length = 0;
  char text[32];
};

void format_cell(Cell& c, double v) {
  std::uint64_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  if (c.valid && c.bits == bits) return;
  char* end;
  if (std::isnan(v)) end = std::copy_n("nan", 3, c.text);
  else end = std::to_chars(c.text, c.text + sizeof c.text, v).ptr;
  c.length = static_cast<unsigned char>(end - c.text);
  c.bits = bits, c.valid = true;
}

void format_count(Cell& c, long v) {  // a count, as std::to_string prints it
  const auto bits = static_cast<std::uint64_t>(v);
  if (c.valid && c.bits == bits) return;
  c.length = static_cast<unsigned char>(std::to_chars(c.text, c.text + sizeof c.text, v).ptr - c.text);
  c.bits = bits, c.valid = true;
}

// A record as a flat row of numbers in telemetry_header's order (t, x0,
// then per follower x, u_c, u_a, omega, chi, W, residual, sigma, hand-overs,
// cost): what write() copies on the caller's thread and the writer's thread
// formats.
struct RowLayout {
  int followers, n, m, basis;
  std::size_t width() const {
    return 1 + static_cast<std::size_t>(n) + static_cast<std::size_t>(followers) * per_follower();
  }
  std::size_t per_follower() const { return static_cast<std::size_t>(2 * n + 3 * m + basis + 4); }

  void pack(const StepRecord& r, std::vector<double>& row) const {
    row.resize(width());
    double* p = row.data();
    auto put = [&p](const Vec& v) { p = std::copy(v.data(), v.data() + v.size(), p); };
    *p++ = r.t;
    put(r.leader);
    for (const auto& f : r.followers) {
      put(f.x), put(f.command), put(f.attack), put(f.disturbance), put(f.chi), put(f.weights);
      *p++ = f.residual, *p++ = f.sigma_min, *p++ = static_cast<double>(f.handovers), *p++ = f.cost;
    }
  }
};

// One row of text from a packed row; the header's hand-over columns are
// counts (printed as integers).
class RowFormatter {
 public:
  explicit RowFormatter(const std::vector<std::string>& header) : counts_(header.size()), cells_(header.size()) {
    for (std::size_t c = 0; c < header.size(); ++c) counts_[c] = header[c].starts_with("handovers");
  }
  const std::string& format(const std::vector<double>& values) {
    line_.clear();
    for (std::size_t c = 0; c < values.size(); ++c) {
      Cell& cell = cells_[c];
      if (counts_[c]) format_count(cell, static_cast<long>(values[c]));
      else format_cell(cell, values[c]);
      if (c > 0) line_ += ',';
      line_.append(cell.text, cell.length);
    }
    line_ += '\n';
    return line_;
  }

 private:
  std::vector<bool> counts_;
  std::vector<Cell> cells_;
  std::string line_;
};

// "what has n entries, expected e" for a record that does not fit the header.
void require_width(const Vec& v, int expected, const char* what, std::size_t follower) {
  if (v.size() != expected)
    throw std::logic_error("telemetry: follower " + std::to_string(follower + 1) + "'s " + what + " has " +
                           std::to_string(v.size()) + " entries, the header " + std::to_string(expected));
}

}  // namespace

constexpr std::size_t kFileBuffer = 64 * 1024;  // bytes of telemetry stdio holds before a write(2)

struct TelemetryWriter::Queue {
  static constexpr std::size_t kMaxQueued = 4096, kBatch = 64;
  struct Row {
    std::vector<double> values;  ///< RowLayout's order
  };
  std::mutex mutex;
  std::condition_variable changed;
  std::deque<Row> records;  ///< handed to the thread, waiting to be written
  std::vector<Row> free;    ///< written, their storage kept for the next
  bool stop = false;
  long flush_requests = 0, flushes_done = 0;
  std::exception_ptr error;
  std::thread worker;
  std::unique_ptr<char[]> file_buffer;  ///< stdio's buffer for the file, until fclose
  // The caller's side, touched by write() and flush() only: rows are handed
  // over a batch at a time, so a step takes no lock (one in kBatch does).
  std::vector<Row> pending, spare;

  /// Moves the pending rows to the thread (waiting while kMaxQueued are
  /// queued) and takes back the written ones; throws a recorded error.
  void hand_over(std::unique_lock<std::mutex>& lock) {
    if (error) std::rethrow_exception(error);
    changed.wait(lock, [&] { return records.size() < kMaxQueued || error; });
    if (error) std::rethrow_exception(error);
    for (auto& r : pending) records.push_back(std::move(r));
    pending.clear();
    if (spare.empty()) std::swap(spare, free);
    changed.notify_all();
  }
};

TelemetryWriter::TelemetryWriter(const std::string& path, int followers, int n, int m, int basis)
    : path_(path), followers_(followers), n_(n), m_(m), basis_(basis), queue_(std::make_unique<Queue>()) {
  file_ = std::fopen(path.c_str(), "w");
  if (!file_) throw std::runtime_error("cannot write telemetry to " + path);
  try {
    // 64 KiB instead of stdio's 4 KiB: a 60 s run of 4 followers (8.9 MB) made
    // 2 179 write(2) calls, about 1 µs each on these VMs before any copying.
    // A crash loses what the buffer holds: 44 of paper-baseline's rows, fewer
    // than the batch of 64 rows that waits in memory before its hand-over.
    // (glibc ignores the size unless given the storage.)
    queue_->file_buffer = std::make_unique<char[]>(kFileBuffer);
    std::setvbuf(file_, queue_->file_buffer.get(), _IOFBF, kFileBuffer);
    std::string header;
    for (const auto& c : telemetry_header(followers, n, m, basis)) header += (header.empty() ? "" : ",") + c;
    header += '\n';
    std::fputs(header.c_str(), file_);
    // In a SCHED_FIFO process (--realtime-priority) the thread inherits the
    // process's priority, and keeps it: lowered (to normal scheduling, or to
    // the lowest real-time priority) it made the plant's command latency worse,
    // p99 6.3-9.8 ms against 2.4-5.5 ms beside stress-ng, as the plant's
    // write() then waits on the queue's mutex behind it. A lock-free ring made
    // lowering harmless but gained nothing, so it was not kept (docs/benchmarks.md).
    queue_->worker = std::thread([this] { write_rows(); });
  } catch (...) {  // no destructor runs: close the file before its buffer goes
    std::fclose(file_);
    file_ = nullptr;
    throw;
  }
}

// The writer's thread: woken for a batch of rows, a flush or the end, it
// takes every queued row at once and writes each, then flushes when asked.
void TelemetryWriter::write_rows() {
  Queue& q = *queue_;
  RowFormatter formatter(telemetry_header(followers_, n_, m_, basis_));
  std::deque<Queue::Row> batch;
  long rows = 0;
  std::unique_lock lock(q.mutex);
  for (;;) {
    q.changed.wait(lock, [&] { return q.stop || q.records.size() >= Queue::kBatch || q.flush_requests > q.flushes_done; });
    while (!q.records.empty()) {
      std::swap(batch, q.records);
      q.changed.notify_all();  // room in the queue
      bool ok = q.error == nullptr;
      lock.unlock();
      for (const auto& row : batch) {
        if (!ok) break;
        const std::string& line = formatter.format(row.values);  // fwrite: no strlen of the line
        ok = std::fwrite(line.data(), 1, line.size(), file_) == line.size();
        if (ok && ++rows % 500 == 0) ok = std::fflush(file_) == 0;
      }
      lock.lock();
      if (!ok && !q.error) q.error = std::make_exception_ptr(std::runtime_error("write failed: " + path_));
      for (auto& r : batch)
        if (q.free.size() < Queue::kMaxQueued) q.free.push_back(std::move(r));
      batch.clear();
    }
    if (q.flush_requests > q.flushes_done) {
      const long asked = q.flush_requests;
      const bool failed = q.error != nullptr;
      lock.unlock();
      const bool ok = failed || std::fflush(file_) == 0;
      lock.lock();
      if (!ok && !q.error) q.error = std::make_exception_ptr(std::runtime_error("flush failed: " + path_));
      q.flushes_done = asked;
      q.changed.notify_all();
    }
    if (q.stop) return;
  }
}

TelemetryWriter::~TelemetryWriter() {
  try {
    close();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "telemetry: %s\n", e.what());
  }
}

void TelemetryWriter::write(const StepRecord& r) {
  if (static_cast<int>(r.followers.size()) != followers_)
    throw std::logic_error("telemetry: a record of " + std::to_string(r.followers.size()) + " followers, the header " +
                           std::to_string(followers_));
  if (r.leader.size() != n_) throw std::logic_error("telemetry: the leader's state does not fit the header");
  for (std::size_t i = 0; i < r.followers.size(); ++i) {
    const auto& f = r.followers[i];
    require_width(f.x, n_, "x", i), require_width(f.command, m_, "command", i), require_width(f.attack, m_, "attack", i);
    require_width(f.disturbance, m_, "disturbance", i), require_width(f.chi, n_, "chi", i);
    require_width(f.weights, basis_, "weights", i);
  }
  if (!file_) throw std::runtime_error("telemetry " + path_ + " is closed");
  Queue& q = *queue_;
  Queue::Row row;
  if (!q.spare.empty()) row = std::move(q.spare.back()), q.spare.pop_back();
  RowLayout{followers_, n_, m_, basis_}.pack(r, row.values);  // a recycled row keeps its storage
  q.pending.push_back(std::move(row));
  if (q.pending.size() < Queue::kBatch) return;
  // The thread is woken for batches: a wake-up per row would cost more than the row.
  std::unique_lock lock(q.mutex);
  q.hand_over(lock);
}

void TelemetryWriter::flush() {
  Queue& q = *queue_;
  std::unique_lock lock(q.mutex);
  if (file_ && q.worker.joinable()) {
    q.hand_over(lock);
    const long ticket = ++q.flush_requests;
    q.changed.notify_all();
    q.changed.wait(lock, [&] { return q.flushes_done >= ticket; });
  }
  if (q.error) std::rethrow_exception(q.error);
}

void TelemetryWriter::close() {
  if (!file_) return;
  std::exception_ptr error;
  try {
    flush();
  } catch (...) {
    error = std::current_exception();
  }
  {
    std::lock_guard lock(queue_->mutex);
    queue_->stop = true;
  }
  queue_->changed.notify_all();
  if (queue_->worker.joinable()) queue_->worker.join();
  const bool ok = std::fclose(file_) == 0;
  file_ = nullptr;
  if (error) std::rethrow_exception(error);
  if (!ok) throw std::runtime_error("close failed: " + path_);
}

RunStatistics::RunStatistics(const Scenario& s, double lambda_x)
    : scenario_(s),
      dt_(s.time.dt),
      penalty_(state_penalty(s, lambda_x)),
      cost_(static_cast<std::size_t>(s.followers_count()), 0.0),
      last_state_cost_(cost_.size(), 0.0),
      last_input_cost_(cost_.size(), 0.0),
      first_handover_(cost_.size()),
      cost_at_latest_first_(cost_.size(), 0.0) {}

CostFigures RunStatistics::cost() const {
  CostFigures c;
  c.per_agent = cost_;
  for (double v : cost_) c.total += v;
  for (const auto& h : first_handover_)
    if (h) {
      ++c.agents_handed_over;
      c.latest_first_handover_s = std::max(c.latest_first_handover_s.value_or(*h), *h);
      c.earliest_first_handover_s = std::min(c.earliest_first_handover_s.value_or(*h), *h);
    }
  if (c.latest_first_handover_s) {
    for (std::size_t i = 0; i < cost_.size(); ++i) {
      c.after_handover_per_agent.push_back(cost_[i] - cost_at_latest_first_[i]);
      c.after_handover_total += c.after_handover_per_agent.back();
    }
  }
  return c;
}

void RunStatistics::add(StepRecord& r) {
  // The deadline is judged on the true chi_i, from the plant's states and the
  // true leader: an agent's own chi (the telemetry column) is what it
  // believed, which faults on its inputs can make wrong. Same function and
  // inputs as the agents', so fault-free runs agree bit for bit.
  double chi2 = 0.0, e2 = 0.0;
  shifted_.resize(r.followers.size());
  for (std::size_t i = 0; i < r.followers.size(); ++i) shifted_[i] = r.followers[i].x - scenario_.followers[i].offset;
  for (std::size_t i = 0; i < r.followers.size(); ++i) {
    const auto& f = r.followers[i];
    neighbours_.clear();
    for (int j : scenario_.graph.neighbours(static_cast<int>(i))) neighbours_.push_back(shifted_[static_cast<std::size_t>(j)]);
    const SmallVec chi_i = coordination_error(scenario_.graph, static_cast<int>(i), shifted_[i], neighbours_, r.leader);
    chi2 += chi_i.squaredNorm();
    // J_i: the state term by the trapezoid rule, the held command exactly.
    const double q = penalty_(chi_i);
    if (steps_ > 0) cost_[i] += 0.5 * dt_ * (last_state_cost_[i] + q) + dt_ * last_input_cost_[i];
    last_state_cost_[i] = q;
    last_input_cost_[i] = saturated_utility(f.command, scenario_.control.u_bar, scenario_.control.r);
    r.followers[i].cost = cost_[i];
    e2 += (f.x - r.leader - scenario_.followers[i].offset).squaredNorm();
    for (Eigen::Index l = 0; l < f.command.size(); ++l) {
      const double a = std::abs(f.command(l));
      if (std::isfinite(a)) max_u_ = std::max(max_u_, a);
      if (!(a < scenario_.control.u_bar(l))) bound_held_ = false;
    }
    auto count = [this](const Vec& v) {
      if (v.allFinite()) return;  // nearly always: one vectorised test
      for (Eigen::Index c = 0; c < v.size(); ++c)
        if (!std::isfinite(v(c))) ++nonfinite_;
    };
    count(f.x);
    count(f.command);
    count(f.attack);
    count(f.disturbance);
    // NaN chi and weights: not reported (no command yet in real time, or a forged one), not an error;
    // an agent's weights are finite or its health monitor refused them.
    for (const Vec* v : {&f.chi, &f.weights})
      if (!v->allFinite())
        for (Eigen::Index c = 0; c < v->size(); ++c)
          if (std::isinf((*v)(c))) ++nonfinite_;
    if (std::isinf(f.residual)) ++nonfinite_;  // NaN: no full Bellman window (yet, or again after a resume)
    if (std::isinf(f.sigma_min)) ++nonfinite_;  // NaN: not reported, as chi and weights
  }
  // The latest first hand-over so far: J of every agent at that moment.
  for (std::size_t i = 0; i < r.followers.size(); ++i)
    if (!first_handover_[i] && r.followers[i].handovers > 0) {
      first_handover_[i] = r.t;
      cost_at_latest_first_ = cost_;
    }
  const double chi = std::sqrt(chi2);
  if (steps_ == 0) chi_initial_ = chi;
  chi_final_ = chi;
  e_final_ = std::sqrt(e2);
  if (!(chi <= scenario_.deadline.residual_radius)) last_outside_ = r.t;
  last_t_ = r.t;
  ++steps_;
}

std::optional<double> RunStatistics::entry_time() const {
  if (!last_outside_) return 0.0;
  if (*last_outside_ >= last_t_) return std::nullopt;
  return *last_outside_ + dt_;
}

}  // namespace kairos
