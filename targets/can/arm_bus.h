// Opens the bus of an arm config on a real (v)CAN interface: refuses a
// controller in BUS-OFF / STOPPED or at another bitrate (libsocketcan), then
// a raw socket that delivers every data frame and every error class (what
// CanArm expects), FD on when the config says so.
#pragma once

#include <memory>

#include "common/status.h"
#include "targets/can/arm_config.h"
#include "targets/can/socketcan_transport.h"

namespace i2a::can {

Result<std::unique_ptr<SocketCanTransport>> open_arm_bus(const ArmConfig& config);

}  // namespace i2a::can
