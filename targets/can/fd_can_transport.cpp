#include "targets/can/fd_can_transport.h"

#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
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

bool FdCanTransport::frame_ok(const BusFrame& frame) {
  if (frame.fd && !fd_enabled_) {
    set_error("FD frame on a classic-only transport", 0);
    return false;
  }
  if (frame.frame.len > (frame.fd ? CANFD_MAX_DLEN : CAN_MAX_DLEN)) {
    set_error("frame payload longer than its type allows", 0);
    return false;
  }
  return true;
}

TxOutcome FdCanTransport::send(const BusFrame& frame) {
  size_t sent = 0;
  return send_batch(&frame, 1, &sent);
}

TxOutcome FdCanTransport::send_batch(const BusFrame* frames, size_t count, size_t* sent) {
  *sent = 0;
  while (*sent < count) {
    const size_t n = std::min(count - *sent, tx_msgs_.size());
    for (size_t i = 0; i < n; ++i) {
      const BusFrame& f = frames[*sent + i];
      if (!frame_ok(f)) return TxOutcome::kError;
      tx_iov_[i] = iovec{const_cast<canfd_frame*>(&f.frame), f.fd ? CANFD_MTU : CAN_MTU};
      tx_msgs_[i] = mmsghdr{};
      tx_msgs_[i].msg_hdr.msg_iov = &tx_iov_[i];
      tx_msgs_[i].msg_hdr.msg_iovlen = 1;
    }
    const int r = sendmmsg(fd_, tx_msgs_.data(), static_cast<unsigned>(n), MSG_DONTWAIT | MSG_NOSIGNAL);
    if (r < 0) {
      if (errno == EINTR) continue;
      if (errno == EAGAIN || errno == ENOBUFS) {
        set_error("send queue full (is any other node acknowledging?)", errno);
        return TxOutcome::kBusy;
      }
      set_error("send failed", errno);
      return TxOutcome::kError;
    }
    for (int i = 0; i < r; ++i) {
      if (tx_msgs_[static_cast<size_t>(i)].msg_len != tx_iov_[static_cast<size_t>(i)].iov_len) {
        set_error("short send", 0);
        return TxOutcome::kError;
      }
    }
    *sent += static_cast<size_t>(r);
    // A partial batch: the next call reports why the rest did not go.
  }
  return TxOutcome::kSent;
}

bool FdCanTransport::take_buffered(BusFrame* out, bool* passes) {
  const size_t i = rx_next_++;
  const unsigned n = rx_msgs_[i].msg_len;
  if (n == 0) {
    set_error("the bus endpoint closed", 0);
    return false;
  }
  if (n == CAN_MTU) {
    out->fd = false;
  } else if (n == CANFD_MTU) {
    out->fd = true;
  } else {
    set_error("message is neither a classic nor an FD frame (size is not 16 or 72 bytes)", 0);
    return false;
  }
  std::memcpy(&out->frame, &rx_frames_[i], n);
  out->rx_time_ns = 0;
  msghdr& msg = rx_msgs_[i].msg_hdr;
  for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
    if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_TIMESTAMPNS) {
      timespec t{};
      std::memcpy(&t, CMSG_DATA(c), sizeof(t));
      out->rx_time_ns = static_cast<int64_t>(t.tv_sec) * 1000000000 + t.tv_nsec;
    }
  }
  if (out->rx_time_ns == 0) out->rx_time_ns = realtime_ns();
  *passes = !user_filters_ || filters_.passes(out->frame);
  return true;
}

RxOutcome FdCanTransport::receive(BusFrame* out, int64_t deadline_ns) {
  for (;;) {
    while (rx_next_ < rx_count_) {
      bool passes = false;
      if (!take_buffered(out, &passes)) return RxOutcome::kError;
      if (passes) return RxOutcome::kFrame;
    }
    for (size_t i = 0; i < kRxBatch; ++i) {
      rx_iov_[i] = iovec{&rx_frames_[i], sizeof(canfd_frame)};
      rx_msgs_[i] = mmsghdr{};
      rx_msgs_[i].msg_hdr.msg_iov = &rx_iov_[i];
      rx_msgs_[i].msg_hdr.msg_iovlen = 1;
      rx_msgs_[i].msg_hdr.msg_control = rx_control_[i].data();
      rx_msgs_[i].msg_hdr.msg_controllen = kControlBytes;
    }
    const int n = recvmmsg(fd_, rx_msgs_.data(), kRxBatch, MSG_DONTWAIT, nullptr);
    if (n > 0) {
      rx_count_ = static_cast<size_t>(n);
      rx_next_ = 0;
      continue;
    }
    if (n == 0 || errno == EINTR) {
      if (n == 0) {
        set_error("the bus endpoint closed", 0);
        return RxOutcome::kError;
      }
      continue;
    }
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
  }
}

}  // namespace i2a::can
