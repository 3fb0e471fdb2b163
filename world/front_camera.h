// The RLBench front camera, the view every scene is rendered from.
//
// Source: the Imagine2Act release's camera as recorded in
// ../shared/fixtures/rlbench-imagine2act/README.md ("Camera"): 40 degree
// field of view, fx = fy = -(W/2) / tan(20 deg), cx = cy = W/2 (negative
// focal lengths: the simulator's image axes), and the camera-to-world
// extrinsic below, row-major, exactly as given there. Embedded here because a
// fresh clone has no ../shared.
#pragma once

#include "goal/camera.h"
#include "goal/rigid_transform.h"

namespace i2a::world {

inline constexpr double kFrontExtrinsic[4][4] = {
    {1.19209290e-07, -4.22617942e-01, -9.06307936e-01, 1.34999919e+00},
    {-1.00000000e+00, -5.96046448e-07, 1.49011612e-07, 3.71546562e-08},
    {-5.66244125e-07, 9.06307936e-01, -4.22617912e-01, 1.57999933e+00},
    {0.0, 0.0, 0.0, 1.0},
};

// Camera-to-world, its rotation re-orthonormalised (the published digits
// are orthonormal to ~1e-7 only).
goal::RigidTransform front_camera_to_world();
inline goal::Intrinsics front_intrinsics(int width) { return goal::rlbench_front_intrinsics(width); }

}  // namespace i2a::world
