#pragma once

namespace divcam {

// The project version, from CMakeLists.txt (project(... VERSION ...)).
inline constexpr const char* kVersion = DIVCAM_VERSION;

}  // namespace divcam
