// The world the simulated Franka acts in: object poses, the gripper, grasping
// without a physics engine, and contact detection. Rules (docs/world.md):
//
//  1. Gripper. The opening (distance between the finger pads) moves towards
//     the commanded opening at `gripper_speed`.
//  2. Grasp. While closing, an object is between the fingers when the pad-to-
//     pad line through the TCP crosses it with both pads outside it. When the
//     closing fingers reach its chord along that line, they stop there, push
//     the object so that the chord is centred on the TCP (the coupled Franka
//     fingers centre what they grip) and the object is attached: from then on
//     it keeps its pose relative to the hand. Otherwise the grasp is
//     compliant (compliant_grasp.h): the first pad to touch pushes the object
//     along the closing axis (and turns a box onto the pads as a squeeze does)
//     until both pads touch, then it is attached centred; a push into another
//     object or off what it stands on, and the rule's other limits, are
//     recorded failures.
//  3. Release. When the fingers open past the held width (by 1 mm), the
//     object is released and settles: it drops straight down until its bottom
//     face meets the first surface below it (the table top, the top of an
//     object, a cup's inner floor), its orientation kept. Nothing tips or
//     slides. Landing on the floor (off the table) is a failure.
//  4. Contacts. Every step, the robot's bodies (the capsules of
//     robot/franka_collision_model.h except the hand capsule that stands in
//     for the open fingers, and the two finger boxes) are checked against
//     every object not held and the table top (link0 and link1, the base
//     mounted on the table, only against objects), and the held object against
//     every other object and the table top. Penetration deeper than
//     `contact_tolerance` is a contact, recorded as a failure with the step,
//     the body and the object; the arm is never stopped or passed through
//     silently: the failure stays in the record. Objects not held move only
//     when the closing pads push them (rule 2). The held object is not
//     checked against the robot.
//
// Checks use exact signed distances of the primitives (shapes.h) at the
// capsules' axis points (spaced a quarter radius apart) and at surface
// samples of the finger boxes and the objects (`sample_spacing` apart), so a
// penetration deeper than about a quarter sample spacing is found.
// create() allocates every buffer; step() allocates nothing.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "common/status.h"
#include "robot/franka_collision_model.h"
#include "robot/franka_kinematics.h"
#include "world/renderer.h"
#include "world/scene.h"

namespace i2a::world {

struct WorldOptions {
  double contact_tolerance = 0.001;  // metres of penetration tolerated (touching is not a contact)
  double sample_spacing = 0.004;     // metres between surface samples
  double gripper_speed = 0.1;        // m/s of opening change (the Franka Hand's maximum)
};

enum class FailureKind : uint8_t {
  kNone, kRobotObject, kRobotTable, kHeldObject, kHeldTable, kFellOffTable,
  // A grasp the compliant rule refused (compliant_grasp.h; `object` is the one
  // between the pads, `depth` the amount: radians or metres).
  kGraspTurnTooLarge, kGraspOnTop, kGraspBesideThePads, kGraspTooWide, kGraspHandTilted, kGraspPushTooFar,
  kGraspPushedIntoObject,  // `other` the object it would be pushed into, `depth` how far
  kGraspPushedOffSupport,  // centring it would push it off what it stands on
};

struct Failure {
  FailureKind kind = FailureKind::kNone;
  int64_t step = -1;
  int body = -1;     // robot::Body for robot contacts
  int object = -1;   // the object hit (or the held / fallen / grasped object)
  double depth = 0.0;
  int other = -1;    // kGraspPushedIntoObject: the object in the way
};
// A short name of the kind ("robot-object contact", "grasp: turned too far", ...): for counting outcomes.
const char* failure_kind_name(FailureKind kind);
std::string describe(const Failure& f);

enum class GraspEvent : uint8_t { kNone, kGrasped, kReleased };

// Smallest distance between the arm's capsules (the same set the contact
// check uses) and the objects other than `skip_object`, for link frames in
// the world frame; negative when they overlap. Planning only (allocation-free
// but not cheap).
double arm_clearance(const Scene& scene, const robot::LinkFrames& frames, int skip_object);

class WorldSim {
 public:
  static Result<WorldSim> create(const Scene& scene, const robot::JointVector& q, double opening, const WorldOptions& options = {});

  // One step of length dt seconds: the arm is at q (what the robot measured),
  // the gripper is commanded to `target_opening` (0 .. 0.08).
  GraspEvent step(const robot::JointVector& q, double target_opening, double dt);

  const Scene& scene() const { return scene_; }
  int held() const { return held_; }
  double opening() const { return opening_; }
  bool gripper_moving() const { return moving_; }
  const robot::JointVector& q() const { return q_; }
  const robot::LinkFrames& frames() const { return frames_; }  // world frame
  Eigen::Isometry3d tcp() const { return frames_.tcp; }
  RobotDrawing drawing() const;

  const Failure& first_failure() const { return first_failure_; }
  int64_t contact_steps() const { return contact_steps_; }
  int last_support() const { return last_support_; }  // after a release: object index, kTableId or kFloorId
  int64_t steps() const { return step_; }

 private:
  void update_kinematics(const robot::JointVector& q);
  void update_gripper(double target, double dt, GraspEvent* event);
  struct ExactGrasp {
    double chord = 0.0;  // the pads' chord through the TCP
    double mid = 0.0;    // its middle along the hand's y from the TCP
  };
  std::optional<ExactGrasp> exact_grasp(int o, double new_opening) const;
  bool try_grasp(double new_opening);
  double deepest_overlap(int o, const Eigen::Isometry3d& pose, int* other);
  bool supported(int o, const Eigen::Isometry3d& pose) const;
  void release();
  void check_contacts();
  void record(FailureKind kind, int body, int object, double depth, int other = -1);

  Scene scene_;
  WorldOptions options_;
  robot::JointVector q_{};
  robot::LinkFrames frames_;
  robot::BodyPoses bodies_;  // world
  double opening_ = 0.08;
  bool moving_ = false;
  int held_ = -1;
  double held_width_ = 0.0;
  Eigen::Isometry3d held_in_hand_ = Eigen::Isometry3d::Identity();
  std::array<double, kMaxObjects> pushed_{};   // metres each object was pushed in this close
  std::array<bool, kMaxObjects> refused_{};    // a grasp failure in this close: not attached by either rule
  std::array<std::vector<Eigen::Vector3d>, kMaxObjects> samples_;  // local
  std::array<std::vector<Eigen::Vector3d>, kMaxObjects> bottoms_;  // local
  std::array<std::vector<Eigen::Vector3d>, 2> finger_samples_;     // finger frame
  std::vector<Eigen::Vector3d> scratch_;                             // world samples of the held object
  Failure first_failure_;
  int64_t contact_steps_ = 0;
  bool contact_this_step_ = false;
  int last_support_ = kNothing;
  int64_t step_ = 0;
};

}  // namespace i2a::world
