// Pinhole camera of the RLBench front view, in the release's conventions.
//
// Pixels: u = column, v = row, integer at pixel centres. Back-projection of a
// depth z (metres along the optical axis): x = (u - cx) z / fx,
// y = (v - cy) z / fy. Projection: u = round(x fx / z + cx), v likewise, with
// round-half-to-even (numpy.round), the release's rule. RLBench's focal
// lengths are negative (fx = fy = -(W/2) / tan(fov/2)): its image axes point
// opposite to the camera x and y axes; nothing here assumes a sign.
//
// Extrinsic: camera-to-world 4x4, world = R cam + t.
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include <Eigen/Core>

#include "common/status.h"

namespace i2a::goal {

struct Intrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;

  // The same camera at another resolution. RLBench renders every resolution
  // with cx = W/2 and f proportional to W, so all four scale by new/old.
  Intrinsics scaled(double factor) const { return {fx * factor, fy * factor, cx * factor, cy * factor}; }

  Eigen::Vector3d backproject(double u, double v, double z) const {
    // Same operation order as the release's numpy code, so float64 results
    // match it bit for bit.
    return {(u - cx) * z / fx, (v - cy) * z / fy, z};
  }

  // Pixel of a camera-frame point; nullopt when z <= 0 or the pixel falls
  // outside a width x height image.
  std::optional<Eigen::Vector2i> project(const Eigen::Vector3d& p, int width, int height) const;
};

// "fx,fy,cx,cy"; each finite, fx and fy non-zero.
Result<Intrinsics> parse_intrinsics(std::string_view text);

// RLBench front camera (40 degree field of view) for a width x width image.
Intrinsics rlbench_front_intrinsics(int width);

}  // namespace i2a::goal
