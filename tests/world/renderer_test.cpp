// Rendering from the RLBench front camera: determinism, every object pixel
// lies on its object's surface at the depth the camera model gives, the
// depth test keeps the nearer object, masks come from the id image, and the
// camera numbers are the ones of the release's README.
#include <gtest/gtest.h>

#include <cmath>

#include "goal/camera.h"
#include "world/front_camera.h"
#include "world/renderer.h"
#include "world/expert.h"

namespace i2a::world {
namespace {

using V = Eigen::Vector3d;

TEST(FrontCamera, MatchesTheReleaseNumbers) {
  const goal::Intrinsics k = front_intrinsics(256);
  EXPECT_NEAR(k.fx, -351.6771208, 2e-5);  // the README rounds tan(20 deg)'s quotient
  EXPECT_DOUBLE_EQ(k.cx, 128.0);
  const goal::RigidTransform c2w = front_camera_to_world();
  EXPECT_NEAR(c2w.t.x(), 1.34999919, 1e-8);
  EXPECT_NEAR(c2w.t.z(), 1.57999933, 1e-8);
  EXPECT_LT((c2w.R.transpose() * c2w.R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(c2w.R(0, 2), -9.06307936e-01, 1e-6);
}

TEST(Renderer, ObjectPixelsLieOnTheirSurfacesAtTheCameraDepth) {
  Result<Renderer> r = Renderer::create(128);
  ASSERT_TRUE(r.is_ok());
  const goal::Intrinsics k = front_intrinsics(128);
  const goal::RigidTransform c2w = front_camera_to_world();
  for (uint64_t index = 0; index < 6; ++index) {
    Result<Scene> s = generate_scene(3, index);
    ASSERT_TRUE(s.is_ok()) << s.status().message();
    RenderedView v = r.value().make_view();
    r.value().render(s.value(), nullptr, &v);
    RenderedView again = r.value().make_view();
    r.value().render(s.value(), nullptr, &again);
    EXPECT_EQ(v.rgb, again.rgb);
    EXPECT_EQ(v.xyz, again.xyz);
    int object_pixels = 0;
    for (int i = 0; i < 128 * 128; ++i) {
      if (v.id[i] == kNothing) {
        EXPECT_EQ(v.depth[i], 0.0f);
        continue;
      }
      const V p(v.xyz[3 * i], v.xyz[3 * i + 1], v.xyz[3 * i + 2]);
      const V back = c2w.apply(k.backproject(i % 128, i / 128, static_cast<double>(v.depth[i])));
      ASSERT_LT((back - p).norm(), 2e-5) << "pixel " << i;
      if (v.id[i] == kTableId) {
        EXPECT_NEAR(p.z(), s.value().table.height, 1e-5);
      }
      if (v.id[i] >= 0) {
        ++object_pixels;
        const Object& o = s.value().objects[v.id[i]];
        EXPECT_NEAR(signed_distance(o.shape, o.pose.inverse() * p), 0.0, 2e-5) << "pixel " << i << " of object " << int(v.id[i]);
      }
    }
    EXPECT_GT(object_pixels, 20) << "scene " << index;
  }
}

TEST(Renderer, DepthTestKeepsTheNearerObject) {
  // Two boxes on the camera's line of sight to (0, 0, table): the one nearer
  // the camera (larger x) hides the other's middle.
  Scene s;
  s.object_count = 2;
  for (int o = 0; o < 2; ++o) {
    s.objects[o].shape = Shape::box(0.03, 0.03, 0.1);
    s.objects[o].pose = Eigen::Isometry3d::Identity();
    s.objects[o].pose.translation() = V(o == 0 ? 0.0 : 0.25, 0.0, s.table.height);
  }
  Result<Renderer> r = Renderer::create(128);
  RenderedView v = r.value().make_view();
  r.value().render(s, nullptr, &v);
  const goal::RigidTransform w2c = front_camera_to_world().inverse();
  const std::optional<Eigen::Vector2i> px = front_intrinsics(128).project(w2c.apply(V(0.25, 0.0, s.table.height + 0.05)), 128, 128);
  ASSERT_TRUE(px.has_value());
  EXPECT_EQ(v.id[px->y() * 128 + px->x()], 1);
  int seen0 = 0, seen1 = 0;
  for (int8_t id : v.id) seen0 += id == 0, seen1 += id == 1;
  EXPECT_GT(seen1, seen0) << "the nearer box covers more pixels and part of the farther one";
}

TEST(Renderer, RejectsBadSizes) {
  EXPECT_FALSE(Renderer::create(4).is_ok());
  EXPECT_FALSE(Renderer::create(4096).is_ok());
}

}  // namespace
}  // namespace i2a::world
