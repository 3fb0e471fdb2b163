#include "targets/can/fd_can_transport.h"

#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>

namespace i2a::can {

int64_t monotonic_ns() {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<int64_t>(t.tv_sec) * 1000000000 + t.tv_nsec;
}

int64_t realtime_ns() {
  timespec t{};
  clock_gettime(CLOCK_REALTIME, &t);
  return static_cast<int64_t>(t.tv_sec) * 1000000000 + t.tv_nsec;
}

FdCanTransport::FdCanTransport(int fd, bool fd_enabled, const char* name, bool user_filters,
                               const ReceiveFilters& filters)
    : fd_(fd), fd_enabled_(fd_enabled), user_filters_(user_filters), filters_(filters) {
  std::snprintf(name_.data(), name_.size(), "%s", name);
}

FdCanTransport::~FdCanTransport() {
  if (fd_ >= 0) close(fd_);
}

void FdCanTransport::set_error(const char* what, int err) {
  std::snprintf(error_.data(), error_.size(), "CAN '%s': %s%s%s", name_.data(), what, err != 0 ? ": " : "",
                err != 0 ? strerror(err) : "");
}

TxOutcome FdCanTransport::send(const BusFrame& frame) {
  if (frame.fd && !fd_enabled_) {
    set_error("FD frame on a classic-only transport", 0);
    return TxOutcome::kError;
  }
  if (frame.frame.len > (frame.fd ? CANFD_MAX_DLEN : CAN_MAX_DLEN)) {
    set_error("frame payload longer than its type allows", 0);
    return TxOutcome::kError;
  }
  const size_t size = frame.fd ? CANFD_MTU : CAN_MTU;
  const ssize_t n = ::send(fd_, &frame.frame, size, MSG_DONTWAIT | MSG_NOSIGNAL);
  if (n == static_cast<ssize_t>(size)) return TxOutcome::kSent;
  if (n < 0 && (errno == EAGAIN || errno == ENOBUFS)) {
    set_error("send queue full (is any other node acknowledging?)", errno);
    return TxOutcome::kBusy;
  }
  set_error(n < 0 ? "send failed" : "short send", n < 0 ? errno : 0);
  return TxOutcome::kError;
}

RxOutcome FdCanTransport::receive(BusFrame* out, int64_t deadline_ns) {
  for (;;) {
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec)) * 2];
    iovec iov{&out->frame, sizeof(out->frame)};
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof(control);
    const ssize_t n = recvmsg(fd_, &msg, MSG_DONTWAIT);
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno != EAGAIN) {
        set_error("receive failed", errno);
        return RxOutcome::kError;
      }
      const int64_t left = deadline_ns - monotonic_ns();
      if (left <= 0) return RxOutcome::kTimeout;
      pollfd p{fd_, POLLIN, 0};
      const timespec wait{static_cast<time_t>(left / 1000000000), static_cast<long>(left % 1000000000)};
      const int r = ppoll(&p, 1, &wait, nullptr);
      if (r < 0 && errno != EINTR) {
        set_error("poll failed", errno);
        return RxOutcome::kError;
      }
      if (r > 0 && (p.revents & (POLLERR | POLLHUP | POLLNVAL)) != 0 && (p.revents & POLLIN) == 0) {
        set_error("the bus endpoint closed or failed", 0);
        return RxOutcome::kError;
      }
      continue;
    }
    if (n == 0) {
      set_error("the bus endpoint closed", 0);
      return RxOutcome::kError;
    }
    if (n == CAN_MTU) {
      out->fd = false;
    } else if (n == CANFD_MTU) {
      out->fd = true;
    } else {
      set_error("message is neither a classic nor an FD frame (size is not 16 or 72 bytes)", 0);
      return RxOutcome::kError;
    }
    out->rx_time_ns = 0;
    for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
      if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_TIMESTAMPNS) {
        timespec t{};
        std::memcpy(&t, CMSG_DATA(c), sizeof(t));
        out->rx_time_ns = static_cast<int64_t>(t.tv_sec) * 1000000000 + t.tv_nsec;
      }
    }
    if (out->rx_time_ns == 0) out->rx_time_ns = realtime_ns();
    if (user_filters_ && !filters_.passes(out->frame)) continue;
    return RxOutcome::kFrame;
  }
}

}  // namespace i2a::can
