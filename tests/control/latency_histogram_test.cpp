// control::LatencyHistogram: 1 us bins, the last bin holding everything
// longer, the exact maximum kept apart; percentiles as the upper edge of
// the bin; merging (the demo's report sums every episode's ticks) adds bins,
// counts and keeps the larger maximum.
#include <gtest/gtest.h>

#include <memory>

#include "control/latency_histogram.h"

namespace i2a::control {
namespace {

TEST(LatencyHistogram, BinsByMicrosecondAndClampsIntoTheLastBin) {
  auto h = std::make_unique<LatencyHistogram>();
  h->add(-5);  // a clock step back counts as 0
  h->add(999);
  h->add(1000);
  h->add(2999);
  h->add(int64_t{LatencyHistogram::kBins} * 1000 + 123456);
  EXPECT_EQ(h->count(), 5u);
  EXPECT_EQ(h->bin(0), 2u);
  EXPECT_EQ(h->bin(1), 1u);
  EXPECT_EQ(h->bin(2), 1u);
  EXPECT_EQ(h->bin(LatencyHistogram::kBins - 1), 1u);
  EXPECT_EQ(h->max_ns(), int64_t{LatencyHistogram::kBins} * 1000 + 123456);
  EXPECT_EQ(h->percentile_us(0.4), 1.0);
  EXPECT_EQ(h->percentile_us(0.6), 2.0);
  EXPECT_EQ(h->percentile_us(0.8), 3.0);
  EXPECT_EQ(h->percentile_us(1.0), static_cast<double>(LatencyHistogram::kBins));
  EXPECT_EQ(std::make_unique<LatencyHistogram>()->percentile_us(0.5), 0.0);
}

TEST(LatencyHistogram, MergeAddsBinsAndCountsAndKeepsTheLargerMaximum) {
  auto a = std::make_unique<LatencyHistogram>();
  auto b = std::make_unique<LatencyHistogram>();
  for (int i = 0; i < 10; ++i) a->add(10'500);  // 10 ticks of 10.5 us
  b->add(10'200);
  b->add(250'000);
  a->merge(*b);
  EXPECT_EQ(a->count(), 12u);
  EXPECT_EQ(a->bin(10), 11u);
  EXPECT_EQ(a->bin(250), 1u);
  EXPECT_EQ(a->max_ns(), 250'000);
  EXPECT_EQ(a->percentile_us(0.9), 11.0);
  EXPECT_EQ(a->percentile_us(1.0), 251.0);
  // The other way round the maximum is still the larger one; b is unchanged.
  EXPECT_EQ(b->count(), 2u);
  auto c = std::make_unique<LatencyHistogram>();
  c->add(3'000);
  b->merge(*c);
  EXPECT_EQ(b->max_ns(), 250'000);
  EXPECT_EQ(b->count(), 3u);
}

}  // namespace
}  // namespace i2a::control
