#include "control/safety_path_verifier.h"

#include <array>
#include <string>

#include "robot/franka_model.h"

namespace i2a::control {

size_t gripper_events(std::span<const WaypointGripper> gripper, std::span<safety::GripperEvent> out,
                      double max_opening) {
  using Kind = targets::GripperCommand::Kind;
  using Event = safety::GripperEvent;
  size_t n = 0;
  for (const WaypointGripper& g : gripper) {
    if (n == out.size()) break;
    switch (g.command.kind) {
      case Kind::kMove: out[n++] = Event{g.waypoint, Event::Kind::kOpen, g.command.width}; break;
      case Kind::kHoming: out[n++] = Event{g.waypoint, Event::Kind::kOpen, max_opening}; break;
      case Kind::kGrasp: out[n++] = Event{g.waypoint, Event::Kind::kClose, 0.0}; break;
      case Kind::kNone:
      case Kind::kStop: break;
    }
  }
  return n;
}

Status SafetyPathVerifier::verify(const motion::JointPath& path, double start_opening,
                                  std::span<const WaypointGripper> gripper) {
  std::array<safety::GripperEvent, Chunk::kMaxGripperActions> events{};
  if (gripper.size() > events.size()) {
    return Status::error("collision check: " + std::to_string(gripper.size()) + " gripper commands, at most " +
                         std::to_string(events.size()));
  }
  const size_t n = gripper_events(gripper, events, checker_.options().model.max_gripper_opening);
  safety::PathGripper g;
  g.start_opening = start_opening;
  g.events = std::span<const safety::GripperEvent>(events.data(), n);
  last_ = checker_.check_path(path, g);
  ++checked_;
  if (last_.accepted) return Status::ok();
  return Status::error(safety::verdict_summary(last_));
}

}  // namespace i2a::control
