// CanRobotTarget, the RobotTarget of a CAN arm, over the socketpair bus with
// the simulated OpenArm: a motion follows the handler's commands, the
// gripper moves idle and during a motion, the controller-like checks and the
// bus faults end the motion with libfranka's error names after the safe
// stop, recover() re-enables; the kinematic model matches a hand-built chain.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <functional>
#include <thread>
#include <vector>

#include "targets/can/can_arm_kinematics.h"
#include "targets/can/can_robot_target.h"
#include "tests/targets/can/sim_bus.h"

namespace i2a::can {
namespace {

using targets::TargetError;
using testing::openarm_config;
using testing::SimBus;

// Follows q0 + amp * sin(2 pi t) per joint for `ticks`, then finishes;
// optionally breaks the command at tick `bad_tick`.
class SineHandler final : public targets::TickHandler {
 public:
  SineHandler(int ticks, double amp) : ticks_(ticks), amp_(amp) {}
  std::function<void(int, robot::JointVector*)> corrupt;
  targets::JointCommand on_tick(const targets::RobotState& state, int elapsed) noexcept override {
    if (tick_ == 0) q0_ = state.q;
    last_state_ = state;
    elapsed_sum_ += elapsed;
    targets::JointCommand c;
    const double t = tick_ * 1e-3;
    for (int j = 0; j < robot::kArmDof; ++j) c.q[j] = q0_[j] + amp_ * (1 - std::cos(2 * M_PI * t));
    if (corrupt) corrupt(tick_, &c.q);
    c.motion_finished = ++tick_ >= ticks_;
    if (tick_ > 300) {
      for (int j = 0; j < robot::kArmDof; ++j) worst_ = std::max(worst_, std::fabs(state.q[j] - state.q_d[j]));
    }
    return c;
  }
  int ticks() const { return tick_; }
  double worst() const { return worst_; }
  const targets::RobotState& last_state() const { return last_state_; }

