#include "targets/can/interface_state.h"

#include <libsocketcan.h>
#include <linux/can/netlink.h>
#include <net/if.h>

namespace i2a::can {

const char* controller_state_name(ControllerState s) {
  switch (s) {
    case ControllerState::kErrorActive: return "ERROR-ACTIVE";
    case ControllerState::kErrorWarning: return "ERROR-WARNING";
    case ControllerState::kErrorPassive: return "ERROR-PASSIVE";
    case ControllerState::kBusOff: return "BUS-OFF";
    case ControllerState::kStopped: return "STOPPED";
    case ControllerState::kSleeping: return "SLEEPING";
    case ControllerState::kUnknown: break;
  }
  return "UNKNOWN";
}

Result<InterfaceState> read_interface_state(const std::string& interface) {
  if (if_nametoindex(interface.c_str()) == 0) {
    return Status::error("CAN interface '" + interface + "': no such interface");
  }
  InterfaceState out;
  int state = 0;
  // libsocketcan fails for links without CAN netlink data (vcan): no controller.
  if (can_get_state(interface.c_str(), &state) != 0) return out;
  out.has_controller = true;
  switch (state) {
    case CAN_STATE_ERROR_ACTIVE: out.state = ControllerState::kErrorActive; break;
    case CAN_STATE_ERROR_WARNING: out.state = ControllerState::kErrorWarning; break;
    case CAN_STATE_ERROR_PASSIVE: out.state = ControllerState::kErrorPassive; break;
    case CAN_STATE_BUS_OFF: out.state = ControllerState::kBusOff; break;
    case CAN_STATE_STOPPED: out.state = ControllerState::kStopped; break;
    case CAN_STATE_SLEEPING: out.state = ControllerState::kSleeping; break;
    default: out.state = ControllerState::kUnknown; break;
  }
  can_bittiming bt{};
  if (can_get_bittiming(interface.c_str(), &bt) == 0) out.bitrate = bt.bitrate;
  can_berr_counter bc{};
  if (can_get_berr_counter(interface.c_str(), &bc) == 0) {
    out.tx_errors = bc.txerr;
    out.rx_errors = bc.rxerr;
  }
  return out;
}

Status check_interface_ready(const std::string& interface, uint32_t expected_bitrate) {
  auto s = read_interface_state(interface);
  if (!s.is_ok()) return s.status();
  const InterfaceState& st = s.value();
  if (!st.has_controller) return Status::ok();
  if (st.state == ControllerState::kBusOff || st.state == ControllerState::kStopped ||
      st.state == ControllerState::kSleeping || st.state == ControllerState::kUnknown) {
    return Status::error("CAN interface '" + interface + "': controller is " + controller_state_name(st.state) +
                         ", expected ERROR-ACTIVE (ip link set " + interface + " up type can bitrate ...)");
  }
  if (expected_bitrate != 0 && st.bitrate != expected_bitrate) {
    return Status::error("CAN interface '" + interface + "': bitrate is " + std::to_string(st.bitrate) +
                         " bit/s, the arm config expects " + std::to_string(expected_bitrate));
  }
  return Status::ok();
}

}  // namespace i2a::can
