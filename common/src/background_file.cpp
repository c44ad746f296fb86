#include "kairos/background_file.hpp"

#include <spdlog/spdlog.h>

#include "kairos/files.hpp"

namespace kairos {

BackgroundFile::BackgroundFile(std::string path, std::chrono::milliseconds min_interval)
    : path_(std::move(path)), min_interval_(min_interval), thread_([this] { run(); }) {}

BackgroundFile::~BackgroundFile() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_one();
  thread_.join();  // the thread writes what is waiting first
  if (failure_) {
    try {
      std::rethrow_exception(failure_);
    } catch (const std::exception& e) {
      spdlog::error("{}", e.what());
    }
  }
}

void BackgroundFile::rethrow_failure() {
  if (!failure_) return;
  auto f = failure_;
  failure_ = nullptr;
  std::rethrow_exception(f);
}

void BackgroundFile::submit(std::string text) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    rethrow_failure();
    ++submitted_;
    if (waiting_) ++superseded_;
    waiting_ = std::move(text);
  }
  wake_.notify_one();
}

bool BackgroundFile::flush(std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mutex_);
  if (waiting_) {
    urgent_ = true;
    wake_.notify_one();
  }
  const bool done = done_.wait_for(lock, timeout, [&] { return !waiting_ && !writing_; });
  rethrow_failure();
  return done;
}

bool BackgroundFile::ready() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return !waiting_ && !writing_ && std::chrono::steady_clock::now() >= next_write_;
}

long BackgroundFile::submitted() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return submitted_;
}

long BackgroundFile::written() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return written_;
}

long BackgroundFile::superseded() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return superseded_;
}

void BackgroundFile::run() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    wake_.wait(lock, [&] { return waiting_ || stopping_; });
    if (!waiting_) return;  // stopping, nothing left
    wake_.wait_until(lock, next_write_, [&] { return stopping_ || urgent_; });  // newer submissions replace this one meanwhile
    urgent_ = false;
    next_write_ = std::chrono::steady_clock::now() + min_interval_;
    std::string text = std::move(*waiting_);
    waiting_.reset();
    writing_ = true;
    lock.unlock();
    std::exception_ptr failure;
    try {
      write_atomically(path_, text);
    } catch (const std::exception&) {
      failure = std::current_exception();
    }
    lock.lock();
    writing_ = false;
    if (failure) failure_ = failure;
    else ++written_;
    done_.notify_all();
  }
}

}  // namespace kairos
