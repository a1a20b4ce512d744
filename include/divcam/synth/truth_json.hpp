// Ground truth as JSON (the file written beside every synthetic output). Angles in
// radians, lengths in metres, pixel positions in the OpenCV convention of Eq. 1 (the
// center of pixel (C, R) at (C, R)); scene lines and circle centers homogeneous. Board
// truth says per tag and line whether the occluder covers some of it ("occluded") and how
// much ("occluded_share"), and describes the occluder under "occlusion". Rails truth lists
// every track ("tracks", left to right, each with its two rails), the adjacent "pairs" with
// their distances, the "ego_track" (null when no track's rails straddle the camera), the
// "decoys" and the "curve" (null: straight); "rails" and "track_distance" are those of
// the pair "rails_pair" (rails_scene.hpp).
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
