#include "divcam/rails/types.hpp"

#include <gtest/gtest.h>

namespace divcam::rails {
namespace {

// What options and config files say: every name reads back as its enumerator, and
// anything else (another case, a blank) as none.
TEST(RailTypes, EveryChoiceNameReadsBackAndNothingElse) {
  for (const Polarity p : {Polarity::bright, Polarity::dark, Polarity::either}) EXPECT_EQ(parse_polarity(name(p)), p);
  for (const PairChoice c : {PairChoice::nearest, PairChoice::left, PairChoice::right})
    EXPECT_EQ(parse_pair_choice(name(c)), c);
  EXPECT_EQ(name(Polarity::dark), "dark");
  EXPECT_EQ(name(PairChoice::left), "left");
  for (const char* other : {"", "Bright", "bright ", "nearest1"}) {
    EXPECT_FALSE(parse_polarity(other)) << '"' << other << '"';
    EXPECT_FALSE(parse_pair_choice(other)) << '"' << other << '"';
  }
}

}  // namespace
}  // namespace divcam::rails
