#include "safety/scene.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <unordered_map>
#include <unordered_set>

#include <fcl/geometry/octree/octree.h>
#include <fcl/geometry/shape/halfspace.h>
#include <octomap/OcTree.h>

#include "robot/arm_kinematics.h"
#include "robot/franka_collision_model.h"
#include "robot/franka_model.h"

namespace i2a::safety {
namespace {

double segment_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (p - (a + t * ab)).norm();
}

// Integer voxel key for hashing (the held-object flood fill and given masks).
struct VoxelKey {
  int64_t x, y, z;
  bool operator==(const VoxelKey&) const = default;
};
struct VoxelHash {
  size_t operator()(const VoxelKey& k) const {
    return static_cast<size_t>((k.x * 73856093) ^ (k.y * 19349663) ^ (k.z * 83492791));
  }
};
VoxelKey voxel_of(const Eigen::Vector3d& p, double size) {
  return {static_cast<int64_t>(std::floor(p.x() / size)), static_cast<int64_t>(std::floor(p.y() / size)),
          static_cast<int64_t>(std::floor(p.z() / size))};
}

// Indices of `candidates` connected (chains of points closer than `link`) to
// a point inside the gap between the fingers.
std::vector<size_t> flood_from_fingers(const std::vector<Eigen::Vector3d>& pts, const std::vector<size_t>& candidates,
                                       const Eigen::Isometry3d& hand, double opening, const SceneOptions& o) {
  const Eigen::Isometry3d to_hand = hand.inverse();
  const Eigen::Vector3d tcp = hand * Eigen::Vector3d(0, 0, robot::kTcpOffset);
  std::unordered_map<VoxelKey, std::vector<size_t>, VoxelHash> grid;
  std::vector<size_t> seeds;
  for (size_t idx : candidates) {
    const Eigen::Vector3d& p = pts[idx];
    if ((p - tcp).norm() > o.held_search_radius) continue;
    grid[voxel_of(p, o.held_link_distance)].push_back(idx);
    const Eigen::Vector3d h = to_hand * p;
    // The gap between the finger pads: finger width in x, the opening in y,
    // the finger length in z (plus a voxel of tolerance everywhere).
    const double tol = o.resolution;
    if (std::abs(h.x()) <= 0.011 + tol && std::abs(h.y()) <= 0.5 * opening + tol &&
        h.z() >= robot::kFingerJointZ - tol && h.z() <= robot::kFingerJointZ + 0.0545 + tol) {
      seeds.push_back(idx);
    }
  }
  std::unordered_set<size_t> taken(seeds.begin(), seeds.end());
  std::vector<size_t> frontier = seeds;
  const double link2 = o.held_link_distance * o.held_link_distance;
  while (!frontier.empty()) {
    const size_t idx = frontier.back();
    frontier.pop_back();
    const VoxelKey k = voxel_of(pts[idx], o.held_link_distance);
    for (int64_t dx = -1; dx <= 1; ++dx) {
      for (int64_t dy = -1; dy <= 1; ++dy) {
        for (int64_t dz = -1; dz <= 1; ++dz) {
          auto it = grid.find({k.x + dx, k.y + dy, k.z + dz});
          if (it == grid.end()) continue;
          for (size_t other : it->second) {
            if (taken.count(other) != 0) continue;
            if ((pts[other] - pts[idx]).squaredNorm() > link2) continue;
            taken.insert(other);
            frontier.push_back(other);
          }
        }
      }
    }
  }
  std::vector<size_t> out(taken.begin(), taken.end());
  std::sort(out.begin(), out.end());
  return out;
}

std::shared_ptr<fcl::CollisionObjectd> halfspace(const Eigen::Vector3d& n, double d) {
  // FCL's half-space is solid where n . x <= d.
  auto object = std::make_shared<fcl::CollisionObjectd>(std::make_shared<fcl::Halfspaced>(n, d),
                                                        Eigen::Isometry3d::Identity());
  object->computeAABB();
  return object;
}

}  // namespace

Eigen::Isometry3d base_from_xyz_yaw(double x, double y, double z, double yaw) {
  Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
  base.translation() = Eigen::Vector3d(x, y, z);
  base.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return base;
}

Eigen::Isometry3d rlbench_default_base() { return base_from_xyz_yaw(-0.30, 0.0, 0.752, 0.0); }

