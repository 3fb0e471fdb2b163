#include "goal/colour_split.h"

#include <algorithm>

#include "goal/anchor_pose_estimation.h"
#include "goal/colour_histogram.h"
#include "goal/pixel_components.h"

namespace i2a::goal {

namespace {

ObjectProposal make_proposal(const ScenePoints& s, std::vector<size_t> pixels, const Plane& table) {
  ObjectProposal p;
  p.pixels = std::move(pixels);
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (size_t i : p.pixels) {
    centroid += s.world[i];
    p.height = std::max(p.height, table.signed_distance(s.world[i]));
  }
  p.centroid = centroid / static_cast<double>(std::max<size_t>(p.pixels.size(), 1));
  p.colour_split = true;
  return p;
}

}  // namespace

std::optional<ObjectProposal> split_by_colour(const ScenePoints& s, const ObjectProposal& proposal, const std::vector<Rgb8>& target_rgb,
                                              const Plane& table, const ColourSplitOptions& options) {
  std::vector<Rgb8> prop_rgb;
  prop_rgb.reserve(proposal.pixels.size());
  for (size_t i : proposal.pixels) prop_rgb.push_back(s.rgb[i]);
  // anchor_colored() with the roles swapped: the proposal's pixels whose
  // colours the target shows at least as often as the proposal does.
  const std::vector<uint8_t> alike = anchor_colored(target_rgb, prop_rgb, options.min_bin_fraction);
  std::vector<uint8_t> sel(s.valid.size(), 0);
  size_t n_alike = 0;
  for (size_t k = 0; k < proposal.pixels.size(); ++k) {
    sel[proposal.pixels[k]] = alike[k];
    n_alike += alike[k];
  }
  if (n_alike == proposal.pixels.size() || n_alike < options.min_pixels) return std::nullopt;
  std::vector<std::vector<size_t>> parts = pixel_components(s, sel, options.join_distance);
  size_t best = 0;
  for (size_t k = 1; k < parts.size(); ++k) {
    if (parts[k].size() > parts[best].size()) best = k;
  }
  if (parts.empty() || parts[best].size() < options.min_pixels) return std::nullopt;
  ObjectProposal out = make_proposal(s, parts[best], table);

  // Growing: the carrier is the rest of the proposal; its colour model
  // (smoothed histogram) says which colours are its own.
  std::vector<uint8_t> in_part(s.valid.size(), 0);
  for (size_t i : out.pixels) in_part[i] = 1;
  std::vector<Rgb8> carrier_rgb;
  for (size_t i : proposal.pixels) {
    if (!in_part[i]) carrier_rgb.push_back(s.rgb[i]);
  }
  const SmoothedHistogram carrier(carrier_rgb);
  std::vector<uint8_t> grow(s.valid.size(), 0);
  for (size_t i : proposal.pixels) grow[i] = in_part[i] || carrier.share(s.rgb[i]) < options.rare_in_carrier;
  std::vector<size_t> object;
  for (const std::vector<size_t>& comp : pixel_components(s, grow, options.join_distance)) {
    const bool touches = std::any_of(comp.begin(), comp.end(), [&](size_t i) { return in_part[i] != 0; });
    if (touches) object.insert(object.end(), comp.begin(), comp.end());
  }
  std::sort(object.begin(), object.end());
  if (object.size() > out.pixels.size()) out.object_pixels = std::move(object);
  return out;
}

}  // namespace i2a::goal
