// The one exception type of divcam: every failure a user can cause (bad input, bad
// config, a missing device) is reported through it with a message that says what was
// found and what was expected.
#pragma once

#include <stdexcept>
#include <string>

namespace divcam {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace divcam
