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

// One row's numbers as written: values, and which of them are counts
// (printed as integers, like std::to_string). A row is sized once to the
// header's width and filled in place (recycled rows keep their storage).
struct Row {
  std::vector<double> values;
  std::vector<unsigned char> count;
  std::size_t size = 0;  ///< entries filled
  void start(std::size_t columns) {
    values.resize(columns), count.resize(columns);
    size = 0;
  }
  void add(double v, bool is_count = false) {
    if (size == values.size()) throw std::logic_error("telemetry: a row with more values than the header has columns");
    values[size] = v, count[size] = is_count ? 1 : 0;
    ++size;
  }
  void add(const Vec& v) {  // a vector's entries, none a count
    for (Eigen::Index c = 0; c < v.size(); ++c) add(v(c));
  }
};

// The text of a column's number, kept from the row before: in most runs many
// columns (a fixed critic's weights, counts, a zero attack) repeat row after
// row, and the shortest-form conversion is the writer's whole cost.
struct Cell {
  std::uint64_t bits = 0;
  bool is_count = false, valid = false;
  unsigned char length = 0;
  char text[32];
};

void format_cell(Cell& c, double v, bool is_count) {
  std::uint64_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  if (c.valid && c.bits == bits && c.is_count == is_count) return;
  char* end;
  if (is_count) end = std::to_chars(c.text, c.text + sizeof c.text, static_cast<long>(v)).ptr;
  else if (std::isnan(v)) end = std::copy_n("nan", 3, c.text);
  else end = std::to_chars(c.text, c.text + sizeof c.text, v).ptr;
  c.length = static_cast<unsigned char>(end - c.text);
  c.bits = bits, c.is_count = is_count, c.valid = true;
}

}  // namespace

struct TelemetryWriter::Queue {
  static constexpr std::size_t kMaxQueued = 4096, kBatch = 64;
  std::mutex mutex;
  std::condition_variable changed;
  std::deque<Row> rows;      ///< waiting to be written
  std::vector<Row> free;     ///< written, their storage kept for the next
  std::size_t columns = 0;   ///< the header's width: every row is sized to it
  bool stop = false;
  long flush_requests = 0, flushes_done = 0;
  std::exception_ptr error;
  std::thread worker;
};

TelemetryWriter::TelemetryWriter(const std::string& path, int followers, int n, int m, int basis)
    : path_(path), queue_(std::make_unique<Queue>()) {
  file_ = std::fopen(path.c_str(), "w");
  if (!file_) throw std::runtime_error("cannot write telemetry to " + path);
  std::string header;
  const auto columns = telemetry_header(followers, n, m, basis);
  queue_->columns = columns.size();
  for (const auto& c : columns) header += (header.empty() ? "" : ",") + c;
  header += '\n';
  std::fputs(header.c_str(), file_);
  // In a SCHED_FIFO process (--realtime-priority) the thread inherits the
  // process's priority, and keeps it: lowered (to normal scheduling, or to
  // the lowest real-time priority) it made the plant's command latency worse,
  // p99 6.3-9.8 ms against 2.4-5.5 ms beside stress-ng, as the plant's
  // write() then waits on the queue's mutex behind it. A lock-free ring made
  // lowering harmless but gained nothing, so it was not kept (docs/benchmarks.md).
  queue_->worker = std::thread([this] { write_rows(); });
}

// The writer's thread: woken for a batch of rows, a flush or the end, it
// writes every queued row, then flushes when asked.
void TelemetryWriter::write_rows() {
  Queue& q = *queue_;
  std::vector<Cell> cells;
  std::string line;
  long rows = 0;
  Row row;
  std::unique_lock lock(q.mutex);
  for (;;) {
    q.changed.wait(lock, [&] { return q.stop || q.rows.size() >= Queue::kBatch || q.flush_requests > q.flushes_done; });
    while (!q.rows.empty()) {
      std::swap(row, q.rows.front());
      q.rows.pop_front();
      if (q.rows.size() + 1 == Queue::kMaxQueued) q.changed.notify_all();  // room in a full queue
      const bool failed = q.error != nullptr;
      lock.unlock();
      bool ok = true;
      if (!failed) {
        if (cells.size() < row.size) cells.resize(row.size);
        line.clear();
        for (std::size_t c = 0; c < row.size; ++c) {
          format_cell(cells[c], row.values[c], row.count[c] != 0);
          if (c > 0) line += ',';
          line.append(cells[c].text, cells[c].length);
        }
        line += '\n';
        ok = std::fputs(line.c_str(), file_) >= 0;
        if (ok && ++rows % 500 == 0) ok = std::fflush(file_) == 0;
      }
      lock.lock();
      if (!ok && !q.error) q.error = std::make_exception_ptr(std::runtime_error("write failed: " + path_));
      if (q.free.size() < Queue::kMaxQueued) q.free.push_back(std::move(row));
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
  Queue& q = *queue_;
  std::unique_lock lock(q.mutex);
  if (q.error) std::rethrow_exception(q.error);
  if (!file_) throw std::runtime_error("telemetry " + path_ + " is closed");
  q.changed.wait(lock, [&] { return q.rows.size() < Queue::kMaxQueued || q.error; });
  if (q.error) std::rethrow_exception(q.error);
  Row row;
  if (!q.free.empty()) row = std::move(q.free.back()), q.free.pop_back();
  lock.unlock();
  row.start(q.columns);
  row.add(r.t);
  row.add(r.leader);
  for (const auto& f : r.followers) {
    row.add(f.x);
    row.add(f.command);
    row.add(f.attack);
    row.add(f.disturbance);
    row.add(f.chi);
    row.add(f.weights);
    row.add(f.residual);
    row.add(f.sigma_min);
    row.add(static_cast<double>(f.handovers), true);
    row.add(f.cost);
  }
  lock.lock();
  q.rows.push_back(std::move(row));
  // The thread is woken for batches: a wake-up per row would cost more than the row.
  if (q.rows.size() == Queue::kBatch || q.rows.size() >= Queue::kMaxQueued) q.changed.notify_all();
}

void TelemetryWriter::flush() {
  Queue& q = *queue_;
  std::unique_lock lock(q.mutex);
  if (file_ && q.worker.joinable()) {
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
