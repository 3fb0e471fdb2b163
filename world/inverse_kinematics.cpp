#include "world/inverse_kinematics.h"

#include <algorithm>
#include <cmath>

#include "robot/franka_kinematics.h"
#include "robot/franka_model.h"

namespace i2a::world {

std::optional<robot::JointVector> solve_ik(robot::RobotModel model, const Eigen::Isometry3d& target, const robot::JointVector& seed,
                                           const robot::JointVector& rest, const IkOptions& options) {
  const robot::JointLimits& lim = robot::joint_limits(model);
  constexpr double kInside = 0.002;
  robot::JointVector q = seed;
  for (int j = 0; j < robot::kArmDof; ++j) q[j] = std::clamp(q[j], lim.lower[j] + kInside, lim.upper[j] - kInside);
  using Vec7 = Eigen::Matrix<double, 7, 1>;
  for (int it = 0; it < options.max_iterations; ++it) {
    const Eigen::Isometry3d tcp = robot::tcp_pose(model, q);
    const Eigen::Vector3d ep = target.translation() - tcp.translation();
    const Eigen::AngleAxisd err(target.linear() * tcp.linear().transpose());
    const Eigen::Vector3d er = err.axis() * err.angle();
    if (ep.norm() <= options.position_tolerance && std::abs(err.angle()) <= options.angle_tolerance) return q;
    Eigen::Matrix<double, 6, 1> e;
    e << ep, er;
    const robot::Jacobian jac = robot::tcp_jacobian(q);
    const Eigen::Matrix<double, 6, 6> jjt = jac * jac.transpose() + options.damping * options.damping * Eigen::Matrix<double, 6, 6>::Identity();
    const Eigen::Matrix<double, 7, 6> pinv = jac.transpose() * jjt.ldlt().solve(Eigen::Matrix<double, 6, 6>::Identity());
    Vec7 dq = pinv * e;
    Vec7 pull;
    // The damped pseudo-inverse leaks the pull into the task space; fading it
    // with the error lets the iteration converge to the tolerance.
    const double fade = std::min(1.0, (ep.norm() + 0.3 * std::abs(err.angle())) / 0.01);
    for (int j = 0; j < robot::kArmDof; ++j) pull[j] = fade * options.rest_gain * (rest[j] - q[j]);
    dq += (Eigen::Matrix<double, 7, 7>::Identity() - pinv * jac) * pull;
    const double largest = dq.cwiseAbs().maxCoeff();
    if (largest > options.max_step) dq *= options.max_step / largest;
    for (int j = 0; j < robot::kArmDof; ++j) q[j] = std::clamp(q[j] + dq[j], lim.lower[j] + kInside, lim.upper[j] - kInside);
  }
  return std::nullopt;
}

}  // namespace i2a::world
