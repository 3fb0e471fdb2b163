// Writes the inputs of the `i2a check` CLI test into a directory: a scene
// (table + a 10 cm box) as .ply and .npy, start states, and chunks that are
// free, hit the box, hold a NaN, or have the wrong shape; and, for the
// `i2a move` CLI test, joint goals (comma-separated) whose straight joint
// path is free of the box or ends in it.
// usage: make_check_inputs DIR
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "common/npy.h"
#include "robot/franka_model.h"
#include "safety/inverse_kinematics.h"
#include "tests/safety/safety_test_util.h"

using namespace i2a;
using namespace i2a::safety;

namespace {

bool write_chunk(const std::string& path, const std::vector<ChunkPose>& poses, bool wxyz, bool batched) {
  std::vector<float> data;
  for (const ChunkPose& p : poses) {
    const Eigen::Vector4d& q = p.quaternion_xyzw;
    const double quat[4] = {wxyz ? q[3] : q[0], wxyz ? q[0] : q[1], wxyz ? q[1] : q[2], wxyz ? q[2] : q[3]};
    for (double v : {p.position.x(), p.position.y(), p.position.z(), quat[0], quat[1], quat[2], quat[3], p.openness}) {
      data.push_back(static_cast<float>(v));
    }
  }
  const int64_t n = static_cast<int64_t>(poses.size());
  const std::vector<int64_t> shape = batched ? std::vector<int64_t>{1, n, 8} : std::vector<int64_t>{n, 8};
  return write_npy(path, NpyDtype::kF32, shape, data.data()).is_ok();
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_check_inputs DIR\n");
    return 2;
  }
  const std::string dir = argv[1];
  std::vector<Eigen::Vector3d> cloud;
  testing::add_table(&cloud);
  testing::add_box(&cloud, Eigen::Vector3d(0.35, 0.0, 0.80), Eigen::Vector3d(0.1, 0.1, 0.1), 0.005);
  {
    std::ofstream ply(dir + "/scene.ply");
    ply << "ply\nformat ascii 1.0\nelement vertex " << cloud.size() << "\nproperty float x\nproperty float y\n"
        << "property float z\nend_header\n";
    for (const Eigen::Vector3d& p : cloud) ply << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
  }
  std::vector<float> xyz;
  for (const Eigen::Vector3d& p : cloud) {
    for (int a = 0; a < 3; ++a) xyz.push_back(static_cast<float>(p[a]));
  }
  bool ok = write_npy(dir + "/scene.npy", NpyDtype::kF32, {static_cast<int64_t>(cloud.size()), 3}, xyz.data()).is_ok();
  {
    std::ofstream q(dir + "/q0.txt");
    q << "# the Panda's ready pose\n";
    for (double v : robot::kReadyPose) q << v << ' ';
    q << '\n';
    std::ofstream n(dir + "/q0_nan.txt");
    n << "0 -0.785 nan -2.356 0 1.571 0.785\n";
    std::ofstream s(dir + "/q0_short.txt");
    s << "0 -0.785 0\n";
  }
  const std::vector<ChunkPose> free =
      testing::line_chunk(testing::down_pose(0.05, 0.0, 1.2), testing::down_pose(0.35, 0.15, 0.95), 8);
  ok = ok && write_chunk(dir + "/free.npy", free, false, true);
  ok = ok && write_chunk(dir + "/free_wxyz.npy", free, true, false);
  std::vector<ChunkPose> box = testing::line_chunk(testing::down_pose(0.3, 0.0, 1.1), testing::down_pose(0.35, 0.0, 1.0), 3);
  box.push_back(testing::down_pose(0.35, 0.0, 0.82));
  ok = ok && write_chunk(dir + "/box.npy", box, false, true);
  std::vector<ChunkPose> nan_chunk = free;
  nan_chunk[4].position.z() = std::nan("");
  ok = ok && write_chunk(dir + "/nan.npy", nan_chunk, false, true);
  const std::vector<float> seven(14, 0.0f);
  ok = ok && write_npy(dir + "/bad_shape.npy", NpyDtype::kF32, {1, 2, 7}, seven.data()).is_ok();
  // Joint goals for i2a move (IK of a TCP pose from the ready pose).
  auto write_goal = [&](const std::string& name, const ChunkPose& pose) {
    Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
    const Eigen::Vector4d& q = pose.quaternion_xyzw;
    target.linear() = Eigen::Quaterniond(q[3], q[0], q[1], q[2]).toRotationMatrix();
    target.translation() = pose.position;
    const IkResult ik = solve_ik(robot::RobotModel::kPanda, rlbench_default_base().inverse() * target, robot::kReadyPose);
    if (ik.outcome != IkOutcome::kSolved) return false;
    std::ofstream out(dir + "/" + name);
    for (int j = 0; j < robot::kArmDof; ++j) out << (j > 0 ? "," : "") << ik.q[j];
    out << '\n';
    return static_cast<bool>(out);
  };
  ok = ok && write_goal("q_into_box.txt", testing::down_pose(0.35, 0.0, 0.86));
  ok = ok && write_goal("q_free.txt", testing::down_pose(0.10, -0.2, 1.15));
  if (!ok) {
    std::fprintf(stderr, "make_check_inputs: cannot write into %s\n", dir.c_str());
    return 1;
  }
  return 0;
}
