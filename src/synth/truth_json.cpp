#include "divcam/synth/truth_json.hpp"

#include <algorithm>

namespace divcam::synth {
namespace {

using nlohmann::json;

json vec(const Eigen::Ref<const Eigen::VectorXd>& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

json optional_vec(const std::optional<Vec2>& v) { return v ? vec(*v) : json(nullptr); }

json rail_json(const RailTruth& rail) {
  return {{"x", rail.x},
          {"point", vec(rail.point)},
          {"direction", vec(rail.direction)},
          {"center", to_json(rail.center)},
          {"left_edge", to_json(rail.left)},
          {"right_edge", to_json(rail.right)}};
}

}  // namespace

json to_json(const Lens& lens) {
  json j{{"model", lens_name(lens)}};
  if (const auto* l = std::get_if<DivisionLens>(&lens)) j["alpha"] = l->alpha;
  if (const auto* l = std::get_if<BrownLens>(&lens)) j.update({{"k1", l->k1}, {"k2", l->k2}});
  if (const auto* l = std::get_if<IteratedLens>(&lens)) j.update({{"alpha1", l->alpha1}, {"alpha2", l->alpha2}});
  return j;
}

json to_json(const Pose& pose) {
  json rows = json::array();
  for (int r = 0; r < 3; ++r) rows.push_back(vec(pose.R.row(r).transpose()));
  return {{"R", rows}, {"t", vec(pose.t)}};
}

json to_json(const Camera& camera) {
  return {{"width", camera.width},
          {"height", camera.height},
          {"c", camera.c},
          {"focal_px", camera.focal_px()},
          {"lens", to_json(camera.lens)},
          {"center_offset_px", vec(camera.center_offset_px)},
          {"world_to_camera", to_json(camera.pose)}};
}

json to_json(const Effects& e) {
  return {{"exposure", e.exposure},
          {"light_ramp", e.light_ramp},
          {"light_ramp_angle_rad", e.light_ramp_angle},
          {"vignetting", e.vignetting},
          {"motion_blur_length", e.motion_blur_length},
          {"motion_blur_angle_rad", e.motion_blur_angle},
          {"blur_sigma", e.blur_sigma},
          {"noise_sigma", e.noise_sigma},
          {"bit_depth", e.bit_depth},
          {"full_scale", e.full_scale()},
          {"sample_step", e.sample_step()},
          {"jpeg_quality", e.jpeg_quality},
          {"seed", e.seed}};
}

json to_json(const ImageLine& line) {
  json j{{"scene_line", vec(line.scene_line)}};
  j["circle_center"] = line.circle_center ? vec(*line.circle_center) : json(nullptr);
  j["circle_radius_squared"] = line.circle_radius_squared ? json(*line.circle_radius_squared) : json(nullptr);
  return j;
}

json to_json(const BoardTruth& truth) {
  json tags = json::array();
  for (const TagTruth& tag : truth.tags) {
    json corners = json::array(), camera_corners = json::array();
    for (int k = 0; k < 4; ++k) {
      corners.push_back(optional_vec(tag.corners_px[k]));
      camera_corners.push_back(vec(tag.corners_camera[k]));
    }
    tags.push_back({{"id", tag.id},
                    {"corners_px", corners},
                    {"corners_camera", camera_corners},
                    {"in_image", tag.in_image},
                    {"occluded", tag.occluded},
                    {"occluded_share", tag.occluded_share}});
  }
  json lines = json::array();
  for (const LineTruth& line : truth.lines) {
    json j = to_json(line.image);
    j["axis"] = line.axis == board::BoardLine::Axis::row ? "row" : "column";
    j["index"] = line.index;
    j["far_edge"] = line.far_edge;
    j["occluded"] = line.occluded;
    j["occluded_share"] = line.occluded_share;
    lines.push_back(j);
  }
  json occlusion{{"fraction", truth.occlusion.fraction}, {"side", name(truth.occlusion.side)}};
  auto count = [&](bool TagTruth::*flag) {
    return std::count_if(truth.tags.begin(), truth.tags.end(), [&](const TagTruth& t) { return t.*flag; });
  };
  occlusion["tags_in_image"] = count(&TagTruth::in_image);
  occlusion["tags_occluded"] = count(&TagTruth::occluded);
  occlusion["occluder"] = nullptr;
  if (const auto& o = truth.occluder)
    occlusion["occluder"] = {{"shape", "ellipse"},
                             {"center_px", vec(o->center)},
                             {"axis", vec(o->axis)},
                             {"reach_px", o->reach},
                             {"half_width_px", o->half_width},
                             {"soft_edge_px", o->soft_edge},
                             {"inside",
                              "|((p - center_px).axis / reach_px, (p - center_px).normal / half_width_px)| < 1, "
                              "normal = (-axis[1], axis[0])"},
                             {"coverage", "0 on the outline, rising linearly to 1 at soft_edge_px inside"}};
  return {{"scene", "board"},
          {"camera", to_json(truth.camera)},
          {"board",
           {{"spec", board::format_board_spec(truth.spec)},
            {"style", board::name(truth.spec.style)},
            {"family", board::name(truth.spec.family)},
            {"rows", truth.spec.rows},
            {"cols", truth.spec.cols},
            {"tag_size", truth.spec.tag_size},
            {"spacing", truth.spec.spacing},
            {"first_id", truth.spec.first_id}}},
          {"board_to_world", to_json(truth.board_pose)},
          {"board_to_camera", to_json(truth.board_to_camera)},
          {"black_level", truth.black_level},
          {"white_level", truth.white_level},
          {"corner_order", "bottom-left, bottom-right, top-right, top-left (board.hpp)"},
          {"tags", tags},
          {"lines", lines},
          {"occlusion", occlusion}};
}

json to_json(const RailsTruth& truth) {
  json rails = json::array(), tracks = json::array(), pairs = json::array(), decoys = json::array();
  for (const RailTruth& rail : truth.rails) rails.push_back(rail_json(rail));
  for (std::size_t t = 0; t < truth.tracks.size(); ++t) {
    const TrackTruth& track = truth.tracks[t];
    tracks.push_back({{"x", track.x},
                      {"slope", truth.spec.track_slope(static_cast<int>(t))},
                      {"rails", {rail_json(track.rails[0]), rail_json(track.rails[1])}}});
  }
  for (const TrackPairTruth& pair : truth.pairs)
    pairs.push_back({{"left", pair.left}, {"right", pair.right}, {"distance", pair.distance}, {"rate", pair.rate}});
  for (const DecoyTruth& d : truth.decoys)
    decoys.push_back({{"kind", name(d.decoy.kind)},
                      {"x", d.decoy.x},
                      {"beyond", d.decoy.beyond()},
                      {"edge_point", vec(d.point)},
                      {"edge", to_json(d.edge)}});
  const RailsSpec& s = truth.spec;
  const RailsView& v = truth.view;
  const auto optional = [](const std::optional<int>& i) { return i ? json(*i) : json(nullptr); };
  json curve = nullptr;
  if (s.curve_radius != 0.0)
    curve = {{"radius", s.curve_radius}, {"start", s.curve_start}, {"center", {s.curve_radius, s.curve_start}}};
  return {{"scene", "rails"},
          {"camera", to_json(truth.camera)},
          {"track_distance", truth.rails_pair ? json(truth.pairs[*truth.rails_pair].distance) : json(nullptr)},
          {"gauge", s.gauge},
          {"rails_spec",
           {{"head_width", s.head_width}, {"head_height", s.head_height}, {"sleeper_spacing", s.sleeper_spacing},
            {"sleeper_width", s.sleeper_width}, {"sleeper_length", s.sleeper_length}, {"kerb_width", s.kerb_width},
            {"kerb_height", s.kerb_height}, {"platform_height", s.platform_height},
            {"platform_strip", s.platform_strip}}},
          {"view",
           {{"lateral", v.lateral}, {"along", v.along}, {"height", v.height}, {"yaw_rad", v.yaw},
            {"pitch_rad", v.pitch}, {"roll_rad", v.roll},
            {"shutter_travel", v.shutter_travel}}},
          {"vanishing_point_px", optional_vec(truth.vanishing_point_px)},
          {"rails", rails},
          {"tracks", tracks},
          {"ego_track", optional(truth.ego_track)},
          {"pairs", pairs},
          {"rails_pair", optional(truth.rails_pair)},
          {"decoys", decoys},
          {"curve", curve}};
}

}  // namespace divcam::synth
