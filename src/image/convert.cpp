#include "divcam/image/convert.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "divcam/core/error.hpp"
#include "divcam/image/decode.hpp"

namespace divcam::image {
namespace {

void check_size(const FrameView& frame) {
  if (frame.width <= 0 || frame.height <= 0) throw Error("empty frame");
  if (is_compressed(frame.format)) return;
  if (frame.stride < min_stride(frame.format, frame.width))
    throw Error("frame stride " + std::to_string(frame.stride) + " is below the minimum " +
                std::to_string(min_stride(frame.format, frame.width)) + " for " +
                std::string(name(frame.format)));
  const auto need = frame_bytes(frame.format, frame.width, frame.height, frame.stride);
  if (frame.data.size() < need)
    throw Error("frame holds " + std::to_string(frame.data.size()) + " bytes, " +
                std::string(name(frame.format)) + " " + std::to_string(frame.width) + "x" +
                std::to_string(frame.height) + " needs " + std::to_string(need));
}

// A truncated JPEG or one declaring more pixels than the limit is refused as corrupt
// (decode_image), before OpenCV would decode it into a partly grey picture.
cv::Mat decode_jpeg(const FrameView& frame, int flags) {
  return decode_image(frame.data, flags, "corrupt MJPEG frame");
}

}  // namespace

cv::Mat wrap(const FrameView& frame) {
  check_size(frame);
  auto* data = const_cast<std::uint8_t*>(frame.data.data());
  switch (frame.format) {
    case PixelFormat::GREY:
      return {frame.height, frame.width, CV_8UC1, data, frame.stride};
    case PixelFormat::YUYV:
    case PixelFormat::UYVY:
      return {frame.height, frame.width, CV_8UC2, data, frame.stride};
    case PixelFormat::BGR24:
      return {frame.height, frame.width, CV_8UC3, data, frame.stride};
    case PixelFormat::NV12:
    case PixelFormat::YUV420:
      return {frame.height * 3 / 2, frame.width, CV_8UC1, data, frame.stride};
    case PixelFormat::MJPEG:
      break;
  }
  throw Error("cannot wrap an MJPEG frame as pixels; decode it first");
}

void to_bgr(const FrameView& frame, cv::Mat& bgr) {
  if (frame.format == PixelFormat::MJPEG) {
    check_size(frame);
    bgr = decode_jpeg(frame, cv::IMREAD_COLOR);
    return;
  }
  const cv::Mat src = wrap(frame);
  switch (frame.format) {
    case PixelFormat::GREY: cv::cvtColor(src, bgr, cv::COLOR_GRAY2BGR); break;
    case PixelFormat::YUYV: cv::cvtColor(src, bgr, cv::COLOR_YUV2BGR_YUYV); break;
    case PixelFormat::UYVY: cv::cvtColor(src, bgr, cv::COLOR_YUV2BGR_UYVY); break;
    case PixelFormat::NV12: cv::cvtColor(src, bgr, cv::COLOR_YUV2BGR_NV12); break;
    case PixelFormat::YUV420: cv::cvtColor(src, bgr, cv::COLOR_YUV2BGR_I420); break;
    case PixelFormat::BGR24: src.copyTo(bgr); break;
    case PixelFormat::MJPEG: break;
  }
}

void to_grey(const FrameView& frame, cv::Mat& grey) {
  if (frame.format == PixelFormat::MJPEG) {
    check_size(frame);
    grey = decode_jpeg(frame, cv::IMREAD_GRAYSCALE);
    return;
  }
  const cv::Mat src = wrap(frame);
  switch (frame.format) {
    case PixelFormat::GREY: src.copyTo(grey); break;
    case PixelFormat::YUYV: cv::cvtColor(src, grey, cv::COLOR_YUV2GRAY_YUYV); break;
    case PixelFormat::UYVY: cv::cvtColor(src, grey, cv::COLOR_YUV2GRAY_UYVY); break;
    case PixelFormat::NV12:
    case PixelFormat::YUV420: src.rowRange(0, frame.height).copyTo(grey); break;
    case PixelFormat::BGR24: cv::cvtColor(src, grey, cv::COLOR_BGR2GRAY); break;
    case PixelFormat::MJPEG: break;
  }
}

void from_mat(const cv::Mat& image, PixelFormat format, Frame& out, int jpeg_quality) {
  if (image.empty() || image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3))
    throw Error("from_mat needs an 8-bit grey or BGR image");
  cv::Mat bgr;
  cv::Mat grey;
  if (image.channels() == 1) {
    grey = image;
  } else {
    bgr = image;
  }
  const auto need_bgr = [&]() -> const cv::Mat& {
    if (bgr.empty()) cv::cvtColor(grey, bgr, cv::COLOR_GRAY2BGR);
    return bgr;
  };
  switch (format) {
    case PixelFormat::MJPEG: {
      std::vector<std::uint8_t> jpeg;
      cv::imencode(".jpg", image, jpeg, {cv::IMWRITE_JPEG_QUALITY, jpeg_quality});
      out.assign(format, image.cols, image.rows, 0, jpeg);
      return;
    }
    case PixelFormat::GREY: {
      if (grey.empty()) cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
      out.reset(format, image.cols, image.rows);
      grey.copyTo(wrap(out.view()));
      return;
    }
    case PixelFormat::BGR24: {
      out.reset(format, image.cols, image.rows);
      need_bgr().copyTo(wrap(out.view()));
      return;
    }
    case PixelFormat::YUV420:
    case PixelFormat::NV12: {
      if (image.rows % 2 != 0)
        throw Error(std::string(name(format)) + " needs an even height, got " + std::to_string(image.rows));
      out.reset(format, image.cols, image.rows);
      cv::Mat i420;
      cv::cvtColor(need_bgr(), i420, cv::COLOR_BGR2YUV_I420);
      cv::Mat dst = wrap(out.view());
      if (format == PixelFormat::YUV420) {
        i420.copyTo(dst);
        return;
      }
      // I420 -> NV12: same Y plane, U and V interleaved.
      const int w = image.cols, h = image.rows;
      i420.rowRange(0, h).copyTo(dst.rowRange(0, h));
      const std::uint8_t* u = i420.ptr<std::uint8_t>(h);
      const std::uint8_t* v = u + static_cast<std::size_t>(w / 2) * (h / 2);
      for (int y = 0; y < h / 2; ++y) {
        std::uint8_t* uv = dst.ptr<std::uint8_t>(h + y);
        for (int x = 0; x < w / 2; ++x) {
          uv[2 * x] = u[y * (w / 2) + x];
          uv[2 * x + 1] = v[y * (w / 2) + x];
        }
      }
      return;
    }
    case PixelFormat::YUYV:
    case PixelFormat::UYVY: {
      out.reset(format, image.cols, image.rows);
      // OpenCV has no BGR -> YUYV. BT.601 limited range (what V4L2 YUYV carries and what
      // cv::COLOR_YUV2BGR_YUYV decodes), chroma averaged over each horizontal pair.
      const cv::Mat& colour = need_bgr();
      const bool y_first = format == PixelFormat::YUYV;
      for (int y = 0; y < image.rows; ++y) {
        const cv::Vec3b* s = colour.ptr<cv::Vec3b>(y);
        std::uint8_t* d = out.row(y);
        for (int x = 0; x + 1 < image.cols; x += 2) {
          int luma[2], u = 0, v = 0;
          for (int k = 0; k < 2; ++k) {
            const int b = s[x + k][0], g = s[x + k][1], r = s[x + k][2];
            luma[k] = ((66 * r + 129 * g + 25 * b + 128) >> 8) + 16;
            u += ((-38 * r - 74 * g + 112 * b + 128) >> 8) + 128;
            v += ((112 * r - 94 * g - 18 * b + 128) >> 8) + 128;
          }
          const auto cu = static_cast<std::uint8_t>((u + 1) / 2);
          const auto cv_ = static_cast<std::uint8_t>((v + 1) / 2);
          std::uint8_t* p = d + 2 * x;
          if (y_first) {
            p[0] = static_cast<std::uint8_t>(luma[0]); p[1] = cu; p[2] = static_cast<std::uint8_t>(luma[1]); p[3] = cv_;
          } else {
            p[0] = cu; p[1] = static_cast<std::uint8_t>(luma[0]); p[2] = cv_; p[3] = static_cast<std::uint8_t>(luma[1]);
          }
        }
      }
      return;
    }
  }
}

}  // namespace divcam::image
