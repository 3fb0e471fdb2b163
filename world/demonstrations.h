// Demonstrations on disk: the scripted expert's episodes in the layout the
// training code reads (docs/world.md "Demonstrations"). Per episode, per
// keyframe k = 0..5 (the state before keypose k): the front camera's RGB and
// world xyz at the policy's size, the next keypose (k's), the current gripper
// state, the dense trajectory to the next keypose; per episode: the imagined
// goal's RGB and xyz from the goal stage, T_obj from the goal stage, the
// instruction id; and the goal stage's input files (goal_inputs/) so that
// `i2a goal` reproduces them. ../shared/docs/imagine2act-training.md
// section 2.1 lists what the official packaging holds; the mapping is in
// docs/world.md.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "common/status.h"
#include "world/expert.h"
#include "world/imagined_goal.h"
#include "world/renderer.h"

namespace i2a::world {

struct DemonstrationOptions {
  uint64_t seed = 0;
  int episodes = 10;
  uint64_t first_index = 0;
  int image_size = 128;        // policy images (front and goal)
  int goal_view_size = 256;    // the initial view the goal stage reads
  bool known_t_obj = false;    // true: T_obj from the known poses, the goal stage skipped
  ImaginedGoalOptions goal;    // perturbations; policy_size is set from image_size
  GeneratorOptions generator;
  ExpertOptions expert;
  ExecutionOptions execution;
};

struct EpisodeSummary {
  uint64_t index = 0;
  bool written = false;        // an expert success, on disk
  std::string error;           // why not
  TaskFamily family = TaskFamily::kOnTop;
  PoseError final_error;
  PoseError t_obj_error;       // the goal stage's T_obj applied to the object, against its goal
  double seconds = 0.0;
};

// One episode into `dir` (created). Renderers: of image_size and goal_view_size.
Result<EpisodeSummary> write_episode(const std::string& dir, uint64_t index, const DemonstrationOptions& options, const Renderer& policy_view,
                                     const Renderer& goal_view);

// options.episodes episodes (indices first_index...) into root/episodes/NNNNNN,
// root/instructions.npy and root/dataset.json; progress(i, summary) after each.
Status write_demonstrations(const std::string& root, const DemonstrationOptions& options,
                            const std::function<void(int, const EpisodeSummary&)>& progress);

}  // namespace i2a::world
