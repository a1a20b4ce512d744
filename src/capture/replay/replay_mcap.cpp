// Replay of MCAP recordings: divcam's, and other tools' with Foxglove image frames.
#include <spdlog/spdlog.h>

#include "replay/replay_source.hpp"
#include "divcam/record/recording.hpp"

namespace divcam::capture {
namespace {

class McapReplay final : public ReplaySource {
 public:
  McapReplay(const std::string& path, const SourceOptions& options)
      : ReplaySource(path, options),
        reader_(path, [this, path](const record::ReadProblem& problem) {
          spdlog::warn("{}: {}", path, problem.message);
          if (problem.kind != record::ReadProblem::Kind::truncated) count_corrupt();
        }) {
    set_fps(nominal_fps());
    set_metadata(recorded_metadata());
    prime();  // in the body of a final class, so the virtual calls reach this one
  }

 protected:
  bool next_frame(image::Frame& out) override { return reader_.next_frame(out); }
  void rewind() override { reader_.rewind(); }

 private:
  // Frames per second over the recording, from the summary's statistics (0: unknown).
  double nominal_fps() const {
    const auto& summary = reader_.mcap().summary();
    if (!summary || !summary->statistics) return 0.0;
    const auto& statistics = *summary->statistics;
    std::uint64_t frames = 0;
    for (const auto& [id, count] : statistics.channel_message_counts) {
      const auto channel = summary->channels.find(id);
      if (channel != summary->channels.end() && record::frame_schema(channel->second, summary->schemas))
        frames += count;
    }
    const double span = static_cast<double>(statistics.message_end_time - statistics.message_start_time) * 1e-9;
    return frames > 1 && span > 0 ? static_cast<double>(frames - 1) / span : 0.0;
  }

  // What the recorded source knew (its SourceInfo metadata) and the calibration, as
  // "calibration.KEY", from the Metadata records the summary indexes.
  std::map<std::string, std::string> recorded_metadata() {
    std::map<std::string, std::string> out;
    auto& mcap = reader_.mcap();
    if (!mcap.summary()) return out;
    for (const auto& index : mcap.summary()->metadata_indexes) {
      const bool source = index.name == record::kSourceMetadata;
      if (!source && index.name != record::kCalibrationMetadata) continue;
      const auto metadata = mcap.read_metadata(index);
      if (!metadata) continue;
      for (const auto& [key, value] : metadata->entries) out[source ? key : "calibration." + key] = value;
    }
    return out;
  }

  record::RecordingReader reader_;
};

}  // namespace

std::unique_ptr<FrameSource> open_mcap_replay(const std::string& path, const SourceOptions& options) {
  return std::make_unique<McapReplay>(path, options);
}

}  // namespace divcam::capture
