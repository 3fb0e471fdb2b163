#include "goal/pixel_components.h"

#include <algorithm>

namespace i2a::goal {

std::vector<std::vector<size_t>> pixel_components(const ScenePoints& scene, const std::vector<uint8_t>& selected, double join_distance) {
  std::vector<std::vector<size_t>> out;
  const int w = scene.width, h = scene.height;
  std::vector<uint8_t> seen(selected.size(), 0);
  std::vector<size_t> stack;
  const double join2 = join_distance * join_distance;
  for (size_t seed = 0; seed < selected.size(); ++seed) {
    if (!selected[seed] || seen[seed]) continue;
    std::vector<size_t> comp;
    stack.assign(1, seed);
    seen[seed] = 1;
    while (!stack.empty()) {
      const size_t i = stack.back();
      stack.pop_back();
      comp.push_back(i);
      const int u = static_cast<int>(i % static_cast<size_t>(w)), v = static_cast<int>(i / static_cast<size_t>(w));
      const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
      for (int k = 0; k < 4; ++k) {
        const int uu = u + du[k], vv = v + dv[k];
        if (uu < 0 || vv < 0 || uu >= w || vv >= h) continue;
        const size_t j = scene.index(uu, vv);
        if (!selected[j] || seen[j]) continue;
        if ((scene.world[j] - scene.world[i]).squaredNorm() > join2) continue;
        seen[j] = 1;
        stack.push_back(j);
      }
    }
    std::sort(comp.begin(), comp.end());
    out.push_back(std::move(comp));
  }
  return out;
}

}  // namespace i2a::goal
