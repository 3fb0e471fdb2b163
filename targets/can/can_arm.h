// An arm of MIT-mode CAN motors (joints, then the optional gripper) on one
// bus. One cycle() per control tick: validate the command, send one MIT frame
// per motor, collect every motor's feedback before the reply deadline and
// check each frame. Any bad bus condition (see bus_fault.h) latches a fault
// and runs the safe stop: a zero-velocity command to every motor (kp 0,
// kd stop_kd, torque 0), then the disable frame to every motor. After a fault
// every further cycle() fails until a new CanArm is built.
//
// cycle(), safe_stop() and disable() never allocate, lock or block beyond the
// reply deadline. The transport should deliver every data frame and every
// error class (ReceiveFilters::everything()). Values are joint-side (joint = direction * motor + offset).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "common/status.h"
#include "targets/can/arm_config.h"
#include "targets/can/bus_fault.h"
#include "targets/can/can_transport.h"
#include "targets/can/mit_protocol.h"

namespace i2a::can {

inline constexpr size_t kMaxCanMotors = kMaxCanJoints + 1;

struct CanArmCommand {
  std::array<MitCommand, kMaxCanMotors> motors{};  // joint side; index as in the config
};

struct CanMotorState {
  double q = 0.0, dq = 0.0, tau = 0.0;  // joint side
  int16_t temp_mos_c = 0, temp_rotor_c = 0;
  uint8_t state = 0;
  int64_t rx_time_ns = 0;      // kernel receive time (CLOCK_REALTIME)
  int64_t round_trip_ns = 0;   // rx_time_ns minus the time the command was sent
};

struct CanArmState {
  std::array<CanMotorState, kMaxCanMotors> motors{};
  size_t motor_count = 0;
  int64_t cycle_ns = 0;        // first send to last feedback, CLOCK_MONOTONIC
};

class CanArm {
 public:
  // config must come from parse_arm_config (validated). The transport is
  // borrowed and must outlive the arm.
  CanArm(const ArmConfig& config, CanTransport* transport);

  size_t motor_count() const { return motor_count_; }
  const ArmConfig& config() const { return config_; }

  // Sends enable to every motor and waits for each one's feedback, which
  // becomes the initial state. clear_errors: first the clear-error frame to
  // every DaMiao motor (a latched fault survives enable otherwise). On
  // failure the arm is stopped safely.
  Status enable(CanArmState* state, bool clear_errors = false);
  // One control cycle; false after a fault (see fault()).
  bool cycle(const CanArmCommand& command, CanArmState* state);
  // Zero velocity, then disable, to every motor; idempotent.
  void safe_stop();
  // Orderly end: the same frames as safe_stop(), without a fault.
  void disable() { safe_stop(); }

  bool stopped() const { return stopped_; }
  const BusFault& fault() const { return fault_; }
  const CanArmState& last_state() const { return last_; }

  // Motor-side command a joint-side command becomes (exposed for tests).
  MitCommand to_motor(size_t motor, const MitCommand& joint_side) const;

 private:
  const MotorConfig& motor_config(size_t i) const;
  bool send_payload(size_t motor, const MitPayload& payload, int64_t* tx_realtime_ns);
  // Receives until every motor in `pending` answered or the deadline passed.
  bool collect(std::array<bool, kMaxCanMotors>* pending, const std::array<int64_t, kMaxCanMotors>& tx_ns,
               int64_t deadline_ns, bool expect_enabled, CanArmState* state);
  bool accept_feedback(const BusFrame& frame, bool expect_enabled, const std::array<int64_t, kMaxCanMotors>& tx_ns,
                       CanArmState* state, int* motor_out);
  void raise(BusFaultKind kind, int motor, uint32_t can_id, const char* format, ...)
      __attribute__((format(printf, 5, 6)));
  void drain_replies(int64_t deadline_ns);
  void send_all_best_effort(const BusFrame* frames);  // motor_count_ frames

  ArmConfig config_;
  CanTransport* transport_;
  size_t motor_count_ = 0;
  CanArmState last_;
  std::array<bool, kMaxCanMotors> have_previous_{};
  BusFault fault_;
  bool stopped_ = false;
};

}  // namespace i2a::can
