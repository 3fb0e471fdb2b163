#include "robot/arm_model.h"

namespace i2a::robot {

bool within_limits(const ArmModel& model, const JointVector& q) noexcept {
  for (int j = 0; j < kArmDof; ++j) {
    // Written so that NaN fails.
    if (!(q[j] >= model.lower[j] && q[j] <= model.upper[j])) return false;
  }
  return true;
}

}  // namespace i2a::robot
