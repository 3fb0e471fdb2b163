#include "goal/consistency_monitor.h"

#include <cmath>

#include "goal/json_writer.h"

namespace i2a::goal {
namespace {

double sigmoid(double x) { return 1.0 / (1.0 + std::exp(-x)); }

}  // namespace

ConsistencyMonitor::ConsistencyMonitor(const RigidTransform& t_obj, const Eigen::Vector3d& centroid, const ConsistencyConfig& config)
    : t_obj_(t_obj), centroid_(centroid), config_(config) {}

void ConsistencyMonitor::set_reference(RegistrationVerdict verdict, const std::vector<std::string>& reasons,
                                       const std::vector<RigidTransform>& alternatives) {
  verdict_ = verdict;
  reasons_ = reasons;
  alternatives_ = verdict == RegistrationVerdict::kConfident ? std::vector<RigidTransform>{} : alternatives;
}

RigidTransform ConsistencyMonitor::object_motion(const RigidTransform& grasp, const RigidTransform& now) const {
  const RigidTransform t_act = now * grasp.inverse();
  return to_centroid_convention(t_act, centroid_);
}

ChunkConsistency ConsistencyMonitor::check(int chunk, const RigidTransform& grasp, const RigidTransform& chunk_end) const {
  ChunkConsistency c;
  c.chunk = chunk;
  c.t_act = object_motion(grasp, chunk_end);
  c.theta = rotation_angle_between(c.t_act.R, t_obj_.R);
  c.distance = (c.t_act.t - t_obj_.t).norm();
  c.rotation_penalty = sigmoid(config_.k_rotation * (c.theta - config_.tau_rotation));
  c.translation_penalty = sigmoid(config_.k_translation * (c.distance - config_.tau_translation));
  c.exceeds_rotation = c.theta > config_.tau_rotation;
  c.exceeds_translation = c.distance > config_.tau_translation;
  c.disagrees = c.exceeds_rotation && c.exceeds_translation;
  if (c.exceeds_rotation || c.exceeds_translation) {
    for (size_t k = 0; k < alternatives_.size(); ++k) {
      if (rotation_angle_between(c.t_act.R, alternatives_[k].R) <= config_.tau_rotation &&
          (c.t_act.t - alternatives_[k].t).norm() <= config_.tau_translation) {
        c.matches_alternative = static_cast<int>(k);
        break;
      }
    }
  }
  return c;
}

ConsistencyReport monitor_chunks(const ConsistencyMonitor& monitor, const std::vector<std::vector<GripperWaypoint>>& chunks,
                                 const RigidTransform* grasp) {
  ConsistencyReport rep;
  rep.config = monitor.config();
  rep.t_obj_verdict = monitor.verdict();
  rep.t_obj_reasons = monitor.reasons();
  RigidTransform a_g;
  size_t first = 0;
  if (grasp != nullptr) {
    a_g = *grasp;
  } else {
    bool was_open = false, found = false;
    for (size_t c = 0; c < chunks.size() && !found; ++c) {
      for (const GripperWaypoint& w : chunks[c]) {
        if (w.openness >= 0.5) {
          was_open = true;
        } else if (was_open) {
          a_g = w.pose;
          rep.grasp_chunk = static_cast<int>(c);
          first = c + 1;
          found = true;
          break;
        }
      }
    }
    if (!found) return rep;
  }
  for (size_t c = first; c < chunks.size(); ++c) {
    if (chunks[c].empty()) continue;
    rep.chunks.push_back(monitor.check(static_cast<int>(c), a_g, chunks[c].back().pose));
    rep.disagreeing += rep.chunks.back().disagrees ? 1 : 0;
  }
  return rep;
}

std::string ConsistencyReport::to_json() const {
  JsonWriter j;
  j.begin_object();
  j.key("convention").value("T_act = a_t a_g^-1 in the centroid convention of T_obj: R_act = R_t R_g^T, p_act = T_act(c) - c");
  j.key("tau_rotation_rad").value(config.tau_rotation);
  j.key("tau_translation_m").value(config.tau_translation);
  j.key("k_rotation").value(config.k_rotation);
  j.key("k_translation").value(config.k_translation);
  j.key("t_obj_verdict").value(verdict_name(t_obj_verdict));
  j.key("t_obj_reasons").begin_array();
  for (const std::string& r : t_obj_reasons) j.value(r);
  j.end_array();
  j.key("grasp_chunk").value(grasp_chunk);
  j.key("disagreeing_chunks").value(disagreeing);
  j.key("chunks").begin_array();
  for (const ChunkConsistency& c : chunks) {
    j.begin_object();
    j.key("chunk").value(c.chunk);
    j.key("theta_rad").value(c.theta);
    j.key("distance_m").value(c.distance);
    j.key("rotation_penalty").value(c.rotation_penalty);
    j.key("translation_penalty").value(c.translation_penalty);
    j.key("exceeds_rotation").value(c.exceeds_rotation);
    j.key("exceeds_translation").value(c.exceeds_translation);
    j.key("disagrees").value(c.disagrees);
    j.key("matches_alternative").value(c.matches_alternative);
    j.end_object();
  }
  j.end_array();
  j.end_object();
  return j.str();
}

}  // namespace i2a::goal
