#include "goal/mask_image.h"

#include <cstdint>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace i2a::goal {
namespace {

Status fail(const std::string& what, const std::string& name, const std::string& msg) {
  return Status::error(what + " '" + name + "': " + msg);
}

}  // namespace

Result<MaskImage> mask_from_image(const cv::Mat& raw, int width, int height, const std::string& name, const std::string& what) {
  if (raw.empty()) return fail(what, name, "empty image");
  const int depth = raw.depth();
  if (depth != CV_8U && depth != CV_16U) return fail(what, name, "expected an 8- or 16-bit image");
  const double half = depth == CV_8U ? 128.0 : 32768.0;
  cv::Mat binary(raw.rows, raw.cols, CV_8UC1);
  std::vector<cv::Mat> ch;
  cv::split(raw, ch);
  cv::Mat source;
  switch (raw.channels()) {
    case 1: source = ch[0]; break;
    case 2: source = ch[1]; break;  // gray + alpha
    case 4: source = ch[3]; break;  // alpha
    case 3: {
      if (cv::countNonZero(ch[0] != ch[1]) != 0 || cv::countNonZero(ch[0] != ch[2]) != 0) {
        return fail(what, name, "3-channel image with differing channels; expected an alpha channel or a gray 0/255 mask");
      }
      source = ch[0];
      break;
    }
    default: return fail(what, name, "unsupported channel count " + std::to_string(raw.channels()));
  }
  // Values strictly above 128 (of 255) are object, as in the release.
  cv::Mat src_f;
  source.convertTo(src_f, CV_32F);
  binary = src_f > half;  // 255 / 0
  MaskImage out;
  out.source_width = raw.cols;
  out.source_height = raw.rows;
  if (raw.cols != width || raw.rows != height) {
    // Same aspect ratio required: a mask of another framing cannot be aligned.
    if (static_cast<int64_t>(raw.cols) * height != static_cast<int64_t>(raw.rows) * width) {
      return fail(what, name, "size " + std::to_string(raw.cols) + "x" + std::to_string(raw.rows) + " does not match the image's " +
                                  std::to_string(width) + "x" + std::to_string(height) + " (nor its aspect ratio)");
    }
    cv::Mat resized;
    cv::resize(binary, resized, cv::Size(width, height), 0, 0, cv::INTER_NEAREST_EXACT);
    binary = resized;
    out.resampled = true;
  }
  out.mask = binary / 255;
  out.count = static_cast<size_t>(cv::countNonZero(out.mask));
  if (out.count == 0) return fail(what, name, "mask is empty (no pixel above half range)");
  return out;
}

Result<MaskImage> load_mask(const std::string& path, int width, int height, const std::string& what) {
  cv::Mat raw = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (raw.empty()) return fail(what, path, "cannot read the file as an image");
  return mask_from_image(raw, width, height, path, what);
}

}  // namespace i2a::goal
