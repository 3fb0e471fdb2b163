// The imagined goal of a generated scene, in the form the goal stage reads.
//
// A real Imagine2Act episode has an image-editing model's picture of the goal
// and a single-image 3D reconstruction of its foreground (action object +
// anchor, in the reconstruction's normalised frame); the goal stage (goal/)
// poses that foreground on the anchor and registers the action object into
// it to get T_obj. Here the generator is replaced by the scene's goal
// configuration, optionally spoiled to stand in for an imperfect generator:
//
//   - pose noise: the imagined action object sits at the goal pose moved by
//     N(0, position_noise) in x and y and turned by N(0, yaw_noise) about z;
//   - colour jitter: every colour (cloud points and the imagined picture)
//     shifted per channel by up to +-colour_jitter, per point;
//   - missing: that fraction of the cloud's points and the picture's pixels
//     dropped.
//
// The "reconstruction" is the union of both objects' surface samples (the
// whole surface, as a reconstruction gives), coloured with the renderer's
// shading, expressed in the anchor's frame, centred on its box centre and
// divided by its largest extent (not metric, like the release's clouds). The
// anchor pose given to the goal stage is the true one (camera <- model);
// scale2, the release's per-task hand-tuned factor, is set per scene so that
// the release's bounding-box rule gives back the true scale (measured with
// goal::assemble_goal). The masks are the initial view's object ids. T_obj
// is then whatever the goal stage's registration finds: it is not read off
// the known poses.
#pragma once

#include <cstdint>
#include <string>

#include "common/status.h"
#include "goal/goal_stage.h"
#include "world/renderer.h"
#include "world/scene.h"

namespace i2a::world {

struct ImaginedGoalOptions {
  int policy_size = 128;        // goal stage output (the policy's image size)
  double position_noise = 0.0;  // metres (std)
  double yaw_noise = 0.0;       // radians (std)
  int colour_jitter = 0;        // 0..255
  double missing = 0.0;         // 0..0.9
  double cloud_spacing = 0.004; // metres between reconstruction points
  uint64_t seed = 0;            // perturbation draws
  int threads = 1;              // goal stage
};

struct ImaginedGoal {
  Scene imagined;               // the goal configuration as imagined
  RenderedView picture;         // its front-camera picture (the generator's image), perturbed
  goal::GoalInputs inputs;      // what the goal stage reads
  double true_scale = 0.0;      // metres per reconstruction unit
  Eigen::Isometry3d imagined_t_obj = Eigen::Isometry3d::Identity();  // the motion the imagined pose implies (origin convention)
};

// initial: the initial front view (any size; the goal stage reads it at that
// size and writes policy_size). renderer: of the picture's size.
Result<ImaginedGoal> make_imagined_goal(const Scene& scene, const RenderedView& initial, const Renderer& renderer,
                                        const ImaginedGoalOptions& options);

// The goal stage on the inputs, as `i2a goal` runs it.
Result<goal::GoalResult> estimate_goal(const ImaginedGoal& g, const ImaginedGoalOptions& options);

// Writes the inputs as `i2a goal` reads them into `dir` (created): rgb.png,
// depth.npy (float32 metres, m32), anchor_mask.png, action_mask.png,
// object_cloud.ply, anchor_pose.txt, extrinsic.txt, imagined_rgb.png and
// goal_command.txt (the exact command line, run from `dir`).
Status write_goal_inputs(const std::string& dir, const ImaginedGoal& g, const ImaginedGoalOptions& options);

std::string goal_command_line(const ImaginedGoal& g, const ImaginedGoalOptions& options, const std::string& out_dir);

}  // namespace i2a::world
