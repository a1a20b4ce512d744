// What `divcam export` and `divcam calibrate --export` share: writing an exported
// camera file and describing it in --json.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "divcam/calib/export.hpp"

namespace divcam::cli {

// Writes `text` to `path` (replacing it). Throws divcam::Error naming the file.
void write_export_file(const std::string& text, const std::string& path);

// The camera of an export as --json reports it: format, file, K, D and the residual.
nlohmann::json export_json(const calib::Export& exported, calib::ExportFormat format, const std::string& path);

}  // namespace divcam::cli
