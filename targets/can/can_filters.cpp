#include "targets/can/can_filters.h"

namespace i2a::can {

ReceiveFilters ReceiveFilters::accept_all() {
  ReceiveFilters f;
  f.filters[0] = can_filter{0, 0};
  f.count = 1;
  return f;
}

ReceiveFilters ReceiveFilters::everything() {
  ReceiveFilters f = accept_all();
  f.error_mask = CAN_ERR_MASK;
  return f;
}

bool ReceiveFilters::add_exact_standard_id(canid_t id) {
  if (count == filters.size()) return false;
  // EFF and RTR bits in the mask: extended or remote frames with the same low bits do not match.
  filters[count++] = can_filter{id & CAN_SFF_MASK, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG};
  return true;
}

bool ReceiveFilters::passes(const canfd_frame& frame) const {
  if ((frame.can_id & CAN_ERR_FLAG) != 0) return (frame.can_id & CAN_ERR_MASK & error_mask) != 0;
  for (size_t i = 0; i < count; ++i) {
    const can_filter& f = filters[i];
    const bool inverted = (f.can_id & CAN_INV_FILTER) != 0;
    const canid_t want = f.can_id & ~CAN_INV_FILTER;
    const bool match = (frame.can_id & f.can_mask) == (want & f.can_mask);
    if (match != inverted) return true;
  }
  return false;
}

}  // namespace i2a::can
