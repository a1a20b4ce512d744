// Feeds arbitrary bytes to the calibration file reader. It must return a calibration or
// throw divcam::Error; a calibration it returns has a finite lens and an image size, and
// what format_calibration writes of it reads back to the same lens and size.
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "divcam/calib/calibration_file.hpp"
#include "divcam/core/error.hpp"
#include "input_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace calib = divcam::calib;
  calib::Calibration c;
  {
    const InputFile file(data, size);
    try {
      c = calib::read_calibration(file.path());
    } catch (const divcam::Error&) {
      return 0;
    }
  }
  if (!std::isfinite(c.alpha) || !std::isfinite(c.alpha1) || !std::isfinite(c.alpha2) || c.width < 1 || c.height < 1)
    __builtin_trap();
  const std::string text = calib::format_calibration(c);
  const InputFile again(reinterpret_cast<const std::uint8_t*>(text.data()), text.size());
  const auto back = calib::read_calibration(again.path());  // a divcam::Error here escapes: a finding
  if (back.model != c.model || back.width != c.width || back.height != c.height) __builtin_trap();
  return 0;
}