bool inside_robot(const robot::BodyPoses& poses, const Eigen::Vector3d& p, double margin) {
  for (const robot::Capsule& c : robot::arm_capsules()) {
    const Eigen::Isometry3d& pose = poses[static_cast<int>(c.body)];
    if (segment_distance(p, pose * c.a, pose * c.b) <= c.radius + margin) return true;
  }
  for (const robot::FingerBox& box : robot::finger_boxes()) {
    const Eigen::Vector3d local = poses[static_cast<int>(box.body)].inverse() * p - box.center;
    if ((local.cwiseAbs() - box.half_extent).maxCoeff() <= margin) return true;
  }
  return false;
}

bool inside_chain(const robot::SerialChain& chain, const robot::LinkFrames& frames, const Eigen::Vector3d& p,
                  double margin) {
  for (size_t link = 0; link < static_cast<size_t>(robot::kArmDof); ++link) {
    const Eigen::Vector3d local = frames.link[link + 1].inverse() * p;
    for (size_t k = 0; k < chain.sphere_count[link] && k < robot::kMaxLinkSpheres; ++k) {
      const robot::LinkSphere& sphere = chain.spheres[link][k];
      const Eigen::Vector3d c(sphere.center[0], sphere.center[1], sphere.center[2]);
      if ((local - c).norm() <= sphere.radius + margin) return true;
    }
  }
  return false;
}

std::shared_ptr<fcl::CollisionObjectd> octree_object(std::shared_ptr<octomap::OcTree> tree) {
  auto geometry = std::make_shared<fcl::OcTreed>(std::shared_ptr<const octomap::OcTree>(tree));
  auto object = std::make_shared<fcl::CollisionObjectd>(geometry, Eigen::Isometry3d::Identity());
  object->computeAABB();
  return object;
}

std::shared_ptr<octomap::OcTree> build_octree(std::span<const Eigen::Vector3d> points, double resolution, int dilate) {
  auto tree = std::make_shared<octomap::OcTree>(resolution);
  const float occupied = tree->getClampingThresMaxLog();
  // Distinct leaf keys first (a 5 mm leaf holds several points of a dense
  // cloud), sorted in Morton order so that consecutive inserts share most
  // of their path from the root.
  std::vector<uint64_t> codes;
  codes.reserve(points.size());
  auto morton = [](octomap::OcTreeKey k) {
    uint64_t code = 0;
    for (int bit = 15; bit >= 0; --bit) {
      for (int axis = 0; axis < 3; ++axis) code = (code << 1) | ((k[axis] >> bit) & 1u);
    }
    return code;
  };
  for (const Eigen::Vector3d& p : points) {
    octomap::OcTreeKey key;
    if (!tree->coordToKeyChecked(octomap::point3d(static_cast<float>(p.x()), static_cast<float>(p.y()),
                                                  static_cast<float>(p.z())),
                                 key)) {
      continue;
    }
    for (int dx = -dilate; dx <= dilate; ++dx) {
      for (int dy = -dilate; dy <= dilate; ++dy) {
        for (int dz = -dilate; dz <= dilate; ++dz) {
          octomap::OcTreeKey k = key;
          k[0] = static_cast<octomap::key_type>(k[0] + dx);
          k[1] = static_cast<octomap::key_type>(k[1] + dy);
          k[2] = static_cast<octomap::key_type>(k[2] + dz);
          codes.push_back(morton(k));
        }
      }
    }
  }
  std::sort(codes.begin(), codes.end());
  codes.erase(std::unique(codes.begin(), codes.end()), codes.end());
  for (uint64_t code : codes) {
    octomap::OcTreeKey k;
    k[0] = k[1] = k[2] = 0;
    for (int bit = 15; bit >= 0; --bit) {
      for (int axis = 0; axis < 3; ++axis) {
        k[axis] = static_cast<octomap::key_type>(k[axis] | (((code >> (3 * bit + (2 - axis))) & 1u) << bit));
      }
    }
    tree->setNodeValue(k, occupied, true);  // lazy: inner nodes once at the end
  }
  tree->updateInnerOccupancy();
  return tree;
}

const char* Scene::wall_name(int i) {
  static constexpr const char* kNames[6] = {"x_min", "x_max", "y_min", "y_max", "z_min", "z_max"};
  return (i >= 0 && i < 6) ? kNames[i] : "wall";
}

