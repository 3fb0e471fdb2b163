// The bus seen by the CAN arm: frames in, frames out, with deadlines.
//
// BusFrame carries the kernel's own struct canfd_frame (<linux/can.h>), so a
// classic frame is the first CAN_MTU bytes of it and an FD frame all
// CANFD_MTU bytes, exactly as a PF_CAN raw socket reads and writes them.
// Error frames are ordinary frames whose can_id has CAN_ERR_FLAG set; the
// caller decides what they mean.
//
// Both calls are non-blocking beyond the given deadline, never allocate and
// report failures through an outcome plus a message kept in a fixed buffer
// (last_error()), so the 1 kHz loop can call them.
#pragma once

#include <linux/can.h>

#include <cstddef>
#include <cstdint>

namespace i2a::can {

struct BusFrame {
  canfd_frame frame{};
  bool fd = false;          // CAN FD (CANFD_MTU on the wire) or classic (CAN_MTU)
  int64_t rx_time_ns = 0;   // kernel receive time, CLOCK_REALTIME; 0 when sent or unknown
};

enum class TxOutcome : uint8_t { kSent, kBusy, kError };
enum class RxOutcome : uint8_t { kFrame, kTimeout, kError };

class CanTransport {
 public:
  virtual ~CanTransport() = default;
  // Queues one frame without waiting. kBusy: the send queue is full (a real
  // bus that does not drain, e.g. no other node acknowledging).
  virtual TxOutcome send(const BusFrame& frame) = 0;
  // Queues frames[0..count) in order, stopping at the first that fails;
  // *sent counts those queued. One system call where the transport can.
  virtual TxOutcome send_batch(const BusFrame* frames, size_t count, size_t* sent) {
    *sent = 0;
    for (size_t i = 0; i < count; ++i) {
      const TxOutcome r = send(frames[i]);
      if (r != TxOutcome::kSent) return r;
      ++*sent;
    }
    return TxOutcome::kSent;
  }
  // Waits until deadline_ns (CLOCK_MONOTONIC) for one frame that passes the
  // receive filters.
  virtual RxOutcome receive(BusFrame* frame, int64_t deadline_ns) = 0;
  // The reason of the last kBusy / kError; valid until the next call.
  virtual const char* last_error() const = 0;
  virtual bool fd_enabled() const = 0;
};

// CLOCK_MONOTONIC / CLOCK_REALTIME in nanoseconds.
int64_t monotonic_ns();
int64_t realtime_ns();

}  // namespace i2a::can
