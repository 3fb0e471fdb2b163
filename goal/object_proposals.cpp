#include "goal/object_proposals.h"

#include <algorithm>
#include <cmath>
#include <memory>

#include <opencv2/imgproc.hpp>

#include "goal/kd_tree.h"
#include "goal/pixel_components.h"

namespace i2a::goal {

ProposalResult propose_objects(const ScenePoints& scene, const Plane& table, const cv::Mat& anchor_mask, const ProposalOptions& options) {
  ProposalResult res;
  const int w = scene.width, h = scene.height;
  cv::Mat anchor_dilated;
  const int m = std::max(0, options.anchor_margin);
  cv::dilate(anchor_mask, anchor_dilated, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * m + 1, 2 * m + 1)));
  std::vector<uint8_t> above(scene.valid.size(), 0);
  for (int v = 0; v < h; ++v) {
    const uint8_t* a = anchor_dilated.ptr<uint8_t>(v);
    for (int u = 0; u < w; ++u) {
      const size_t i = scene.index(u, v);
      if (!scene.valid[i] || scene.far[i]) continue;
      const double d = table.signed_distance(scene.world[i]);
      if (d < options.min_height || d > options.max_height) continue;
      if (!a[u]) above[i] = 1;
    }
  }
  const size_t min_pixels = static_cast<size_t>(std::max(1.0, options.min_pixels_at_256 * (static_cast<double>(w) * h) / (256.0 * 256.0)));
  // Components split by self-occlusion (a cup's rim in front of its inside)
  // are merged when they come within merge_distance of each other.
  std::vector<std::vector<size_t>> comps = pixel_components(scene, above, options.join_distance);
  if (options.merge_distance > 0.0 && comps.size() > 1) {
    std::vector<size_t> parent(comps.size());
    for (size_t i = 0; i < parent.size(); ++i) parent[i] = i;
    const auto find = [&parent](size_t i) {
      while (parent[i] != i) i = parent[i] = parent[parent[i]];
      return i;
    };
    std::vector<std::unique_ptr<KdTree>> trees(comps.size());
    std::vector<std::vector<Eigen::Vector3d>> pts(comps.size());
    for (size_t c = 0; c < comps.size(); ++c) {
      for (size_t k : stride_subsample(comps[c].size(), 3000)) pts[c].push_back(scene.world[comps[c][k]]);
      trees[c] = std::make_unique<KdTree>(pts[c]);
    }
    const double m2 = options.merge_distance * options.merge_distance;
    for (size_t a = 0; a < comps.size(); ++a) {
      for (size_t b = a + 1; b < comps.size(); ++b) {
        if (find(a) == find(b)) continue;
        const size_t small = pts[a].size() <= pts[b].size() ? a : b, big = small == a ? b : a;
        for (const Eigen::Vector3d& q : pts[small]) {
          size_t idx;
          double d2;
          trees[big]->nearest(q, &idx, &d2);
          if (d2 < m2) {
            parent[find(a)] = find(b);
            break;
          }
        }
      }
    }
    std::vector<std::vector<size_t>> merged(comps.size());
    for (size_t c = 0; c < comps.size(); ++c) {
      std::vector<size_t>& dst = merged[find(c)];
      dst.insert(dst.end(), comps[c].begin(), comps[c].end());
    }
    comps.clear();
    for (std::vector<size_t>& group : merged) {
      if (group.empty()) continue;
      std::sort(group.begin(), group.end());
      comps.push_back(std::move(group));
    }
    std::sort(comps.begin(), comps.end(), [](const std::vector<size_t>& x, const std::vector<size_t>& y) { return x.front() < y.front(); });
  }
  std::vector<ObjectProposal> kept;
  std::vector<Eigen::Vector3d> robot;
  for (std::vector<size_t>& comp : comps) {
    ObjectProposal p;
    p.pixels = std::move(comp);
    if (p.pixels.size() < min_pixels) {
      ++res.rejected_small;
      continue;
    }
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (size_t i : p.pixels) {
      c += scene.world[i];
      p.height = std::max(p.height, table.signed_distance(scene.world[i]));
      if (i < static_cast<size_t>(w)) p.touches_top = true;
    }
    p.centroid = c / static_cast<double>(p.pixels.size());
    if (p.touches_top || p.height > options.robot_height) {
      ++res.rejected_robot;
      for (size_t k : stride_subsample(p.pixels.size(), 20000)) robot.push_back(scene.world[p.pixels[k]]);
      continue;
    }
    kept.push_back(std::move(p));
  }
  // Pieces of the arm cut off by occlusion lie next to the arm.
  std::unique_ptr<KdTree> robot_tree = robot.empty() ? nullptr : std::make_unique<KdTree>(robot);
  const double margin2 = options.robot_margin * options.robot_margin;
  for (ObjectProposal& p : kept) {
    bool near_robot = false;
    if (robot_tree) {
      for (size_t k : stride_subsample(p.pixels.size(), 2000)) {
        size_t idx;
        double d2;
        robot_tree->nearest(scene.world[p.pixels[k]], &idx, &d2);
        if (d2 < margin2) {
          near_robot = true;
          break;
        }
      }
    }
    if (near_robot) {
      ++res.rejected_robot;
      continue;
    }
    res.candidates.push_back(std::move(p));
  }
  std::stable_sort(res.candidates.begin(), res.candidates.end(),
                   [](const ObjectProposal& a, const ObjectProposal& b) { return a.pixels.size() > b.pixels.size(); });
  return res;
}

cv::Mat proposal_mask(const ScenePoints& scene, const ObjectProposal& p) {
  cv::Mat m = cv::Mat::zeros(scene.height, scene.width, CV_8UC1);
  for (size_t i : p.pixels) m.data[i] = 1;
  return m;
}

}  // namespace i2a::goal
