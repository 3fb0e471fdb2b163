// The controller state and bit timing of a CAN interface, read through
// Debian's libsocketcan (netlink). Used before enabling motors: a controller
// in BUS-OFF or STOPPED, or a bitrate other than the configured one, is
// refused with a message naming the interface. Virtual interfaces (vcan)
// have no controller; for them `has_controller` is false and the check
// passes on the link alone.
#pragma once

#include <cstdint>
#include <string>

#include "common/status.h"

namespace i2a::can {

enum class ControllerState : uint8_t { kErrorActive, kErrorWarning, kErrorPassive, kBusOff, kStopped, kSleeping, kUnknown };

struct InterfaceState {
  bool has_controller = false;   // false for vcan and other virtual links
  ControllerState state = ControllerState::kUnknown;
  uint32_t bitrate = 0;          // nominal bitrate (bit/s), 0 when unknown
  uint16_t tx_errors = 0, rx_errors = 0;
};

const char* controller_state_name(ControllerState s);

Result<InterfaceState> read_interface_state(const std::string& interface);

// expected_bitrate 0: any. Fails on BUS-OFF, STOPPED, SLEEPING and on a
// bitrate mismatch.
Status check_interface_ready(const std::string& interface, uint32_t expected_bitrate);

}  // namespace i2a::can
