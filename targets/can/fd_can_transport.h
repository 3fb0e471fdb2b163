// CanTransport over a file descriptor whose messages are raw CAN frames:
// CAN_MTU bytes for a classic frame, CANFD_MTU bytes for an FD frame (the
// PF_CAN raw socket's wire format, also what the socketpair transport
// carries). Waits with ppoll (nanosecond deadlines), reads with recvmsg and
// takes the kernel's receive time from SO_TIMESTAMPNS ancillary data.
#pragma once

#include <array>

#include "targets/can/can_filters.h"
#include "targets/can/can_transport.h"

namespace i2a::can {

class FdCanTransport : public CanTransport {
 public:
  ~FdCanTransport() override;
  FdCanTransport(const FdCanTransport&) = delete;
  FdCanTransport& operator=(const FdCanTransport&) = delete;

  TxOutcome send(const BusFrame& frame) override;
  RxOutcome receive(BusFrame* frame, int64_t deadline_ns) override;
  const char* last_error() const override { return error_.data(); }
  bool fd_enabled() const override { return fd_enabled_; }
  int native_handle() const { return fd_; }

 protected:
  // Takes ownership of fd (non-blocking). user_filters: apply `filters` here
  // (the kernel does it for PF_CAN sockets).
  FdCanTransport(int fd, bool fd_enabled, const char* name, bool user_filters, const ReceiveFilters& filters);
  void set_error(const char* what, int err);

 private:
  int fd_;
  bool fd_enabled_;
  bool user_filters_;
  ReceiveFilters filters_;
  std::array<char, 32> name_{};
  std::array<char, 160> error_{};
};

}  // namespace i2a::can
