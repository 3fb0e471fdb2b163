// A colour model for telling objects apart by colour: a 16x16x16 RGB
// histogram, each bin smoothed over its 27-bin neighbourhood (lighting
// differs between the photo and the imagined image), as a share of the set.
#pragma once

#include <vector>

#include "goal/point_cloud.h"

namespace i2a::goal {

inline int colour_bin(const Rgb8& c) { return (c[0] >> 4) * 256 + (c[1] >> 4) * 16 + (c[2] >> 4); }

class SmoothedHistogram {
 public:
  explicit SmoothedHistogram(const std::vector<Rgb8>& colors);
  // Share of the set's colours in c's bin and its neighbours (0..1).
  double share(const Rgb8& c) const { return share_[static_cast<size_t>(colour_bin(c))]; }
  double share_of_bin(int bin) const { return share_[static_cast<size_t>(bin)]; }

 private:
  std::vector<double> share_;
};

}  // namespace i2a::goal
