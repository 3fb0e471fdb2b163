// Depth images: decoding of the three encodings the goal stage accepts into
// metres along the optical axis (CV_64FC1, 0 = no measurement).
//
//   rlbench - 8-bit RGB PNG, depth = ((R*256 + G)*256 + B) / (2^24 - 1)
//             * (far - near) + near with RLBench's near 0.01 m, far 4.50 m.
//             Evaluated as the release's numpy code does: the code is cast
//             to float32 (exact below 2^24), then numpy's type promotion
//             (uint32-sized divisor) carries on in float64; same operation
//             order, so the result matches it bit for bit.
//   mm16    - 16-bit single-channel PNG in millimetres (0 = none).
//   m32     - float32 metres: a .npy of shape (H, W) or (H, W, 1) (float32
//             or float64), or any single-channel 32-bit float image OpenCV
//             reads (TIFF, EXR). 0 = none; NaN/Inf are rejected (encode a
//             missing value as 0).
// Every failure names the file, the encoding and what was expected.
#pragma once

#include <string>
#include <string_view>

#include <opencv2/core.hpp>

#include "common/status.h"

namespace i2a::goal {

enum class DepthEncoding { kRlbench, kMm16, kM32 };

Result<DepthEncoding> parse_depth_encoding(std::string_view text);
const char* depth_encoding_name(DepthEncoding e);

constexpr double kRlbenchNear = 0.01;
constexpr double kRlbenchFar = 4.50;

// Decodes an image already in memory (as cv::imread(IMREAD_UNCHANGED) gives
// it: BGR channel order for colour PNGs). `name` labels errors.
Result<cv::Mat> decode_depth(const cv::Mat& raw, DepthEncoding encoding, const std::string& name);

// Reads and decodes a depth file; rejects an empty image.
Result<cv::Mat> load_depth(const std::string& path, DepthEncoding encoding);

// The inverse of the rlbench decoding (nearest 24-bit code), for tests and
// synthetic fixtures; depth (CV_64FC1) is clamped to [near, far]. Returns
// BGR CV_8UC3.
cv::Mat encode_rlbench_depth(const cv::Mat& depth_m);

}  // namespace i2a::goal
