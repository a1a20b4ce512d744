// Ground truth as JSON (the file written beside every synthetic output). Angles in
// radians, lengths in metres, pixel positions in the OpenCV convention of Eq. 1 (the
// centre of pixel (C, R) at (C, R)); scene lines and circle centres homogeneous. Board
// truth says per tag and line whether the occluder covers some of it ("occluded") and how
// much ("occluded_share"), and describes the occluder under "occlusion".
#pragma once

#include <nlohmann/json.hpp>

#include "divcam/synth/board_scene.hpp"
#include "divcam/synth/rails_scene.hpp"

namespace divcam::synth {

nlohmann::json to_json(const Lens& lens);
nlohmann::json to_json(const Pose& pose);
nlohmann::json to_json(const Camera& camera);
nlohmann::json to_json(const Effects& effects);
nlohmann::json to_json(const ImageLine& line);
nlohmann::json to_json(const BoardTruth& truth);
nlohmann::json to_json(const RailsTruth& truth);

}  // namespace divcam::synth
