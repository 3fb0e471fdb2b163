// i2a goal: the imagined-goal stage from files (goal/goal_stage.h).
//
// usage: i2a goal --rgb F --depth F --depth-encoding rlbench|mm16|m32
//                 --intrinsics fx,fy,cx,cy --extrinsic F --anchor-mask F
//                 [--action-mask F] --object-cloud F.ply [--anchor-pose F]
//                 [--anchor-pose-flip] --scale2 S --size N --out DIR
//                 [--chunks F.npy [--grasp-pose F]] [--threads N] [--seed N]
//                 [--far-plane M] [--no-depth-test]
// Writes goal_rgb.png, goal_xyz.npy, goal_cloud.ply, t_obj.txt and
// report.json into DIR, all or none. --chunks: predicted chunks (C, L, >=7:
// x y z qx qy qz qw [openness], world frame) checked by the consistency
// monitor; the result goes to report.json.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "common/npy.h"
#include "goal/consistency_monitor.h"
#include "goal/depth_image.h"
#include "goal/goal_outputs.h"
#include "goal/goal_stage.h"
#include "goal/mask_image.h"
#include "goal/matrix_text.h"
#include "goal/ply_io.h"
#include "tools/i2a/commands.h"

namespace i2a::cli {
namespace {

using namespace i2a::goal;

constexpr const char* kUsage =
    "usage: i2a goal --rgb F --depth F --depth-encoding rlbench|mm16|m32 --intrinsics fx,fy,cx,cy\n"
    "                --extrinsic F --anchor-mask F [--action-mask F] --object-cloud F.ply\n"
    "                [--anchor-pose F [--anchor-pose-flip]] --scale2 S --size N --out DIR\n"
    "                [--chunks F.npy [--grasp-pose F]] [--threads N] [--seed N] [--far-plane M] [--no-depth-test]\n";

int fail(const std::string& msg) {
  std::fprintf(stderr, "i2a goal: %s\n", msg.c_str());
  return 1;
}

int usage_error(const std::string& msg) {
  std::fprintf(stderr, "i2a goal: %s\n%s", msg.c_str(), kUsage);
  return 2;
}

bool parse_double(const std::string& s, double* v) {
  char* end = nullptr;
  *v = std::strtod(s.c_str(), &end);
  return !s.empty() && end == s.c_str() + s.size() && std::isfinite(*v);
}

bool parse_int(const std::string& s, long lo, long hi, int* v) {
  char* end = nullptr;
  const long x = std::strtol(s.c_str(), &end, 10);
  if (s.empty() || end != s.c_str() + s.size() || x < lo || x > hi) return false;
  *v = static_cast<int>(x);
  return true;
}

Result<std::vector<std::vector<GripperWaypoint>>> load_chunks(const std::string& path) {
  Result<NpyArray> arr = read_npy(path);
  if (!arr.is_ok()) return arr.status();
  const NpyArray& a = arr.value();
  if (a.shape.size() != 3 || a.shape[2] < 7) return Status::error("chunks '" + path + "': expected shape (C, L, >=7), got " + a.shape_string());
  Result<std::vector<float>> f = npy_as_f32(a, path);
  if (!f.is_ok()) return f.status();
  const std::vector<float>& v = f.value();
  std::vector<std::vector<GripperWaypoint>> chunks(static_cast<size_t>(a.shape[0]));
  const size_t L = static_cast<size_t>(a.shape[1]), D = static_cast<size_t>(a.shape[2]);
  for (size_t c = 0; c < chunks.size(); ++c) {
    for (size_t l = 0; l < L; ++l) {
      const float* p = &v[(c * L + l) * D];
      for (size_t k = 0; k < D; ++k) {
        if (!std::isfinite(p[k])) return Status::error("chunks '" + path + "': non-finite value in chunk " + std::to_string(c) + ", waypoint " + std::to_string(l));
      }
      const Eigen::Quaterniond q(p[6], p[3], p[4], p[5]);  // w, x, y, z from x y z w
      if (q.norm() < 1e-6) return Status::error("chunks '" + path + "': zero quaternion in chunk " + std::to_string(c) + ", waypoint " + std::to_string(l));
      GripperWaypoint w;
      w.pose.R = q.normalized().toRotationMatrix();
      w.pose.t = Eigen::Vector3d(p[0], p[1], p[2]);
      w.openness = D >= 8 ? static_cast<double>(p[7]) : 1.0;
      chunks[c].push_back(w);
    }
  }
  return chunks;
}

}  // namespace

int goal_main(int argc, char** argv) {
  std::map<std::string, std::string> opt;
  bool flip = false, no_depth_test = false;
  static const char* kValued[] = {"--rgb", "--depth", "--depth-encoding", "--intrinsics", "--extrinsic", "--anchor-mask",
                                  "--action-mask", "--object-cloud", "--anchor-pose", "--scale2", "--size", "--out",
                                  "--chunks", "--grasp-pose", "--threads", "--seed", "--far-plane"};
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    }
    if (a == "--anchor-pose-flip") {
      flip = true;
      continue;
    }
    if (a == "--no-depth-test") {
      no_depth_test = true;
      continue;
    }
    bool known = false;
    for (const char* k : kValued) known = known || a == k;
    if (!known) return usage_error("unknown argument '" + a + "'");
    if (i + 1 >= argc) return usage_error("missing value after " + a);
    if (opt.count(a)) return usage_error(a + " given twice");
    opt[a] = argv[++i];
  }
  for (const char* req : {"--rgb", "--depth", "--depth-encoding", "--intrinsics", "--extrinsic", "--anchor-mask", "--object-cloud", "--scale2", "--size", "--out"}) {
    if (!opt.count(req)) return usage_error(std::string("missing ") + req);
  }
  if (flip && !opt.count("--anchor-pose")) return usage_error("--anchor-pose-flip needs --anchor-pose");
  if (opt.count("--grasp-pose") && !opt.count("--chunks")) return usage_error("--grasp-pose needs --chunks");

  GoalInputs in;
  GoalOptions options;
  GoalProvenance prov;
  Result<DepthEncoding> enc = parse_depth_encoding(opt["--depth-encoding"]);
  if (!enc.is_ok()) return usage_error(enc.status().message());
  Result<Intrinsics> k = parse_intrinsics(opt["--intrinsics"]);
  if (!k.is_ok()) return usage_error(k.status().message());
  in.intrinsics = k.value();
  if (!parse_double(opt["--scale2"], &in.scale2) || !(in.scale2 > 0.0)) return usage_error("--scale2: expected a positive number, got '" + opt["--scale2"] + "'");
  if (!parse_int(opt["--size"], 8, 4096, &in.size)) return usage_error("--size: expected an integer in [8, 4096], got '" + opt["--size"] + "'");
  if (opt.count("--threads") && !parse_int(opt["--threads"], 1, 64, &options.threads)) return usage_error("--threads: expected 1..64");
  if (opt.count("--seed")) {
    int seed = 0;
    if (!parse_int(opt["--seed"], 0, 2147483647, &seed)) return usage_error("--seed: expected a non-negative integer");
    options.seed = static_cast<uint64_t>(seed);
  }
  in.far_plane = enc.value() == DepthEncoding::kRlbench ? kRlbenchFar : 0.0;
  if (opt.count("--far-plane") && !parse_double(opt["--far-plane"], &in.far_plane)) return usage_error("--far-plane: expected a number");
  options.depth_test = !no_depth_test;

  // Inputs, each checked with a message naming the file.
  in.rgb_bgr = cv::imread(opt["--rgb"], cv::IMREAD_COLOR);
  if (in.rgb_bgr.empty()) return fail("rgb '" + opt["--rgb"] + "': cannot read as an image");
  Result<cv::Mat> depth = load_depth(opt["--depth"], enc.value());
  if (!depth.is_ok()) return fail(depth.status().message());
  in.depth = depth.value();
  if (in.depth.size() != in.rgb_bgr.size()) {
    return fail("depth '" + opt["--depth"] + "' is " + std::to_string(in.depth.cols) + "x" + std::to_string(in.depth.rows) + " but rgb '" +
                opt["--rgb"] + "' is " + std::to_string(in.rgb_bgr.cols) + "x" + std::to_string(in.rgb_bgr.rows));
  }
  Result<Eigen::Matrix4d> ext = read_matrix4(opt["--extrinsic"]);
  if (!ext.is_ok()) return fail(ext.status().message());
  if (Status st = check_rigid(ext.value(), opt["--extrinsic"]); !st.is_ok()) return fail(st.message());
  in.camera_to_world = RigidTransform::from_matrix(ext.value());
  Result<MaskImage> anchor = load_mask(opt["--anchor-mask"], in.depth.cols, in.depth.rows, "anchor mask");
  if (!anchor.is_ok()) return fail(anchor.status().message());
  in.anchor_mask = anchor.value();
  if (opt.count("--action-mask")) {
    Result<MaskImage> action = load_mask(opt["--action-mask"], in.depth.cols, in.depth.rows, "action mask");
    if (!action.is_ok()) return fail(action.status().message());
    in.action_mask = action.value();
  }
  Result<PointCloud> cloud = read_ply(opt["--object-cloud"]);
  if (!cloud.is_ok()) return fail(cloud.status().message());
  in.object_cloud = std::move(cloud.value());
  if (opt.count("--anchor-pose")) {
    Result<Eigen::Matrix4d> pose = read_matrix4(opt["--anchor-pose"]);
    if (!pose.is_ok()) return fail(pose.status().message());
    if (Status st = check_rigid(pose.value(), opt["--anchor-pose"]); !st.is_ok()) return fail(st.message());
    Eigen::Matrix4d m = pose.value();
    // The release's utils/flip_pose.py: S = diag(-1, -1, 1, 1) for a pose
    // estimated with positive focal lengths.
    if (flip) m = Eigen::Vector4d(-1, -1, 1, 1).asDiagonal() * m;
    in.anchor_pose = RigidTransform::from_matrix(m);
  }
  std::optional<std::vector<std::vector<GripperWaypoint>>> chunks;
  std::optional<RigidTransform> grasp;
  if (opt.count("--chunks")) {
    auto c = load_chunks(opt["--chunks"]);
    if (!c.is_ok()) return fail(c.status().message());
    chunks = std::move(c.value());
    if (opt.count("--grasp-pose")) {
      Result<Eigen::Matrix4d> g = read_matrix4(opt["--grasp-pose"]);
      if (!g.is_ok()) return fail(g.status().message());
      if (Status st = check_rigid(g.value(), opt["--grasp-pose"]); !st.is_ok()) return fail(st.message());
      grasp = RigidTransform::from_matrix(g.value());
    }
  }

  Result<GoalResult> res = run_goal_stage(in, options);
  if (!res.is_ok()) return fail(res.status().message());
  const GoalResult& r = res.value();

  std::string consistency;
  if (chunks) {
    ConsistencyMonitor monitor(r.t_obj, r.initial_centroid);
    monitor.set_reference(r.t_obj_verdict, r.t_obj_reasons, r.t_obj_alternatives);
    const ConsistencyReport rep = monitor_chunks(monitor, *chunks, grasp ? &*grasp : nullptr);
    consistency = rep.to_json();
    if (rep.disagreeing > 0) {
      std::fprintf(stderr, "i2a goal: warning: %d chunk(s) after the grasp disagree with the imagined goal (both tolerances exceeded)%s\n", rep.disagreeing,
                   r.t_obj_verdict == RegistrationVerdict::kConfident ? "" : "; T_obj itself is not confident, the disagreement may be its own");
    }
  }
  prov.rgb = opt["--rgb"];
  prov.depth = opt["--depth"];
  prov.depth_encoding = opt["--depth-encoding"];
  prov.extrinsic = opt["--extrinsic"];
  prov.anchor_mask = opt["--anchor-mask"];
  prov.action_mask = opt.count("--action-mask") ? opt["--action-mask"] : "";
  prov.object_cloud = opt["--object-cloud"];
  prov.anchor_pose = opt.count("--anchor-pose") ? opt["--anchor-pose"] : "";
  prov.anchor_pose_flipped = flip;
  prov.intrinsics = {in.intrinsics.fx, in.intrinsics.fy, in.intrinsics.cx, in.intrinsics.cy};
  const std::string report = goal_report_json(in, r, prov, consistency);
  if (Status st = write_goal_outputs(opt["--out"], r, report); !st.is_ok()) return fail(st.message());

  if (r.t_obj_verdict != RegistrationVerdict::kConfident) {
    std::string why;
    for (const std::string& w : r.t_obj_reasons) why += (why.empty() ? "" : "; ") + w;
    std::fprintf(stderr, "i2a goal: warning: T_obj is %s: %s\n", verdict_name(r.t_obj_verdict), why.c_str());
  }
  std::printf("t_obj (centroid convention, world):\n%s", format_matrix4(r.t_obj.matrix()).c_str());
  std::printf("t_obj fit: inlier fraction %.3f, rmse %.4f m, overlap %.3f; verdict %s\n", r.t_obj_fit.fitness, r.t_obj_fit.rmse, r.t_obj_fit.overlap,
              verdict_name(r.t_obj_verdict));
  std::printf("estimated: %s%s%s\n", r.anchor_pose_given ? "" : "anchor_pose ", r.action_mask_given ? "" : "action_mask",
              (r.anchor_pose_given && r.action_mask_given) ? "nothing" : "");
  std::printf("wrote %s/{goal_rgb.png, goal_xyz.npy, goal_cloud.ply, t_obj.txt, report.json} (%.2f s)\n", opt["--out"].c_str(), r.seconds_total);
  return 0;
}

}  // namespace i2a::cli
