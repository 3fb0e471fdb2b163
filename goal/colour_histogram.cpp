#include "goal/colour_histogram.h"

#include <algorithm>

namespace i2a::goal {

SmoothedHistogram::SmoothedHistogram(const std::vector<Rgb8>& colors) : share_(4096, 0.0) {
  std::vector<double> h(4096, 0.0);
  for (const Rgb8& c : colors) h[static_cast<size_t>(colour_bin(c))] += 1.0;
  const double n = std::max<double>(1.0, static_cast<double>(colors.size()));
  for (int r = 0; r < 16; ++r)
    for (int g = 0; g < 16; ++g)
      for (int b = 0; b < 16; ++b) {
        double sum = 0.0;
        for (int dr = -1; dr <= 1; ++dr)
          for (int dg = -1; dg <= 1; ++dg)
            for (int db = -1; db <= 1; ++db) {
              const int R = r + dr, G = g + dg, B = b + db;
              if (R >= 0 && G >= 0 && B >= 0 && R < 16 && G < 16 && B < 16) sum += h[static_cast<size_t>(R * 256 + G * 16 + B)];
            }
        share_[static_cast<size_t>(r * 256 + g * 16 + b)] = sum / n;
      }
}

}  // namespace i2a::goal
