// LatencyHistogram: durations (wake-up latency, work per tick) in 1 us bins
// up to kBins us (the rest in the last bin, the exact maximum kept apart).
// Fixed size, written by one thread (the loop's) without allocation; read
// after the run: percentiles, the bins of a plot, merged across runs.
#pragma once

#include <array>
#include <cstdint>

namespace i2a::control {

class LatencyHistogram {
 public:
  static constexpr int kBins = 20000;  // 20 ms

  void add(int64_t latency_ns) noexcept {
    if (latency_ns < 0) latency_ns = 0;
    const int64_t us = latency_ns / 1000;
    ++bins_[static_cast<size_t>(us < kBins - 1 ? us : kBins - 1)];
    ++count_;
    if (latency_ns > max_ns_) max_ns_ = latency_ns;
  }
  void add_bin(int us, uint64_t n) noexcept {  // from an external histogram (cyclictest)
    bins_[static_cast<size_t>(us < 0 ? 0 : (us < kBins - 1 ? us : kBins - 1))] += n;
    count_ += n;
  }
  void set_max_ns(int64_t max_ns) noexcept { max_ns_ = max_ns; }
  void merge(const LatencyHistogram& other) noexcept {
    for (size_t i = 0; i < bins_.size(); ++i) bins_[i] += other.bins_[i];
    count_ += other.count_;
    if (other.max_ns_ > max_ns_) max_ns_ = other.max_ns_;
  }
  uint64_t count() const noexcept { return count_; }
  int64_t max_ns() const noexcept { return max_ns_; }
  uint64_t bin(int us) const noexcept { return bins_[static_cast<size_t>(us)]; }  // us in [0, kBins)
  // The upper edge (us) of the bin holding the p-quantile (p in [0, 1]).
  double percentile_us(double p) const noexcept {
    if (count_ == 0) return 0.0;
    const double target = p * static_cast<double>(count_);
    uint64_t seen = 0;
    for (int i = 0; i < kBins; ++i) {
      seen += bins_[static_cast<size_t>(i)];
      if (static_cast<double>(seen) >= target && seen > 0) return i + 1.0;
    }
    return kBins;
  }

 private:
  std::array<uint64_t, kBins> bins_{};
  uint64_t count_ = 0;
  int64_t max_ns_ = 0;
};

}  // namespace i2a::control
