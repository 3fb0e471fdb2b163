#include "targets/can/bus_fault.h"

namespace i2a::can {

const char* bus_fault_name(BusFaultKind kind) {
  switch (kind) {
    case BusFaultKind::kNone: return "none";
    case BusFaultKind::kUnknownFrame: return "unknown frame";
    case BusFaultKind::kMalformedFrame: return "malformed frame";
    case BusFaultKind::kWrongDlc: return "wrong DLC";
    case BusFaultKind::kErrorFrame: return "error frame";
    case BusFaultKind::kBusOff: return "bus-off";
    case BusFaultKind::kMotorTimeout: return "motor timeout";
    case BusFaultKind::kFeedbackOutOfRange: return "feedback out of range";
    case BusFaultKind::kFeedbackJump: return "feedback jump";
    case BusFaultKind::kMotorError: return "motor error state";
    case BusFaultKind::kMotorDisabled: return "motor disabled";
    case BusFaultKind::kSendFailed: return "send failed";
    case BusFaultKind::kBadCommand: return "bad command";
    case BusFaultKind::kTransportError: return "transport error";
  }
  return "unknown";
}

}  // namespace i2a::can
