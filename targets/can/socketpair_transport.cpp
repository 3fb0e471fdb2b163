#include "targets/can/socketpair_transport.h"

#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace i2a::can {

Result<SocketpairTransport::Pair> SocketpairTransport::create(bool fd, const ReceiveFilters& host_filters,
                                                              const ReceiveFilters& motor_filters) {
  int fds[2] = {-1, -1};
  if (socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_NONBLOCK | SOCK_CLOEXEC, 0, fds) < 0) {
    return Status::error(std::string("socketpair transport: socketpair(AF_UNIX, SOCK_SEQPACKET): ") + strerror(errno));
  }
  const int on = 1;
  for (int f : fds) {
    if (setsockopt(f, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof(on)) < 0) {
      const int err = errno;
      close(fds[0]);
      close(fds[1]);
      return Status::error(std::string("socketpair transport: setsockopt(SO_TIMESTAMPNS): ") + strerror(err));
    }
  }
  Pair pair;
  pair.host.reset(new SocketpairTransport(fds[0], fd, "socketpair:host", host_filters));
  pair.motors.reset(new SocketpairTransport(fds[1], fd, "socketpair:motors", motor_filters));
  return pair;
}

void SocketpairTransport::shut_down() { shutdown(native_handle(), SHUT_RDWR); }

}  // namespace i2a::can
