// CanTransport over a file descriptor whose messages are raw CAN frames:
// CAN_MTU bytes for a classic frame, CANFD_MTU bytes for an FD frame (the
// PF_CAN raw socket's wire format, also what the socketpair transport
// carries). Waits with ppoll (nanosecond deadlines), reads up to kRxBatch
// queued frames per recvmmsg and writes a batch per sendmmsg (a tick's
// exchange is a few system calls, not two per motor), and takes the
// kernel's receive time from SO_TIMESTAMPNS ancillary data.
#pragma once

#include <sys/socket.h>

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
  TxOutcome send_batch(const BusFrame* frames, size_t count, size_t* sent) override;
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
  static constexpr size_t kRxBatch = 16;
  static constexpr size_t kControlBytes = 64;  // room for one SO_TIMESTAMPNS cmsg
  bool frame_ok(const BusFrame& frame);
  // Decodes the next buffered message into *out; false when it is rejected (error set).
  bool take_buffered(BusFrame* out, bool* passes);

  int fd_;
  bool fd_enabled_;
  std::array<canfd_frame, kRxBatch> rx_frames_{};
  std::array<iovec, kRxBatch> rx_iov_{};
  std::array<mmsghdr, kRxBatch> rx_msgs_{};
  alignas(cmsghdr) std::array<std::array<char, kControlBytes>, kRxBatch> rx_control_{};
  size_t rx_count_ = 0, rx_next_ = 0;
  std::array<mmsghdr, 16> tx_msgs_{};
  std::array<iovec, 16> tx_iov_{};
  bool user_filters_;
  ReceiveFilters filters_;
  std::array<char, 32> name_{};
  std::array<char, 160> error_{};
};

}  // namespace i2a::can
