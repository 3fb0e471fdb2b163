// Separating an action object from the object it rests on (a knife on its
// cutting board, a roll on its holder) when the geometric proposal holds
// both: the part of the proposal whose colours the imagined action object
// shows at least as often as the proposal does is the object as the
// imagined goal shows it (what T_obj registers); the object itself is that
// part grown into the neighbouring pixels whose colours the carrier rarely
// shows (the knife's blade, hidden in the block in the imagined goal but
// silver on a brown board here), for the action mask and the centroid.
#pragma once

#include <optional>
#include <vector>

#include "goal/object_proposals.h"
#include "goal/point_cloud.h"
#include "goal/scene_points.h"
#include "goal/support_plane.h"

namespace i2a::goal {

struct ColourSplitOptions {
  double min_bin_fraction = 0.002;   // a colour the target shows less often than this is not the target's
  double rare_in_carrier = 0.03;     // growing: colours the carrier shows less often than this (smoothed bin share)
  double join_distance = 0.01;       // metres, pixel-grid components' 3D join
  size_t min_pixels = 25;            // smallest part worth registering
};

// The colour-selected part of `proposal` (its largest connected piece) and
// the whole object grown from it (`object_pixels`), or nothing when the
// proposal is all alike, holds too little alike, or the piece is too small.
std::optional<ObjectProposal> split_by_colour(const ScenePoints& scene, const ObjectProposal& proposal, const std::vector<Rgb8>& target_rgb,
                                              const Plane& table, const ColourSplitOptions& options);

}  // namespace i2a::goal
