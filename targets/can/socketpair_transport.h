// A fast user-space bus for tests outside a CAN-capable kernel: the two ends
// of an AF_UNIX SOCK_SEQPACKET socketpair, each message one frame in the raw
// socket's wire format (CAN_MTU or CANFD_MTU bytes of struct canfd_frame).
// Filters and the error mask are applied in user space with the kernel's
// rule, and receive times come from SO_TIMESTAMPNS as on PF_CAN. A peer can
// inject anything a bus can deliver, error frames included.
#pragma once

#include <memory>
#include <utility>

#include "common/status.h"
#include "targets/can/fd_can_transport.h"

namespace i2a::can {

class SocketpairTransport final : public FdCanTransport {
 public:
  struct Pair {
    std::unique_ptr<SocketpairTransport> host;   // the arm's side
    std::unique_ptr<SocketpairTransport> motors; // the simulated motors' side
  };
  // fd: both ends accept FD frames. Each end gets its own filters.
  static Result<Pair> create(bool fd, const ReceiveFilters& host_filters = ReceiveFilters::accept_all(),
                             const ReceiveFilters& motor_filters = ReceiveFilters::accept_all());
  // Ends the link for the peer (its receive() then reports the closed bus).
  void shut_down();

 private:
  SocketpairTransport(int fd, bool fd_enabled, const char* name, const ReceiveFilters& filters)
      : FdCanTransport(fd, fd_enabled, name, true, filters) {}
};

}  // namespace i2a::can
