#include "robot/franka_model.h"

#include <cmath>

namespace i2a::robot {
namespace {

// Panda: libfranka 0.9 / Franka docs "Limits for Panda".
constexpr JointLimits kPandaLimits = {
    {-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973},
    {2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973},
    {2.1750, 2.1750, 2.1750, 2.1750, 2.6100, 2.6100, 2.6100},
};

// FR3: Franka docs "Limits for Franka Research 3" (joint space, q_min/q_max
// and the largest of the position-dependent velocity limits).
constexpr JointLimits kFr3Limits = {
    {-2.7437, -1.7837, -2.9007, -3.0421, -2.8065, 0.5445, -3.0159},
    {2.7437, 1.7837, 2.9007, -0.1518, 2.8065, 4.5169, 3.0159},
    {2.62, 2.62, 2.62, 2.62, 5.26, 4.18, 5.26},
};

}  // namespace

const JointLimits& joint_limits(RobotModel model) {
  return model == RobotModel::kFr3 ? kFr3Limits : kPandaLimits;
}

const char* robot_model_name(RobotModel model) {
  return model == RobotModel::kFr3 ? "fr3" : "panda";
}

bool within_limits(RobotModel model, const JointVector& q) {
  const JointLimits& limits = joint_limits(model);
  for (int j = 0; j < kArmDof; ++j) {
    // Written so that NaN fails.
    if (!(q[j] >= limits.lower[j] && q[j] <= limits.upper[j])) return false;
  }
  return true;
}

}  // namespace i2a::robot
