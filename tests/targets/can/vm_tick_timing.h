// VM timing support for can_vcan_test: where a tick of the paced control
// loop goes, measured from outside the target (which stays unchanged).
//   TimedTransport: wraps the arm's bus; time spent in send / receive (the
//     exchange), frames sent to and feedbacks received from each motor, and
//     each motor's round trip (kernel receive time of its feedback minus the
//     time its command was handed to the kernel, both CLOCK_REALTIME, as
//     CanArm measures it).
//   TimedPacer: wraps MonotonicPacer; time spent waiting for the deadline.
//   Samples / percentiles: fixed-capacity sample sets (reserved before the
//     loop; a full set stops recording instead of allocating).
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

#include "control/monotonic_pacer.h"
#include "targets/can/arm_config.h"
#include "targets/can/can_transport.h"

namespace i2a::can::testing {

struct Percentiles {
  double p50_us = 0, p99_us = 0, max_us = 0;
};

class Samples {
 public:
  Samples() = default;
  explicit Samples(size_t capacity) { v_.reserve(capacity); }
  void add(int64_t ns) noexcept {
    if (v_.size() < v_.capacity()) v_.push_back(ns);
  }
  size_t size() const { return v_.size(); }
  Percentiles percentiles() const {
    std::vector<int64_t> s = v_;
    std::sort(s.begin(), s.end());
    if (s.empty()) return {};
    auto at = [&](double q) { return static_cast<double>(s[static_cast<size_t>(q * static_cast<double>(s.size() - 1))]) / 1e3; };
    return {at(0.5), at(0.99), static_cast<double>(s.back()) / 1e3};
  }
  int64_t count_above(int64_t ns) const {
    return std::count_if(v_.begin(), v_.end(), [ns](int64_t x) { return x > ns; });
  }

 private:
  std::vector<int64_t> v_;
};

class TimedTransport final : public CanTransport {
 public:
  TimedTransport(const ArmConfig& config, CanTransport* inner, size_t samples_per_motor) : inner_(inner) {
    for (size_t i = 0; i < config.joint_count; ++i) add_motor(config.joints[i].motor);
    if (config.gripper.present) add_motor(config.gripper.motor);
    for (size_t i = 0; i < count_; ++i) round_trip_[i] = Samples(samples_per_motor);
  }

  TxOutcome send(const BusFrame& frame) override {
    size_t sent = 0;
    return send_batch(&frame, 1, &sent);
  }
  TxOutcome send_batch(const BusFrame* frames, size_t count, size_t* sent) override {
    const int64_t t0 = monotonic_ns();
    const int64_t rt = realtime_ns();
    const TxOutcome r = inner_->send_batch(frames, count, sent);
    for (size_t i = 0; i < *sent; ++i) {
      const size_t m = motor_of(frames[i].frame.can_id, send_ids_);
      if (m < count_) {
        ++sent_[m];
        tx_realtime_[m] = rt;
      }
    }
    busy_ns_ += monotonic_ns() - t0;
    return r;
  }
  RxOutcome receive(BusFrame* frame, int64_t deadline_ns) override {
    const int64_t t0 = monotonic_ns();
    const RxOutcome r = inner_->receive(frame, deadline_ns);
    if (r == RxOutcome::kFrame) {
      const size_t m = motor_of(frame->frame.can_id, recv_ids_);
      if (m < count_) {
        ++received_[m];
        if (tx_realtime_[m] != 0 && frame->rx_time_ns != 0) round_trip_[m].add(frame->rx_time_ns - tx_realtime_[m]);
        tx_realtime_[m] = 0;
      }
    }
    busy_ns_ += monotonic_ns() - t0;
    return r;
  }
  const char* last_error() const override { return inner_->last_error(); }
  bool fd_enabled() const override { return inner_->fd_enabled(); }

  int64_t busy_ns() const noexcept { return busy_ns_; }
  size_t motor_count() const { return count_; }
  int64_t sent(size_t m) const { return sent_[m]; }
  int64_t received(size_t m) const { return received_[m]; }
  const Samples& round_trip(size_t m) const { return round_trip_[m]; }
  // Starts counting afresh (after enable / the first exchanges).
  void reset_counts() {
    sent_ = {};
    received_ = {};
  }

 private:
  static constexpr size_t kMotors = kMaxCanJoints + 1;
  void add_motor(const MotorConfig& m) {
    send_ids_[count_] = m.send_id;
    recv_ids_[count_] = m.recv_id;
    ++count_;
  }
  size_t motor_of(canid_t id, const std::array<uint32_t, kMotors>& ids) const noexcept {
    for (size_t i = 0; i < count_; ++i) {
      if (ids[i] == id) return i;
    }
    return kMotors;
  }

  CanTransport* inner_;
  size_t count_ = 0;
  std::array<uint32_t, kMotors> send_ids_{}, recv_ids_{};
  std::array<int64_t, kMotors> sent_{}, received_{}, tx_realtime_{};
  std::array<Samples, kMotors> round_trip_{};
  int64_t busy_ns_ = 0;
};

class TimedPacer final : public targets::TickPacer {
 public:
  explicit TimedPacer(control::MonotonicPacer& inner) : inner_(inner) {}
  int wait_next_tick() noexcept override {
    const int64_t t0 = monotonic_ns();
    const int r = inner_.wait_next_tick();
    waiting_ns_ += monotonic_ns() - t0;
    return r;
  }
  int64_t waiting_ns() const noexcept { return waiting_ns_; }

 private:
  control::MonotonicPacer& inner_;
  int64_t waiting_ns_ = 0;
};

}  // namespace i2a::can::testing
