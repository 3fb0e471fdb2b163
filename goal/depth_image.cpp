#include "goal/depth_image.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <opencv2/imgcodecs.hpp>

#include "common/npy.h"

namespace i2a::goal {
namespace {

Status fail(const std::string& name, DepthEncoding e, const std::string& what) {
  return Status::error("depth '" + name + "' (encoding " + depth_encoding_name(e) + "): " + what);
}

std::string describe(const cv::Mat& m) {
  static const char* kDepth[] = {"8U", "8S", "16U", "16S", "32S", "32F", "64F", "16F"};
  return std::to_string(m.cols) + "x" + std::to_string(m.rows) + " " + kDepth[m.depth()] + "C" + std::to_string(m.channels());
}

Status check_finite(const cv::Mat& depth, const std::string& name, DepthEncoding e) {
  for (int v = 0; v < depth.rows; ++v) {
    const double* row = depth.ptr<double>(v);
    for (int u = 0; u < depth.cols; ++u) {
      if (!std::isfinite(row[u])) {
        return fail(name, e, "non-finite value at pixel (u=" + std::to_string(u) + ", v=" + std::to_string(v) + "); encode missing depth as 0");
      }
      if (row[u] < 0.0) {
        return fail(name, e, "negative depth " + std::to_string(row[u]) + " at pixel (u=" + std::to_string(u) + ", v=" + std::to_string(v) + ")");
      }
    }
  }
  return Status::ok();
}

}  // namespace

Result<DepthEncoding> parse_depth_encoding(std::string_view text) {
  if (text == "rlbench") return DepthEncoding::kRlbench;
  if (text == "mm16") return DepthEncoding::kMm16;
  if (text == "m32") return DepthEncoding::kM32;
  return Status::error("depth encoding '" + std::string(text) + "': expected rlbench, mm16 or m32");
}

const char* depth_encoding_name(DepthEncoding e) {
  switch (e) {
    case DepthEncoding::kRlbench: return "rlbench";
    case DepthEncoding::kMm16: return "mm16";
    case DepthEncoding::kM32: return "m32";
  }
  return "?";
}

Result<cv::Mat> decode_depth(const cv::Mat& raw, DepthEncoding encoding, const std::string& name) {
  if (raw.empty()) return fail(name, encoding, "empty image");
  cv::Mat out(raw.rows, raw.cols, CV_64FC1);
  switch (encoding) {
    case DepthEncoding::kRlbench: {
      if (raw.type() != CV_8UC3) return fail(name, encoding, "expected an 8-bit 3-channel RGB image, got " + describe(raw));
      // numpy's order: float32(code) / (2^24-1) (promoted to float64)
      // * (far-near) + near.
      const double scale = 16777215.0;
      const double range = kRlbenchFar - kRlbenchNear;
      for (int v = 0; v < raw.rows; ++v) {
        const cv::Vec3b* in = raw.ptr<cv::Vec3b>(v);
        double* o = out.ptr<double>(v);
        for (int u = 0; u < raw.cols; ++u) {
          const uint32_t b = in[u][0], g = in[u][1], r = in[u][2];  // OpenCV stores BGR
          const uint32_t code = (r * 256u + g) * 256u + b;
          const double normalised = static_cast<double>(static_cast<float>(code)) / scale;
          const double scaled = normalised * range;
          o[u] = scaled + kRlbenchNear;
        }
      }
      return out;
    }
    case DepthEncoding::kMm16: {
      if (raw.type() != CV_16UC1) return fail(name, encoding, "expected a 16-bit single-channel image in millimetres, got " + describe(raw));
      for (int v = 0; v < raw.rows; ++v) {
        const uint16_t* in = raw.ptr<uint16_t>(v);
        double* o = out.ptr<double>(v);
        for (int u = 0; u < raw.cols; ++u) o[u] = static_cast<double>(in[u]) / 1000.0;
      }
      return out;
    }
    case DepthEncoding::kM32: {
      if (raw.type() == CV_32FC1) {
        raw.convertTo(out, CV_64F);
      } else if (raw.type() == CV_64FC1) {
        raw.copyTo(out);
      } else {
        return fail(name, encoding, "expected a single-channel float image in metres, got " + describe(raw));
      }
      I2A_RETURN_IF_ERROR(check_finite(out, name, encoding));
      return out;
    }
  }
  return fail(name, encoding, "unknown encoding");
}

Result<cv::Mat> load_depth(const std::string& path, DepthEncoding encoding) {
  if (encoding == DepthEncoding::kM32 && path.size() >= 4 && path.compare(path.size() - 4, 4, ".npy") == 0) {
    Result<NpyArray> arr = read_npy(path);
    if (!arr.is_ok()) return fail(path, encoding, arr.status().message());
    const NpyArray& a = arr.value();
    const bool shape_ok = (a.shape.size() == 2 || (a.shape.size() == 3 && a.shape[2] == 1)) && a.shape[0] > 0 && a.shape[1] > 0 &&
                          a.shape[0] <= 65535 && a.shape[1] <= 65535;
    if (!shape_ok) return fail(path, encoding, "expected shape (H, W) or (H, W, 1), got " + a.shape_string());
    if (a.dtype != NpyDtype::kF32 && a.dtype != NpyDtype::kF64) return fail(path, encoding, std::string("expected float32 or float64, got ") + npy_dtype_descr(a.dtype));
    const int h = static_cast<int>(a.shape[0]), w = static_cast<int>(a.shape[1]);
    cv::Mat raw;
    if (a.dtype == NpyDtype::kF32) {
      raw.create(h, w, CV_32FC1);
      std::memcpy(raw.data, a.data.data(), a.data.size());
    } else {
      raw.create(h, w, CV_64FC1);
      std::memcpy(raw.data, a.data.data(), a.data.size());
    }
    return decode_depth(raw, encoding, path);
  }
  cv::Mat raw = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (raw.empty()) return fail(path, encoding, "cannot read the file as an image");
  return decode_depth(raw, encoding, path);
}

cv::Mat encode_rlbench_depth(const cv::Mat& depth_m) {
  cv::Mat out(depth_m.rows, depth_m.cols, CV_8UC3);
  for (int v = 0; v < depth_m.rows; ++v) {
    const double* in = depth_m.ptr<double>(v);
    cv::Vec3b* o = out.ptr<cv::Vec3b>(v);
    for (int u = 0; u < depth_m.cols; ++u) {
      const double z = std::clamp(in[u], kRlbenchNear, kRlbenchFar);
      const double code_f = std::nearbyint((z - kRlbenchNear) / (kRlbenchFar - kRlbenchNear) * 16777215.0);
      const uint32_t code = static_cast<uint32_t>(std::clamp(code_f, 0.0, 16777215.0));
      o[u] = cv::Vec3b(static_cast<uint8_t>(code & 0xFF), static_cast<uint8_t>((code >> 8) & 0xFF), static_cast<uint8_t>(code >> 16));
    }
  }
  return out;
}

}  // namespace i2a::goal
