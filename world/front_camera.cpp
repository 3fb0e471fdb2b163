#include "world/front_camera.h"

namespace i2a::world {

goal::RigidTransform front_camera_to_world() {
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) m(r, c) = kFrontExtrinsic[r][c];
  }
  goal::RigidTransform t = goal::RigidTransform::from_matrix(m);
  t.R = goal::orthonormalize(t.R);
  return t;
}

}  // namespace i2a::world
