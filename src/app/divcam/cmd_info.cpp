// `divcam info`: what a recording holds (streams, frames, duration, formats, calibration
// and other metadata, damage), from its summary section when it has one. Other inputs
// (videos, images, cameras) are opened as sources and described by their SourceInfo.
#include <cstdio>
#include <fstream>
#include <memory>

#include "command.hpp"
#include "divcam/capture/frame_source.hpp"
#include "divcam/record/mcap_records.hpp"
#include "divcam/record/recording_info.hpp"
#include "output.hpp"

namespace divcam::cli {
namespace {

struct InfoOptions {
  std::string file;
  bool json = false;
};

bool is_mcap(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  char head[record::kMcapMagic.size()] = {};
  file.read(head, sizeof head);
  return file.gcount() == sizeof head &&
         std::equal(std::begin(head), std::end(head), record::kMcapMagic.begin(),
                    [](char a, std::uint8_t b) { return static_cast<std::uint8_t>(a) == b; });
}

std::string_view kind_name(record::ReadProblem::Kind kind) {
  switch (kind) {
    case record::ReadProblem::Kind::corrupt: return "corrupt";
    case record::ReadProblem::Kind::truncated: return "truncated";
    case record::ReadProblem::Kind::unsupported: return "unsupported";
  }
  return "corrupt";
}

nlohmann::json to_json(const record::RecordingInfo& info) {
  nlohmann::json streams = nlohmann::json::array();
  for (const auto& s : info.streams)
    streams.push_back({{"channel", s.channel_id},
                       {"topic", s.topic},
                       {"message_encoding", s.message_encoding},
                       {"schema", s.schema_name},
                       {"schema_encoding", s.schema_encoding},
                       {"messages", s.messages}});
  nlohmann::json metadata = nlohmann::json::object();
  for (const auto& m : info.metadata) metadata[m.name] = m.entries;
  nlohmann::json problems = nlohmann::json::array();
  for (const auto& p : info.problems)
    problems.push_back({{"offset", p.offset}, {"kind", kind_name(p.kind)}, {"message", p.message}});
  return {{"file", info.path},
          {"bytes", info.file_bytes},
          {"library", info.library},
          {"indexed", info.from_summary},
          {"frames", info.frames},
          {"messages", info.messages},
          {"start_ns", info.start_ns},
          {"end_ns", info.end_ns},
          {"duration_s", info.duration_seconds()},
          {"formats", info.formats},
          {"streams", streams},
          {"metadata", metadata},
          {"problems", problems}};
}

void print_text(const record::RecordingInfo& info) {
  std::printf("%s: %.1f MB, written by %s, %s\n", info.path.c_str(), static_cast<double>(info.file_bytes) / 1e6,
              info.library.empty() ? "an unnamed writer" : info.library.c_str(),
              info.from_summary ? "read from its summary" : "no summary: the data section was scanned");
  const double duration = info.duration_seconds();
  std::printf("frames: %llu over %.3f s", static_cast<unsigned long long>(info.frames), duration);
  if (info.frames > 1 && duration > 0) std::printf(" (%.2f fps)", static_cast<double>(info.frames - 1) / duration);
  std::printf("\nformats:");
  for (const auto& f : info.formats) std::printf(" %s", f.c_str());
  std::printf("\nstreams:\n");
  for (const auto& s : info.streams)
    std::printf("  %-28s %-18s %-24s %llu messages\n", s.topic.c_str(), s.message_encoding.c_str(),
                s.schema_name.c_str(), static_cast<unsigned long long>(s.messages));
  for (const auto& m : info.metadata) {
    std::printf("metadata %s:\n", m.name.c_str());
    for (const auto& [key, value] : m.entries)
      if (value.find('\n') == std::string::npos) std::printf("  %s = %s\n", key.c_str(), value.c_str());
  }
  for (const auto& p : info.problems) std::printf("problem at byte %llu: %s\n", static_cast<unsigned long long>(p.offset), p.message.c_str());
}

void describe_source(const std::string& uri, bool json) {
  const auto source = capture::open_source(uri);
  const auto info = source->info();
  if (json) {
    print_json_line({{"file", uri},
                     {"backend", info.backend},
                     {"format", image::name(info.format)},
                     {"width", info.width},
                     {"height", info.height},
                     {"fps", info.fps},
                     {"metadata", info.metadata}});
    return;
  }
  std::printf("%s: %s source, %s %dx%d, %.2f fps\n", uri.c_str(), info.backend.c_str(),
              std::string(image::name(info.format)).c_str(), info.width, info.height, info.fps);
  for (const auto& [key, value] : info.metadata) std::printf("  %s = %s\n", key.c_str(), value.c_str());
}

int run_info(const InfoOptions& o) {
  if (!is_mcap(o.file)) {
    describe_source(o.file, o.json);
    return 0;
  }
  const auto info = record::inspect_recording(o.file);
  if (o.json) {
    print_json_line(to_json(info));
  } else {
    print_text(info);
  }
  return 0;
}

const CommandRegistration registration{
    "info", "Describe a recording (streams, frames, duration, formats, calibration) or another source",
    [](CLI::App& app) {
      auto o = std::make_shared<InfoOptions>();
      app.add_option("FILE", o->file, "an MCAP recording (or a video, image or other source URI)")->required();
      app.add_flag("--json", o->json, "one JSON object on stdout");
      return [o] { return run_info(*o); };
    }};

}  // namespace
}  // namespace divcam::cli
