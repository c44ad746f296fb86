#include <gtest/gtest.h>
#include "kairos/graph.hpp"
TEST(Graph, Placeholder) { EXPECT_TRUE(true); }
