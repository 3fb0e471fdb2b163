#include "targets/can/socketcan_transport.h"

#include <fcntl.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace i2a::can {
namespace {

Status fail(int fd, const std::string& interface, const std::string& what) {
  const int err = errno;
  if (fd >= 0) close(fd);
  return Status::error("CAN interface '" + interface + "': " + what + ": " + strerror(err));
}

}  // namespace

bool kernel_has_can_raw() {
  const int fd = socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) return false;
  close(fd);
  return true;
}

Result<std::unique_ptr<SocketCanTransport>> SocketCanTransport::open(const SocketCanOptions& o) {
  if (o.interface.empty() || o.interface.size() >= IFNAMSIZ) {
    return Status::error("CAN interface '" + o.interface + "': expected a name of 1 to " +
                         std::to_string(IFNAMSIZ - 1) + " characters");
  }
  if (o.filters.count > kMaxFilters) return Status::error("CAN interface '" + o.interface + "': too many filters");
  const int fd = socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) {
    if (errno == EAFNOSUPPORT) {
      return fail(fd, o.interface, "socket(PF_CAN, SOCK_RAW, CAN_RAW) (this kernel has no CAN support; load can, can-raw)");
    }
    return fail(fd, o.interface, "socket(PF_CAN, SOCK_RAW, CAN_RAW)");
  }
  ifreq ifr{};
  std::memcpy(ifr.ifr_name, o.interface.c_str(), o.interface.size() + 1);
  if (ioctl(fd, SIOCGIFINDEX, &ifr) < 0) return fail(fd, o.interface, "no such interface (SIOCGIFINDEX)");
  const int ifindex = ifr.ifr_ifindex;
  if (o.fd) {
    if (ioctl(fd, SIOCGIFMTU, &ifr) < 0) return fail(fd, o.interface, "SIOCGIFMTU");
    if (ifr.ifr_mtu != static_cast<int>(CANFD_MTU)) {
      close(fd);
      return Status::error("CAN interface '" + o.interface + "': CAN FD requested but the MTU is " +
                           std::to_string(ifr.ifr_mtu) + ", expected " + std::to_string(CANFD_MTU) +
                           " (ip link set " + o.interface + " mtu 72, or 'fd on' for hardware)");
    }
    const int on = 1;
    if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof(on)) < 0) {
      return fail(fd, o.interface, "setsockopt(CAN_RAW_FD_FRAMES)");
    }
  }
  const socklen_t filter_bytes = static_cast<socklen_t>(o.filters.count * sizeof(can_filter));
  if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, o.filters.count ? o.filters.filters.data() : nullptr,
                 filter_bytes) < 0) {
    return fail(fd, o.interface, "setsockopt(CAN_RAW_FILTER)");
  }
  const can_err_mask_t err_mask = o.filters.error_mask;
  if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof(err_mask)) < 0) {
    return fail(fd, o.interface, "setsockopt(CAN_RAW_ERR_FILTER)");
  }
  const int loopback = o.loopback ? 1 : 0;
  if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_LOOPBACK, &loopback, sizeof(loopback)) < 0) {
    return fail(fd, o.interface, "setsockopt(CAN_RAW_LOOPBACK)");
  }
  const int on = 1;
  if (setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof(on)) < 0) {
    return fail(fd, o.interface, "setsockopt(SO_TIMESTAMPNS)");
  }
  if (o.send_buffer_bytes > 0 &&
      setsockopt(fd, SOL_SOCKET, SO_SNDBUF, &o.send_buffer_bytes, sizeof(o.send_buffer_bytes)) < 0) {
    return fail(fd, o.interface, "setsockopt(SO_SNDBUF)");
  }
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifindex;
  if (bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) < 0) return fail(fd, o.interface, "bind");
  return std::unique_ptr<SocketCanTransport>(
      new SocketCanTransport(fd, o.fd, o.interface.c_str(), o.filters));
}

}  // namespace i2a::can
