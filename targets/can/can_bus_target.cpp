#include "targets/can/can_bus_target.h"

#include "targets/can/arm_bus.h"

namespace i2a::can {

Result<std::unique_ptr<CanBusTarget>> CanBusTarget::open(const ArmConfig& config, const CanBusTargetOptions& options) {
  std::unique_ptr<CanBusTarget> out(new CanBusTarget());
  out->config_ = config;
  auto bus = open_arm_bus(out->config_);
  if (!bus.is_ok()) return bus.status();
  out->bus_ = std::move(bus.value());
  CanTargetConfig t;
  t.arm = out->config_;
  t.transport = out->bus_.get();
  t.pacer = options.pacer;
  t.max_missed_ticks = options.max_missed_ticks;
  auto target = CanRobotTarget::create(t);
  if (!target.is_ok()) return target.status();
  out->target_ = std::move(target.value());
  return out;
}

}  // namespace i2a::can
