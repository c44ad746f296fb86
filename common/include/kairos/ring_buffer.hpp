#pragma once
// A fixed-capacity FIFO: push_back past the capacity drops the oldest
// element. Its storage is made once, so that pushing allocates nothing once
// every slot has held an element of the final size (the per-step histories
// of the certified learner: recent chi, u, G_ii, the window points).
// Indexing and iteration go oldest to newest.
#include <cstddef>
#include <iterator>
#include <stdexcept>
#include <vector>

namespace kairos {

template <class T>
class RingBuffer {
 public:
  explicit RingBuffer(std::size_t capacity = 0) : slots_(capacity) {}

  std::size_t capacity() const { return slots_.size(); }
  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  bool full() const { return size_ == slots_.size(); }
  void clear() { head_ = size_ = 0; }

  /// Appends; when full, the oldest element is overwritten (with capacity 0,
  /// at once).
  void push_back(const T& value) {
    if (slots_.empty()) return;
    slots_[(head_ + size_) % slots_.size()] = value;
    if (full()) head_ = (head_ + 1) % slots_.size();
    else ++size_;
  }
  void pop_front() {
    if (empty()) throw std::logic_error("RingBuffer: pop_front when empty");
    head_ = (head_ + 1) % slots_.size();
    --size_;
  }

  const T& operator[](std::size_t i) const { return slots_[(head_ + i) % slots_.size()]; }
  const T& front() const { return (*this)[0]; }
  const T& back() const { return (*this)[size_ - 1]; }

  class const_iterator {
   public:
    using iterator_category = std::forward_iterator_tag;
    using value_type = T;
    using difference_type = std::ptrdiff_t;
    using pointer = const T*;
    using reference = const T&;
    const_iterator() = default;
    const_iterator(const RingBuffer* ring, std::size_t i) : ring_(ring), i_(i) {}
    reference operator*() const { return (*ring_)[i_]; }
    pointer operator->() const { return &(*ring_)[i_]; }
    const_iterator& operator++() {
      ++i_;
      return *this;
    }
    const_iterator operator++(int) {
      const_iterator old = *this;
      ++i_;
      return old;
    }
    bool operator==(const const_iterator& o) const { return i_ == o.i_ && ring_ == o.ring_; }
    bool operator!=(const const_iterator& o) const { return !(*this == o); }

   private:
    const RingBuffer* ring_ = nullptr;
    std::size_t i_ = 0;
  };
  const_iterator begin() const { return {this, 0}; }
  const_iterator end() const { return {this, size_}; }

 private:
  std::vector<T> slots_;
  std::size_t head_ = 0;  ///< slot of the oldest element
  std::size_t size_ = 0;
};

}  // namespace kairos