Result<Scene> Scene::build(std::span<const Eigen::Vector3d> points, const robot::JointVector& q0, double opening0,
                           const SceneOptions& options, std::span<const Eigen::Vector3d> held_points) {
  if (!(options.resolution > 0.0005 && options.resolution < 1.0)) {
    return Status::error("scene: resolution must lie in (0.0005, 1) m, got " + std::to_string(options.resolution));
  }
  for (double v : q0) {
    if (!std::isfinite(v)) return Status::error("scene: the start joint state q0 is not finite");
  }
  if (!std::isfinite(opening0)) return Status::error("scene: the start gripper opening is not finite");
  if (options.workspace) {
    for (int a = 0; a < 3; ++a) {
      if (!(options.workspace->min[a] < options.workspace->max[a])) {
        return Status::error(std::string("scene: workspace min must be below max on axis ") + "xyz"[a]);
      }
    }
  }
  if (options.held == HeldObjectSource::kGiven && held_points.empty()) {
    return Status::error("scene: a given held object needs at least one point");
  }
  Scene s;
  s.options_ = options;
  s.stats_.input_points = points.size();
  const bool chain = options.arm.kinematics == robot::ArmKinematics::kSerialChain;
  const robot::LinkFrames frames = robot::arm_forward_kinematics(options.arm, q0, options.base);
  const robot::BodyPoses poses = robot::body_poses(frames, opening0);
  auto inside_arm = [&](const Eigen::Vector3d& p, double margin) {
    return chain ? inside_chain(options.arm.chain, frames, p, margin) : inside_robot(poses, p, margin);
  };

  // Table first; then the held object among the points outside the robot's
  // own volumes (the object touches the fingers, so the wider robot filter
  // comes after it); then the robot filter on what is left.
  std::vector<Eigen::Vector3d> kept;
  kept.reserve(points.size());
  for (const Eigen::Vector3d& p : points) {
    if (!p.allFinite()) {
      ++s.stats_.non_finite;
    } else if (options.table && p.z() <= options.table_z + options.table_band) {
      ++s.stats_.table;
    } else {
      kept.push_back(p);
    }
  }

  std::vector<uint8_t> is_held(kept.size(), 0);
  std::vector<Eigen::Vector3d> held_world;
  if (options.held == HeldObjectSource::kGiven) {
    std::unordered_set<VoxelKey, VoxelHash> mask;
    for (const Eigen::Vector3d& p : held_points) {
      if (!p.allFinite()) return Status::error("scene: the held object's cloud has a non-finite point");
      mask.insert(voxel_of(p, options.resolution));
      held_world.push_back(p);
    }
    for (size_t i = 0; i < kept.size(); ++i) {
      const VoxelKey k = voxel_of(kept[i], options.resolution);
      bool near = false;
      for (int64_t dx = -1; dx <= 1 && !near; ++dx)
        for (int64_t dy = -1; dy <= 1 && !near; ++dy)
          for (int64_t dz = -1; dz <= 1 && !near; ++dz) near = mask.count({k.x + dx, k.y + dy, k.z + dz}) != 0;
      if (near) is_held[i] = 1;
    }
  } else if (options.held == HeldObjectSource::kBetweenFingers && opening0 < options.gripper_closed_below && !chain) {
    std::vector<size_t> outside_robot;
    for (size_t i = 0; i < kept.size(); ++i) {
      if (!inside_arm(kept[i], 0.0)) outside_robot.push_back(i);
    }
    for (size_t i : flood_from_fingers(kept, outside_robot, frames.hand, opening0, options)) {
      is_held[i] = 1;
      held_world.push_back(kept[i]);
    }
  }
  for (size_t i = 0; i < kept.size(); ++i) {
    if (is_held[i]) {
      ++s.stats_.held;
    } else if (inside_arm(kept[i], options.robot_filter_margin)) {
      ++s.stats_.robot;
    } else {
      s.obstacle_points_.push_back(kept[i]);
    }
  }
  s.stats_.obstacle = s.obstacle_points_.size();

  if (!s.obstacle_points_.empty()) {
    s.tree_ = build_octree(s.obstacle_points_, options.resolution);
    s.stats_.occupied_leaves = s.tree_->getNumLeafNodes();
    s.octree_ = octree_object(s.tree_);
  }
  if (options.table) s.table_ = halfspace(Eigen::Vector3d::UnitZ(), options.table_z);
  if (options.workspace) {
    const WorkspaceBox& w = *options.workspace;
    for (int a = 0; a < 3; ++a) {
      const Eigen::Vector3d e = Eigen::Vector3d::Unit(a);
      s.walls_.push_back(halfspace(e, w.min[a]));     // solid where x_a <= min
      s.walls_.push_back(halfspace(-e, -w.max[a]));   // solid where x_a >= max
    }
  }
  if (!held_world.empty()) {
    const Eigen::Isometry3d to_hand = frames.hand.inverse();
    s.held_in_hand_.reserve(held_world.size());
    for (const Eigen::Vector3d& p : held_world) s.held_in_hand_.push_back(to_hand * p);
  }
  return s;
}

}  // namespace i2a::safety
