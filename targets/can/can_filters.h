// Receive filters with the kernel's semantics (CAN_RAW_FILTER and
// CAN_RAW_ERR_FILTER): a data frame passes when (id & mask) == (filter & mask)
// for any filter; an error frame passes when its class bits meet the error
// mask. The socket transport hands them to the kernel; the socketpair
// transport applies the same rule in user space, so both behave alike.
#pragma once

#include <linux/can.h>

#include <array>
#include <cstddef>
#include <cstdint>

namespace i2a::can {

inline constexpr size_t kMaxFilters = 16;

struct ReceiveFilters {
  std::array<can_filter, kMaxFilters> filters{};
  size_t count = 0;           // 0: no data frame passes (kernel: empty filter list)
  can_err_mask_t error_mask = 0;  // CAN_ERR_* classes delivered; 0: no error frames

  // Every data frame passes, no error frame (the kernel's default).
  static ReceiveFilters accept_all();
  // Every data frame and every error class: what the arm listens to, since
  // any frame it did not ask for is a fault it must see.
  static ReceiveFilters everything();
  // Adds an exact standard-id match; false when the table is full.
  bool add_exact_standard_id(canid_t id);
  bool passes(const canfd_frame& frame) const;
};

}  // namespace i2a::can
