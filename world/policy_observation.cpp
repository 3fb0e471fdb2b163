#include "world/policy_observation.h"

#include <opencv2/core.hpp>

#include "world/expert.h"

namespace i2a::world {
namespace {

template <typename T, typename U>
void to_planes(const std::vector<T>& hwc, int size, std::span<U> chw) {
  const size_t n = static_cast<size_t>(size) * static_cast<size_t>(size);
  for (size_t i = 0; i < n; ++i) {
    for (size_t c = 0; c < 3; ++c) chw[c * n + i] = static_cast<U>(hwc[3 * i + c]);
  }
}

}  // namespace

void rgb_planes(const RenderedView& view, std::span<uint8_t> chw) { to_planes(view.rgb, view.size, chw); }
void xyz_planes(const RenderedView& view, std::span<float> chw) { to_planes(view.xyz, view.size, chw); }

void goal_planes(const goal::PointImage& image, int size, std::span<float> rgb_chw, std::span<float> xyz_chw) {
  const size_t plane = static_cast<size_t>(size) * static_cast<size_t>(size);
  for (size_t i = 0; i < plane; ++i) {
    const cv::Vec3b c = image.rgb.at<cv::Vec3b>(static_cast<int>(i));
    const cv::Vec3f p = image.xyz.at<cv::Vec3f>(static_cast<int>(i));
    for (size_t ch = 0; ch < 3; ++ch) {
      rgb_chw[ch * plane + i] = static_cast<float>(c[static_cast<int>(ch)]) / 255.0f;
      xyz_chw[ch * plane + i] = p[static_cast<int>(ch)];
    }
  }
}

void engine_rgb(std::span<const uint8_t> chw, std::span<float> out) {
  for (size_t i = 0; i < chw.size(); ++i) out[i] = static_cast<float>(chw[i]) / 255.0f;
}

std::array<float, 8> gripper_state(const Eigen::Isometry3d& tcp, double commanded_opening) {
  return Keypose::from(tcp, commanded_opening > 0.0 ? 1.0 : 0.0).as_vector();
}

}  // namespace i2a::world
