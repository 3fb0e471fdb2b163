// Simulated MIT-mode motors answering on a CanTransport the way the real
// ones do: each command frame (special or MIT) addressed to a motor's
// send_id gets one feedback frame on its recv_id, in the family's layout
// (DaMiao state nibble and two temperatures, CubeMars error byte). An enabled
// motor follows its MIT command through a rigid-body model (inertia, viscous
// friction, the command's PD law and feed-forward torque clamped to the model's
// torque range), integrated with a fixed step per command so runs are
// deterministic. A scripted fault makes one motor (or the bus) misbehave
// after a number of MIT commands: silence, an error state, a wrong DLC, ...
//
// Used in-process over the socketpair transport, and as the process
// i2a-can-sim-motors on vcan0 in the VM test. Replies are queued while
// frames are already waiting and go out in one send_batch (one sendmmsg)
// per wake-up: under emulation a system call per frame made motor k's
// answer wait for k sends (docs/can.md, "Measured figures").
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "targets/can/arm_config.h"
#include "targets/can/can_transport.h"
#include "targets/can/mit_protocol.h"

namespace i2a::can {

enum class SimFaultKind : uint8_t {
  kNone,
  kSilent,         // the motor stops answering
  kErrorState,     // reports state/error code `code` (DaMiao default 0xA over-current) until cleared
  kDisabledState,  // reports "disabled" although it was enabled
  kWrongDlc,       // answers with 6 data bytes
  kWrongIdByte,    // D0 names another motor
  kOutOfRange,     // reports a position at the end of its encoder range
  kJump,           // reports a position 0.5 rad away from the true one
  kOverTemperature,// reports 110 C
  kErrorFrame,     // the bus delivers a controller error frame
  kBusOff,         // the bus delivers a bus-off error frame
  kUnknownFrame,   // a frame from an id no motor uses (0x5A5)
};

struct SimFault {
  SimFaultKind kind = SimFaultKind::kNone;
  size_t motor = 0;
  uint32_t after_commands = 0;  // MIT commands to that motor before the fault starts
  uint8_t code = 0xA;
};

// "silent", "error_state", ... -> kind; false when unknown.
bool parse_sim_fault_kind(std::string_view name, SimFaultKind* kind);
const char* sim_fault_kind_name(SimFaultKind kind);

enum class ReceivedKind : uint8_t { kNone, kEnable, kDisable, kSetZero, kClearError, kMit, kMalformed };

struct SimMotor {
  double q = 0.0, dq = 0.0, tau = 0.0;  // motor side
  bool enabled = false;
  uint32_t mit_commands = 0;
  uint32_t frames = 0;
  uint32_t clear_errors = 0;  // clear-error frames received
  std::array<ReceivedKind, 2> last_kinds{};  // [0] the newest
  MitCommand last_mit;                       // the newest MIT command
};

class SimulatedMotors {
 public:
  // transport: the motors' end of the bus, borrowed. dt_s: integration step per command.
  SimulatedMotors(const ArmConfig& config, CanTransport* transport, double dt_s = 0.001);

  void set_fault(const SimFault& fault) { fault_ = fault; }
  // true: a motor integrates the real time since its previous MIT command
  // (at most 50 ms) instead of dt_s, as a real motor keeps following its
  // last command between frames. The motor process does this: a late tick
  // in the VM otherwise leaves the model behind the commanded path and its
  // PD law overshoots. Runs are then no longer bit-reproducible.
  void set_real_time(bool real_time) { real_time_ = real_time; }
  // false: every reply is sent on its own (one system call per frame), as
  // before batching; kept to measure what batching buys.
  void set_batch_replies(bool batch) { batch_replies_ = batch; }
  void set_position(size_t motor, double motor_q) { motors_[motor].q = motor_q; }
  // Handles frames until deadline_ns (CLOCK_MONOTONIC). false: the transport failed or closed.
  bool serve_until(int64_t deadline_ns);
  size_t motor_count() const { return count_; }
  const SimMotor& motor(size_t i) const { return motors_[i]; }
  uint32_t send_failures() const { return send_failures_; }
  // Wake-ups that answered frames, and the time from the first frame of a
  // batch handed over by the transport to its replies sent (the motors' own
  // reply time, without the bus).
  int64_t batches() const { return batches_; }
  int64_t batch_busy_ns() const { return batch_busy_ns_; }
  int64_t max_batch_busy_ns() const { return max_batch_busy_ns_; }

 private:
  bool handle(const BusFrame& frame);
  void step(size_t i, const MitCommand& c);
  bool reply(size_t i);
  bool fault_active(size_t i) const;
  void queue(const BusFrame& frame);
  void flush();

  struct Spec {
    const MotorModel* model;
    uint32_t send_id, recv_id;
  };
  std::array<Spec, kMaxCanJoints + 1> specs_{};
  std::array<SimMotor, kMaxCanJoints + 1> motors_{};
  size_t count_ = 0;
  CanTransport* transport_;
  bool fd_;
  double dt_;
  SimFault fault_;
  bool bus_fault_sent_ = false;
  uint32_t send_failures_ = 0;
  // Replies of the frames handled since the last wait, in bus order.
  std::array<BusFrame, 2 * (kMaxCanJoints + 1)> pending_{};
  size_t pending_count_ = 0;
  bool batch_replies_ = true;
  bool real_time_ = false;
  std::array<int64_t, kMaxCanJoints + 1> last_command_ns_{};
  int64_t batch_start_ns_ = 0, batches_ = 0, batch_busy_ns_ = 0, max_batch_busy_ns_ = 0;
};

}  // namespace i2a::can
