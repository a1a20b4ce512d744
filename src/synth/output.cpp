#include "divcam/synth/output.hpp"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "divcam/core/error.hpp"
#include "divcam/image/convert.hpp"
#include "divcam/image/pixel_format.hpp"

namespace divcam::synth {
namespace {

std::string lower_extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

bool has_pattern(const std::string& path) { return path.find('%') != std::string::npos; }

std::string expand(const std::string& pattern, int index) {
  std::vector<char> buffer(pattern.size() + 32);
  std::snprintf(buffer.data(), buffer.size(), pattern.c_str(), index);
  return buffer.data();
}

void write_json(const std::string& path, const nlohmann::json& j) {
  std::ofstream out(path);
  out << j.dump(2) << '\n';
  if (!out) throw Error("cannot write the truth file '" + path + "'");
}

int video_fourcc(const std::string& ext) {
  if (ext == ".avi") return cv::VideoWriter::fourcc('M', 'J', 'P', 'G');
  if (ext == ".mp4") return cv::VideoWriter::fourcc('m', 'p', '4', 'v');
  return cv::VideoWriter::fourcc('F', 'F', 'V', '1');  // .mkv: lossless
}

}  // namespace

struct FrameWriter::Video {
  cv::VideoWriter video;
  std::ofstream raw;
};

cv::Mat through_format(const cv::Mat& image, image::PixelFormat format, int jpeg_quality) {
  image::Frame frame;
  image::from_mat(image, format, frame, jpeg_quality);
  cv::Mat back;
  if (image.channels() == 1) {
    image::to_grey(frame.view(), back);
  } else {
    image::to_bgr(frame.view(), back);
  }
  return back;
}

std::string truth_path(const std::string& output, std::optional<int> index) {
  const std::string path = index ? expand(output, *index) : output;
  return std::filesystem::path(path).replace_extension(".json").string();
}

FrameWriter::FrameWriter(std::string path, int frames, int width, int height, bool colour, double fps,
                         std::optional<image::PixelFormat> format)
    : path_(std::move(path)), frames_(frames), format_(format), video_(std::make_unique<Video>()) {
  if (frames < 1) throw Error("frames " + std::to_string(frames) + ": must be at least 1");
  const std::string ext = lower_extension(path_);
  if (ext == ".avi" || ext == ".mp4" || ext == ".mkv") {
    kind_ = Kind::video;
    if (!video_->video.open(path_, video_fourcc(ext), fps, cv::Size(width, height), colour))
      throw Error("cannot open the video '" + path_ + "' for writing (OpenCV has no writer for it)");
  } else if (ext == ".raw") {
    kind_ = Kind::raw;
    if (!format_) throw Error("raw output '" + path_ + "' needs a pixel format (" + image::format_names() + ")");
    video_->raw.open(path_, std::ios::binary);
    if (!video_->raw) throw Error("cannot open '" + path_ + "' for writing");
  } else if (cv::haveImageWriter(has_pattern(path_) ? expand(path_, 0) : path_)) {
    kind_ = Kind::image;
    if (frames > 1 && !has_pattern(path_))
      throw Error("writing " + std::to_string(frames) + " images needs a pattern with a frame number, e.g. " +
                  std::filesystem::path(path_).stem().string() + "_%04d" + ext);
  } else {
    throw Error("output '" + path_ +
                "': unknown kind; use an image (.png, .jpg, ...), a video (.avi, .mp4, .mkv) or raw frames (.raw)");
  }
}

FrameWriter::~FrameWriter() {
  try {
    close();
  } catch (const std::exception&) {
    // The destructor must not throw; close() explicitly to see the error.
  }
}

void FrameWriter::write(const SynthFrame& frame) {
  if (closed_) throw Error("frame writer for '" + path_ + "' is closed");
  if (written_ >= frames_) throw Error("frame writer for '" + path_ + "' got more frames than announced");
  if (frame.image.depth() != CV_8U) {
    const std::string ext = lower_extension(path_);
    if (kind_ != Kind::image || format_ || (ext != ".png" && ext != ".tif" && ext != ".tiff"))
      throw Error("output '" + path_ +
                  "': frames of more than 8 bits need a .png or .tiff image without a pixel format");
  }
  nlohmann::json truth = frame.truth;
  if (format_) truth["pixel_format"] = image::name(*format_);
  const int jpeg_quality = frame.truth.value("/effects/jpeg_quality"_json_pointer, 0);
  switch (kind_) {
    case Kind::image: {
      const std::string file = has_pattern(path_) ? expand(path_, written_) : path_;
      const cv::Mat image = format_ ? through_format(frame.image, *format_, jpeg_quality > 0 ? jpeg_quality : 90)
                                    : frame.image;
      if (!cv::imwrite(file, image)) throw Error("cannot write the image '" + file + "'");
      const std::string json = truth_path(path_, has_pattern(path_) ? std::optional<int>(written_) : std::nullopt);
      write_json(json, truth);
      files_.push_back(file);
      files_.push_back(json);
      break;
    }
    case Kind::video: {
      video_->video.write(format_ ? through_format(frame.image, *format_) : frame.image);
      truths_.push_back(std::move(truth));
      break;
    }
    case Kind::raw: {
      image::Frame raw;
      image::from_mat(frame.image, *format_, raw, jpeg_quality > 0 ? jpeg_quality : 90);
      const auto bytes = raw.bytes();
      video_->raw.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
      if (!video_->raw) throw Error("cannot write to '" + path_ + "'");
      truth["raw_offset"] = static_cast<std::uint64_t>(video_->raw.tellp()) - bytes.size();
      truth["raw_bytes"] = bytes.size();
      truths_.push_back(std::move(truth));
      break;
    }
  }
  ++written_;
}

void FrameWriter::close() {
  if (closed_) return;
  closed_ = true;
  if (kind_ == Kind::image) return;
  if (kind_ == Kind::video) video_->video.release();
  if (kind_ == Kind::raw) video_->raw.close();
  files_.push_back(path_);
  const std::string json = truth_path(path_);
  write_json(json, {{"output", path_}, {"frames", truths_}});
  files_.push_back(json);
}

}  // namespace divcam::synth
