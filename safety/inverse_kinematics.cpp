#include "safety/inverse_kinematics.h"

#include <algorithm>
#include <cmath>

#include "robot/arm_kinematics.h"
#include "robot/franka_kinematics.h"
#include "robot/franka_model.h"

namespace i2a::safety {
namespace {

using robot::JointVector;
using robot::kArmDof;
using Vector7 = Eigen::Matrix<double, 7, 1>;

Eigen::Matrix<double, 6, 1> pose_error(const Eigen::Isometry3d& target, const Eigen::Isometry3d& current) {
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = target.translation() - current.translation();
  const Eigen::AngleAxisd d(target.linear() * current.linear().transpose());
  e.tail<3>() = d.axis() * d.angle();
  return e;
}

struct Iteration {
  JointVector q;
  bool converged = false;
  int limit_joint = -1;
  double position_error = 0, orientation_error = 0;
};

Iteration iterate(const robot::ArmModel& arm, const Eigen::Isometry3d& target, JointVector q,
                  const JointVector& seed, const IkOptions& o) {
  Iteration it;
  for (int iter = 0; iter <= o.max_iterations; ++iter) {
    const robot::LinkFrames f = robot::arm_forward_kinematics(arm, q);
    const Eigen::Matrix<double, 6, 1> e = pose_error(target, f.tcp);
    it.position_error = e.head<3>().norm();
    it.orientation_error = e.tail<3>().norm();
    if (it.position_error <= o.position_tolerance && it.orientation_error <= o.orientation_tolerance) {
      it.converged = true;
      break;
    }
    if (iter == o.max_iterations) break;
    const robot::Jacobian j = robot::arm_point_jacobian(arm, f, f.tcp.translation());
    const Eigen::Matrix<double, 6, 6> jjt =
        j * j.transpose() + o.damping * o.damping * Eigen::Matrix<double, 6, 6>::Identity();
    const Eigen::Matrix<double, 7, 6> pinv = j.transpose() * jjt.ldlt().solve(Eigen::Matrix<double, 6, 6>::Identity());
    // The pull towards the seed shapes the first iterations; the last ones
    // polish the pose alone (the damped projector is not an exact null space).
    const double gain = iter < o.max_iterations / 2 ? o.null_space_gain : 0.0;
    Vector7 toward_seed;
    for (int k = 0; k < kArmDof; ++k) toward_seed[k] = gain * (seed[k] - q[k]);
    Vector7 dq = pinv * e + (Eigen::Matrix<double, 7, 7>::Identity() - pinv * j) * toward_seed;
    const double largest = dq.cwiseAbs().maxCoeff();
    if (largest > o.max_step_rad) dq *= o.max_step_rad / largest;
    for (int k = 0; k < kArmDof; ++k) q[k] = std::clamp(q[k] + dq[k], arm.lower[k], arm.upper[k]);
  }
  it.q = q;
  if (!it.converged) {
    // A joint pinned at its limit: the pose would need it beyond.
    for (int k = 0; k < kArmDof; ++k) {
      if (q[k] <= arm.lower[k] + 1e-9 || q[k] >= arm.upper[k] - 1e-9) {
        it.limit_joint = k;
        break;
      }
    }
  }
  return it;
}

}  // namespace

IkResult solve_ik(robot::RobotModel model, const Eigen::Isometry3d& target, const JointVector& seed,
                  const IkOptions& options) {
  return solve_ik(robot::franka_arm(model), target, seed, options);
}

IkResult solve_ik(const robot::ArmModel& arm, const Eigen::Isometry3d& target, const JointVector& seed,
                  const IkOptions& options) {
  IkResult result;
  JointVector q = seed;
  for (int k = 0; k < kArmDof; ++k) q[k] = std::clamp(q[k], arm.lower[k], arm.upper[k]);
  const Eigen::Isometry3d start = robot::arm_forward_kinematics(arm, q).tcp;
  const double distance = (target.translation() - start.translation()).norm();
  const Eigen::Quaterniond qa(start.linear()), qb(target.linear());
  const double angle = qa.angularDistance(qb);
  const int substeps = std::max(1, static_cast<int>(std::ceil(std::max(distance / options.max_substep_m,
                                                                       angle / options.max_substep_rad))));
  Iteration it;
  for (int step = 1; step <= substeps; ++step) {
    const double u = static_cast<double>(step) / substeps;
    Eigen::Isometry3d sub = Eigen::Isometry3d::Identity();
    sub.translation() = start.translation() + u * (target.translation() - start.translation());
    sub.linear() = qa.slerp(u, qb).toRotationMatrix();
    // The null-space pull goes to the previous sub-solution: the branch stays.
    it = iterate(arm, sub, q, q, options);
    q = it.q;
    if (!it.converged && step == substeps) break;
  }
  result.q = it.q;
  result.position_error = it.position_error;
  result.orientation_error = it.orientation_error;
  if (it.converged) {
    result.outcome = IkOutcome::kSolved;
  } else if (it.limit_joint >= 0) {
    result.outcome = IkOutcome::kJointLimit;
    result.limit_joint = it.limit_joint;
  } else {
    result.outcome = IkOutcome::kUnreachable;
  }
  return result;
}

}  // namespace i2a::safety
