// RingBuffer: the fixed-capacity FIFO behind the certified learner's histories.
#include <gtest/gtest.h>

#include <vector>

#include "kairos/ring_buffer.hpp"

using kairos::RingBuffer;

TEST(RingBuffer, KeepsTheNewestInOrderOnceFull) {
  RingBuffer<int> r(3);
  EXPECT_TRUE(r.empty());
  for (int v = 1; v <= 7; ++v) {
    r.push_back(v);
    // Oracle: the last min(v, 3) values pushed, oldest first.
    std::vector<int> expected;
    for (int w = std::max(1, v - 2); w <= v; ++w) expected.push_back(w);
    EXPECT_EQ(std::vector<int>(r.begin(), r.end()), expected) << "after pushing " << v;
    EXPECT_EQ(r.front(), expected.front());
    EXPECT_EQ(r.back(), v);
    for (std::size_t i = 0; i < r.size(); ++i) EXPECT_EQ(r[i], expected[i]);
  }
  EXPECT_TRUE(r.full());
  r.pop_front();
  EXPECT_EQ(std::vector<int>(r.begin(), r.end()), (std::vector<int>{6, 7}));
  r.push_back(8);
  r.push_back(9);
  EXPECT_EQ(std::vector<int>(r.begin(), r.end()), (std::vector<int>{7, 8, 9}));
  r.clear();
  EXPECT_EQ(r.size(), 0u);
  EXPECT_THROW(r.pop_front(), std::logic_error);
}

TEST(RingBuffer, CapacityZeroHoldsNothing) {
  RingBuffer<int> r(0);
  r.push_back(1);
  EXPECT_TRUE(r.empty());
  EXPECT_EQ(r.begin(), r.end());
}
