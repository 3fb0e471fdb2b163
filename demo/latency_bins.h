// LatencyBins: a fixed histogram of durations in 1 us bins (the last bin
// holds everything longer; the exact maximum is kept apart), written by one
// thread without allocation, read after the run: for the report's
// percentiles and its histogram plot (control::LatencyHistogram keeps its
// bins private).
#pragma once

#include <array>
#include <cstdint>

namespace i2a::demo {

class LatencyBins {
 public:
  static constexpr int kBins = 5000;  // 5 ms

  void add(int64_t ns) noexcept {
    if (ns < 0) ns = 0;
    const int64_t us = ns / 1000;
    ++bins_[static_cast<size_t>(us < kBins - 1 ? us : kBins - 1)];
    ++count_;
    if (ns > max_ns_) max_ns_ = ns;
  }
  void merge(const LatencyBins& o) noexcept {
    for (int i = 0; i < kBins; ++i) bins_[static_cast<size_t>(i)] += o.bins_[static_cast<size_t>(i)];
    count_ += o.count_;
    if (o.max_ns_ > max_ns_) max_ns_ = o.max_ns_;
  }
  uint64_t count() const noexcept { return count_; }
  int64_t max_ns() const noexcept { return max_ns_; }
  uint64_t bin(int i) const noexcept { return bins_[static_cast<size_t>(i)]; }
  // Upper edge (us) of the bin holding the p-quantile.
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

}  // namespace i2a::demo
