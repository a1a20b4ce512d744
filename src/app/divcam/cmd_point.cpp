// `divcam point`: maps pixel positions through the division model (Eq. 1, 3, 6).
#include <cstdio>
#include <iostream>
#include <memory>

#include "command.hpp"
#include "divcam/core/error.hpp"
#include "divcam/model/division.hpp"
#include "divcam/model/normalization.hpp"
#include "output.hpp"
#include "size_option.hpp"

namespace divcam::cli {
namespace {

struct PointOptions {
  double alpha = 0.0;
  std::string size;
  bool distort = false;
  bool json = false;
  std::vector<double> coordinates;
};

int run_point(const PointOptions& o) {
  const auto [width, height] = parse_size(o.size);
  if (o.coordinates.size() % 2 != 0) throw Error("give pixel positions as pairs U V");
  const model::Normalization norm(width, height);
  const model::DivisionModel lens(o.alpha);
  for (std::size_t i = 0; i < o.coordinates.size(); i += 2) {
    const model::Vec2 pixel(o.coordinates[i], o.coordinates[i + 1]);
    const model::Vec2 x = norm.to_normalized(pixel);
    const auto mapped = o.distort ? lens.distort(x) : lens.undistort(x);
    nlohmann::json line{{"u", pixel.x()}, {"v", pixel.y()}, {"valid", mapped.has_value()}};
    if (mapped) {
      const model::Vec2 out = norm.to_pixel(*mapped);
      line["u_out"] = out.x();
      line["v_out"] = out.y();
    }
    if (o.json) {
      print_json_line(line);
    } else if (mapped) {
      std::printf("%.4f %.4f -> %.4f %.4f\n", pixel.x(), pixel.y(), line["u_out"].get<double>(),
                  line["v_out"].get<double>());
    } else {
      std::printf("%.4f %.4f -> outside the model's domain\n", pixel.x(), pixel.y());
    }
  }
  return 0;
}

const CommandRegistration registration{
    "point", "Map pixel positions through the division model (undistort, or --distort)",
    [](CLI::App& app) {
      auto o = std::make_shared<PointOptions>();
      app.add_option("--alpha", o->alpha, "distortion parameter alpha (Eq. 3)")->required();
      app.add_option("--size", o->size, "image size WxH, e.g. 1280x720")->required();
      app.add_flag("--distort", o->distort, "distort (Eq. 6) instead of undistort (Eq. 3)");
      app.add_flag("--json", o->json, "one JSON object per point on stdout");
      app.add_option("UV", o->coordinates, "pixel positions: U V [U V ...]")->required();
      return [o] { return run_point(*o); };
    }};

}  // namespace
}  // namespace divcam::cli
