// The last guard before a command leaves the loop: libfranka's joint
// position rate limiting (limitRate in rate_limiting.h), written from its
// documented behaviour. From the last commanded position, velocity and
// acceleration, the command's jerk is clamped to the jerk limit, the
// resulting acceleration to the limit and to what still allows braking to
// the velocity bound with that jerk, and the position is integrated back.
// A trajectory planned inside the limits passes unchanged (the loop counts
// any change as a limit intervention). Pure, fixed-size, noexcept.
#pragma once

#include "motion/joint_limits.h"
#include "robot/joint_types.h"

namespace i2a::motion {

struct CommandHistory {
  robot::JointVector q{}, dq{}, ddq{};  // last commanded position, velocity, acceleration
};

// Rate-limited joint position command. The caller refuses non-finite
// commands before (a NaN here yields the last position).
// `dt` is the time since the last command (longer after missed ticks).
robot::JointVector limit_rate(const robot::ArmModel& model, const robot::JointVector& commanded,
                              const CommandHistory& last, double dt = kTickSeconds) noexcept;

// What the controller assumes over `ticks` lost packets (libfranka:
// "FCI assumes a constant acceleration model"): the last command's
// acceleration continues, velocity and position integrate it tick by tick.
CommandHistory extrapolate(const CommandHistory& last, int ticks, double dt = kTickSeconds) noexcept;

// Advances the history by one tick with the command actually sent.
CommandHistory next_history(const robot::JointVector& sent, const CommandHistory& last,
                            double dt = kTickSeconds) noexcept;

}  // namespace i2a::motion
