// The real bus: a PF_CAN / SOCK_RAW / CAN_RAW socket bound to one interface
// (can0, vcan0, ...). Filters and the error mask are installed in the kernel
// (CAN_RAW_FILTER, CAN_RAW_ERR_FILTER), CAN FD is switched on with
// CAN_RAW_FD_FRAMES after checking the interface's MTU is CANFD_MTU, and
// receive times come from SO_TIMESTAMPNS. The socket does not see its own
// frames (CAN_RAW_RECV_OWN_MSGS stays off).
#pragma once

#include <memory>
#include <string>

#include "common/status.h"
#include "targets/can/can_filters.h"
#include "targets/can/fd_can_transport.h"

namespace i2a::can {

struct SocketCanOptions {
  std::string interface;           // e.g. "can0", "vcan0"
  bool fd = false;                 // needs an interface with MTU 72
  ReceiveFilters filters = ReceiveFilters::accept_all();
  bool loopback = true;            // CAN_RAW_LOOPBACK: other sockets on this host see our frames
  int send_buffer_bytes = 0;       // SO_SNDBUF; 0 keeps the kernel default
};

class SocketCanTransport final : public FdCanTransport {
 public:
  // Fails with a message naming the interface and the call: EAFNOSUPPORT
  // (kernel without CAN), no such interface, MTU too small for FD, ...
  static Result<std::unique_ptr<SocketCanTransport>> open(const SocketCanOptions& options);

 private:
  SocketCanTransport(int fd, bool fd_enabled, const char* name, const ReceiveFilters& filters)
      : FdCanTransport(fd, fd_enabled, name, false, filters) {}
};

// True when this kernel can create PF_CAN raw sockets (false on kernels
// built without CONFIG_CAN, where socket() fails with EAFNOSUPPORT).
bool kernel_has_can_raw();

}  // namespace i2a::can
