#include "demo/tick_capture.h"

#include "control/monotonic_pacer.h"
#include "robot/franka_model.h"

namespace i2a::demo {

TickCapture::TickCapture(control::ControlLoop& loop, world::WorldSim* world, double initial_gripper_target, size_t capacity)
    : loop_(loop), world_(world), samples_(capacity), gripper_target_(initial_gripper_target) {}

bool TickCapture::take_snapshot(WorldSnapshot* out) noexcept {
  const WorldSnapshot* s = snapshots_.front();
  if (s == nullptr) return false;
  *out = *s;
  snapshots_.pop();
  return true;
}

targets::JointCommand TickCapture::on_tick(const targets::RobotState& state, int elapsed) noexcept {
  const int64_t begin = control::MonotonicPacer::now_ns();
  if (!started_) {
    started_ = true;
    tick_ = 0;
  } else {
    tick_ += elapsed < 1 ? 1 : elapsed;
  }
  if (period_ns_ > 0 && tick_ > 0) wakeup_.add(begin - (start_ns_ + tick_ * period_ns_));
  uint8_t flags = 0;
  if (!script_.empty()) {
    // Replay: the recorded ticks say what the inference side asked when.
    if (count_ < script_.size()) flags = script_[count_].flags;
  } else {
    const uint64_t beat = heartbeat_.load(std::memory_order_acquire);
    if (beat != seen_heartbeat_) {
      seen_heartbeat_ = beat;
      flags |= TickSample::kHeartbeat;
    }
    if (brake_.exchange(false, std::memory_order_acq_rel)) flags |= TickSample::kBrakeRequest;
    if (!finish_sent_ && finish_.load(std::memory_order_acquire)) flags |= TickSample::kFinishRequest;
  }
  if (flags & TickSample::kHeartbeat) loop_.heartbeat();
  if (flags & TickSample::kBrakeRequest) loop_.request_brake();
  if (flags & TickSample::kFinishRequest) {
    loop_.request_finish();
    finish_sent_ = true;
  }
  const targets::JointCommand command = loop_.on_tick(state, elapsed);

  // The gripper: the loop fires franka::Gripper-like commands; the world's
  // fingers move towards the commanded opening (a grasp closes until the
  // object stops them).
  while (const targets::GripperCommand* g = loop_.gripper_commands().front()) {
    if (g->kind == targets::GripperCommand::Kind::kGrasp) gripper_target_ = 0.0;
    else if (g->kind == targets::GripperCommand::Kind::kMove) gripper_target_ = g->width;
    else if (g->kind == targets::GripperCommand::Kind::kHoming) gripper_target_ = robot::kMaxGripperOpening;
    loop_.gripper_commands().pop();
  }
  world::GraspEvent event = world::GraspEvent::kNone;
  if (world_ != nullptr) event = world_->step(state.q, gripper_target_, motion::kTickSeconds * (elapsed < 1 ? 1 : elapsed));

  const control::TickRecord& r = loop_.log().at(loop_.log().size() - 1);
  bool at_rest = true;
  for (double v : r.dq_c) at_rest = at_rest && v == 0.0;
  TickSample s;
  s.tick = tick_;
  s.elapsed = elapsed;
  s.chunk_id = r.chunk_id;
  s.mode = r.mode;
  s.limited = r.limited;
  s.flags = flags;
  s.grasp_event = static_cast<uint8_t>(event);
  s.held = static_cast<int8_t>(world_ != nullptr ? world_->held() : -1);
  s.gripper_target = static_cast<float>(gripper_target_);
  s.opening = static_cast<float>(world_ != nullptr ? world_->opening() : 0.0);
  s.q = state.q;
  s.q_c = command.q;
  if (count_ < samples_.size()) {
    samples_[count_++] = s;
  } else {
    ++dropped_;
  }

  const uint64_t requests = snapshot_requests_.load(std::memory_order_acquire);
  if (requests != served_requests_) {
    if (WorldSnapshot* slot = snapshots_.begin_write()) {
      slot->tick = tick_;
      slot->q = state.q;
      slot->held = world_ != nullptr ? world_->held() : -1;
      slot->opening = world_ != nullptr ? world_->opening() : 0.0;
      slot->gripper_moving = world_ != nullptr && world_->gripper_moving();
      slot->gripper_target = gripper_target_;
      if (world_ != nullptr) {
        for (int o = 0; o < world_->scene().object_count; ++o) slot->poses[static_cast<size_t>(o)] = world_->scene().objects[static_cast<size_t>(o)].pose;
        slot->failure_kind = static_cast<uint8_t>(world_->first_failure().kind);
      }
      slot->chunk_id = r.chunk_id;
      slot->mode = r.mode;
      slot->at_rest = at_rest;
      snapshots_.publish();
      served_requests_ = requests;
    }
  }
  work_.add(control::MonotonicPacer::now_ns() - begin);
  return command;
}

}  // namespace i2a::demo