 private:
  int ticks_;
  double amp_;
  int tick_ = 0;
  int64_t elapsed_sum_ = 0;
  robot::JointVector q0_{};
  double worst_ = 0.0;
  targets::RobotState last_state_;
};

std::unique_ptr<CanRobotTarget> make_target(const ArmConfig& c, SimBus* bus) {
  CanTargetConfig tc;
  tc.arm = c;
  tc.transport = bus->host();
  auto t = CanRobotTarget::create(tc);
  EXPECT_TRUE(t.is_ok()) << t.status().message();
  return t.is_ok() ? std::move(t.value()) : nullptr;
}

void expect_stopped_motors(const SimulatedMotors& sim) {
  for (size_t i = 0; i < sim.motor_count(); ++i) {
    EXPECT_EQ(sim.motor(i).last_kinds[0], ReceivedKind::kDisable) << "motor " << i;
    EXPECT_EQ(sim.motor(i).last_kinds[1], ReceivedKind::kMit) << "motor " << i;
    EXPECT_EQ(sim.motor(i).last_mit.kp, 0.0) << "motor " << i;
  }
}

TEST(CanRobotTarget, MotionFollowsTheHandler) {
  const ArmConfig c = openarm_config();
  SimBus bus(c);
  auto target = make_target(c, &bus);
  ASSERT_TRUE(target);
  targets::RobotState s;
  ASSERT_EQ(target->read_once(&s), TargetError::kNone);
  SineHandler h(2000, 0.05);
  ASSERT_EQ(target->run(h), TargetError::kNone) << target->last_fault().message.data();
  EXPECT_EQ(h.ticks(), 2000);
  EXPECT_LT(h.worst(), 0.02);  // measured q lags the command by about a tick
  EXPECT_NEAR(h.last_state().time, 1.999, 1e-9);
  EXPECT_EQ(h.last_state().control_command_success_rate, 1.0);
  // O_T_EE is the flange pose of the measured q.
  const robot::LinkFrames f = can_forward_kinematics(c, h.last_state().q);
  EXPECT_NEAR(h.last_state().O_T_EE[12], f.flange.translation().x(), 1e-12);
  EXPECT_NEAR(h.last_state().O_T_EE[14], f.flange.translation().z(), 1e-12);
  // A second motion starts from where the first ended.
  SineHandler h2(100, 0.01);
  EXPECT_EQ(target->run(h2), TargetError::kNone);
  target->shut_down();
  expect_stopped_motors(bus.finish());
}

TEST(CanRobotTarget, GripperIdleAndDuringAMotion) {
  const ArmConfig c = openarm_config();
  SimBus bus(c);
  auto target = make_target(c, &bus);
  ASSERT_TRUE(target);
  EXPECT_NEAR(target->gripper_width(), c.gripper.max_width_m, 1e-3);  // the simulated gripper starts open
  targets::GripperCommand move;
  move.kind = targets::GripperCommand::Kind::kMove;
  move.width = 0.03;
  move.speed = 0.2;
  ASSERT_EQ(target->gripper(move), TargetError::kNone);
  EXPECT_NEAR(target->gripper_width(), 0.03, 0.003);
  // During a motion: run() steps the gripper while the gripper thread waits.
  SineHandler h(1500, 0.02);
  TargetError gripper_result = TargetError::kNotConnected;
  std::thread gripper_thread([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    targets::GripperCommand open = move;
    open.width = 0.08;
    gripper_result = target->gripper(open);
  });
  EXPECT_EQ(target->run(h), TargetError::kNone) << target->last_fault().message.data();
  gripper_thread.join();
  EXPECT_EQ(gripper_result, TargetError::kNone);
  EXPECT_NEAR(target->gripper_width(), 0.08, 0.003);
  targets::GripperCommand bad = move;
  bad.width = 0.5;
  EXPECT_EQ(target->gripper(bad), TargetError::kGripperError);
  bad.width = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(target->gripper(bad), TargetError::kGripperError);
}

struct CommandCase {
  const char* name;
  TargetError expected;
  std::function<void(int, robot::JointVector*)> corrupt;
};

TEST(CanRobotTarget, ControllerChecksStopSafely) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<CommandCase> cases = {
      {"start pose", TargetError::kJointPositionMotionGeneratorStartPoseInvalid,
       [](int t, robot::JointVector* q) { if (t == 0) (*q)[2] += 0.01; }},
      {"nan", TargetError::kNonFiniteCommand, [nan](int t, robot::JointVector* q) { if (t == 50) (*q)[4] = nan; }},
      {"limit", TargetError::kJointMotionGeneratorPositionLimitsViolation,
       [](int t, robot::JointVector* q) { if (t >= 50) (*q)[3] = 2.45; }},
      {"velocity", TargetError::kJointMotionGeneratorVelocityLimitsViolation,
       [](int t, robot::JointVector* q) { if (t == 50) (*q)[0] += 0.05; }},  // 50 rad/s
  };
  for (const CommandCase& cc : cases) {
    const ArmConfig c = openarm_config();
    SimBus bus(c);
    auto target = make_target(c, &bus);
    ASSERT_TRUE(target);
    SineHandler h(1000, 0.02);
    h.corrupt = cc.corrupt;
    EXPECT_EQ(target->run(h), cc.expected) << cc.name << ": " << target->last_fault().message.data();
    targets::RobotState s;
    EXPECT_EQ(target->read_once(&s), cc.expected) << cc.name;
    SineHandler again(10, 0.0);
    EXPECT_EQ(target->run(again), TargetError::kControlError) << cc.name << ": in the error state until recover()";
    expect_stopped_motors(bus.finish());
  }
}

TEST(CanRobotTarget, BusFaultsMapToLibfrankaErrorsAndRecover) {
  struct Case {
    SimFaultKind fault;
    TargetError expected;
  };
  for (const Case& k : {Case{SimFaultKind::kSilent, TargetError::kCommunicationConstraintsViolation},
                        Case{SimFaultKind::kErrorState, TargetError::kControlError},
                        Case{SimFaultKind::kBusOff, TargetError::kNetworkError},
                        Case{SimFaultKind::kJump, TargetError::kControlError}}) {
    ArmConfig c = openarm_config();
    if (k.fault == SimFaultKind::kSilent) c.bus.reply_timeout_ns = 50000000;  // the others keep the generous default
    SimFault f;
    f.kind = k.fault;
    f.motor = 5;
    f.after_commands = 200;
    SimBus bus(c, f);
    auto target = make_target(c, &bus);
    ASSERT_TRUE(target);
    SineHandler h(1000, 0.02);
    EXPECT_EQ(target->run(h), k.expected) << sim_fault_kind_name(k.fault) << ": " << target->last_fault().message.data();
    EXPECT_LT(h.ticks(), 1000);
    EXPECT_NE(target->last_fault().kind, BusFaultKind::kNone);
    if (k.fault == SimFaultKind::kBusOff || k.fault == SimFaultKind::kErrorState) {
      // Recovery clears the motors' errors and re-enables them: the one-shot
      // bus-off is over, the latched over-current is cleared, a new motion runs.
      ASSERT_EQ(target->recover(), TargetError::kNone) << target->last_fault().message.data();
      SineHandler h2(100, 0.01);
      EXPECT_EQ(target->run(h2), TargetError::kNone) << target->last_fault().message.data();
      target->shut_down();
      const SimulatedMotors& sim = bus.finish();
      for (size_t i = 0; i < sim.motor_count(); ++i) EXPECT_EQ(sim.motor(i).clear_errors, 1u) << "motor " << i;
    }
  }
}

TEST(CanRobotTarget, RefusesAnArmWithoutSevenJoints) {
  auto cfg = parse_arm_config(
      "format = i2a-can-arm 1\n[joint 1]\nmodel = DM4310\nsend_id = 1\nrecv_id = 0x11\nmin_rad = -1\nmax_rad = 1\n", "one.conf");
  ASSERT_TRUE(cfg.is_ok());
  SimBus bus(cfg.value());
  CanTargetConfig tc;
  tc.arm = cfg.value();
  tc.transport = bus.host();
  auto t = CanRobotTarget::create(tc);
  ASSERT_FALSE(t.is_ok());
  EXPECT_NE(t.status().message().find("drives 7 joints, the config has 1"), std::string::npos) << t.status().message();
}

TEST(CanArmKinematics, MatchesAHandBuiltChain) {
  const ArmConfig c = openarm_config();
  robot::JointVector q{0.3, -0.4, 0.5, 1.1, -0.2, 0.3, 0.7};
  const robot::LinkFrames f = can_forward_kinematics(c, q);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 7; ++i) {
    const JointConfig& j = c.joints[i];
    Eigen::Isometry3d o = Eigen::Isometry3d::Identity();
    o.translate(Eigen::Vector3d(j.origin_xyz[0], j.origin_xyz[1], j.origin_xyz[2]));
    o.rotate(Eigen::AngleAxisd(j.origin_rpy[2], Eigen::Vector3d::UnitZ()));
    o.rotate(Eigen::AngleAxisd(j.origin_rpy[1], Eigen::Vector3d::UnitY()));
    o.rotate(Eigen::AngleAxisd(j.origin_rpy[0], Eigen::Vector3d::UnitX()));
    o.rotate(Eigen::AngleAxisd(q[i], Eigen::Vector3d(j.axis[0], j.axis[1], j.axis[2])));
    t = t * o;
    EXPECT_LT((f.link[i + 1].matrix() - t.matrix()).norm(), 1e-12) << "link " << i + 1;
  }
  EXPECT_NEAR((f.tcp.translation() - (t * Eigen::Vector3d(0, 0, 0.1))).norm(), 0.0, 1e-12);
  // At zero every joint frame is the sum of the origins (no rpy except joint 2's).
  std::array<PosedSphere, kMaxPosedSpheres> spheres;
  const size_t n = posed_collision_spheres(c, f, &spheres);
  EXPECT_EQ(n, 8u);
  EXPECT_EQ(spheres[0].link, 1u);
  EXPECT_NEAR((spheres[0].center - f.link[1] * Eigen::Vector3d(0, 0, 0.03)).norm(), 0.0, 1e-12);
  EXPECT_EQ(spheres[0].radius, 0.06);
}

}  // namespace
}  // namespace i2a::can
