#include "export_file.hpp"

#include <fstream>

#include "divcam/core/error.hpp"

namespace divcam::cli {

void write_export_file(const std::string& text, const std::string& path) {
  std::ofstream file(path, std::ios::binary | std::ios::trunc);
  file << text;
  file.close();
  if (!file) throw Error("cannot write " + path);
}

nlohmann::json export_json(const calib::Export& exported, calib::ExportFormat format, const std::string& path) {
  const calib::PinholeCamera& k = exported.camera;
  return {{"format", calib::name(format)},
          {"file", path},
          {"camera", k.undistorted ? "undistorted" : "raw"},
          {"width", k.width},
          {"height", k.height},
          {"fx", k.fx},
          {"fy", k.fy},
          {"cx", k.cx},
          {"cy", k.cy},
          {"distortion_model", calib::name(k.model)},
          {"distortion_coefficients", k.coefficients},
          {"worst_residual_px", k.worst_residual_px}};
}

}  // namespace divcam::cli
