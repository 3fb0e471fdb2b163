#include "targets/can/arm_bus.h"

#include "targets/can/interface_state.h"

namespace i2a::can {

Result<std::unique_ptr<SocketCanTransport>> open_arm_bus(const ArmConfig& config) {
  I2A_RETURN_IF_ERROR(check_interface_ready(config.bus.interface, config.bus.bitrate));
  SocketCanOptions o;
  o.interface = config.bus.interface;
  o.fd = config.bus.fd;
  o.filters = ReceiveFilters::everything();
  return SocketCanTransport::open(o);
}

}  // namespace i2a::can
