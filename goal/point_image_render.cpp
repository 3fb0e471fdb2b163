#include "goal/point_image_render.h"

#include <limits>

namespace i2a::goal {

PointImage render_point_image(const std::vector<Eigen::Vector3d>& cam, const std::vector<Eigen::Vector3d>& values,
                              const std::vector<Rgb8>& colors, const Intrinsics& k, int width, int height, bool depth_test) {
  PointImage img;
  const size_t n = static_cast<size_t>(width) * static_cast<size_t>(height);
  img.winner.assign(n, -1);
  std::vector<double> zbuf(n, std::numeric_limits<double>::infinity());
  for (size_t i = 0; i < cam.size(); ++i) {
    const auto px = k.project(cam[i], width, height);
    if (!px) continue;
    const size_t p = static_cast<size_t>(px->y()) * static_cast<size_t>(width) + static_cast<size_t>(px->x());
    if (depth_test && !(cam[i].z() < zbuf[p])) continue;
    zbuf[p] = cam[i].z();
    img.winner[p] = static_cast<int64_t>(i);
  }
  img.rgb = cv::Mat::zeros(height, width, CV_8UC3);
  img.xyz = cv::Mat::zeros(height, width, CV_32FC3);
  img.depth = cv::Mat::zeros(height, width, CV_32FC1);
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const size_t p = static_cast<size_t>(v) * static_cast<size_t>(width) + static_cast<size_t>(u);
      const int64_t w = img.winner[p];
      if (w < 0) continue;
      ++img.filled;
      const size_t i = static_cast<size_t>(w);
      const Rgb8& c = colors[i];
      img.rgb.at<cv::Vec3b>(v, u) = cv::Vec3b(c[0], c[1], c[2]);
      img.xyz.at<cv::Vec3f>(v, u) = cv::Vec3f(static_cast<float>(values[i].x()), static_cast<float>(values[i].y()), static_cast<float>(values[i].z()));
      img.depth.at<float>(v, u) = static_cast<float>(cam[i].z());
    }
  }
  return img;
}

}  // namespace i2a::goal
