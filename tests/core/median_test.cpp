#include "divcam/core/median.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

namespace divcam {
namespace {

TEST(UpperMedian, OddCountGivesTheMiddleValue) {
  std::vector<double> values{5.0, -1.0, 3.0, 9.0, 0.5};
  EXPECT_EQ(upper_median(values), 3.0);
}

TEST(UpperMedian, EvenCountGivesTheUpperOfTheTwoMiddleValues) {
  std::vector<float> values{4.0f, 1.0f, 3.0f, 2.0f};
  EXPECT_EQ(upper_median(values), 3.0f);
  std::vector<int> one{7};
  EXPECT_EQ(upper_median(one), 7);
}

TEST(UpperMedian, AgreesWithTheSortedMiddleOverRandomValues) {
  std::mt19937 random(20261224);
  std::uniform_real_distribution<double> value(-100.0, 100.0);
  for (std::size_t n = 1; n <= 60; ++n) {
    std::vector<double> values(n);
    for (double& v : values) v = value(random);
    std::vector<double> sorted = values;
    std::sort(sorted.begin(), sorted.end());
    EXPECT_EQ(upper_median(values), sorted[n / 2]) << n << " values";
    // Only reordered: the same values remain.
    std::sort(values.begin(), values.end());
    EXPECT_EQ(values, sorted);
  }
}

}  // namespace
}  // namespace divcam
