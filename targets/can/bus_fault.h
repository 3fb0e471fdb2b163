// Why the CAN arm stopped. Every bad bus condition maps to one kind; the
// message (fixed buffer, written without allocating) names the motor, the
// CAN id and the offending value.
#pragma once

#include <array>
#include <cstdint>

namespace i2a::can {

enum class BusFaultKind : uint8_t {
  kNone,
  kUnknownFrame,        // a data frame whose id belongs to no motor
  kMalformedFrame,      // extended/remote frame, FD frame on a classic bus, wrong id byte in D0
  kWrongDlc,            // a motor's feedback whose length is not 8
  kErrorFrame,          // CAN_ERR_FLAG frame (controller, protocol, ack, transceiver errors ...)
  kBusOff,              // error frame with CAN_ERR_BUSOFF
  kMotorTimeout,        // no feedback within reply_timeout after the command
  kFeedbackOutOfRange,  // position beyond the joint limits + margin, velocity, temperature
  kFeedbackJump,        // position moved more than max_position_jump_rad between two feedbacks
  kMotorError,          // the motor reports its own fault state
  kMotorDisabled,       // the motor reports disabled while it should run
  kSendFailed,          // the send queue is full or the socket failed
  kBadCommand,          // the caller's command is not finite or outside the limits
  kTransportError,      // the bus endpoint failed or closed
};

const char* bus_fault_name(BusFaultKind kind);

struct BusFault {
  BusFaultKind kind = BusFaultKind::kNone;
  int motor = -1;        // index (joints 0..N-1, gripper N), -1 when not one motor's
  uint32_t can_id = 0;   // the frame's id, 0 when none
  std::array<char, 224> message{};
};

}  // namespace i2a::can
