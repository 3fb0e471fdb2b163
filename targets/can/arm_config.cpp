#include "targets/can/arm_config.h"

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <vector>

namespace i2a::can {
namespace {

constexpr std::string_view kFormat = "i2a-can-arm 1";

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

bool parse_double(std::string_view s, double* out) {
  s = trim(s);
  if (s.empty()) return false;
  if (s.front() == '+') s.remove_prefix(1);
  const auto r = std::from_chars(s.data(), s.data() + s.size(), *out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size() && std::isfinite(*out);
}

bool parse_uint(std::string_view s, uint64_t* out) {
  s = trim(s);
  int base = 10;
  if (s.size() > 2 && s[0] == '0' && (s[1] == 'x' || s[1] == 'X')) {
    s.remove_prefix(2);
    base = 16;
  }
  if (s.empty()) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), *out, base);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

template <size_t N>
bool parse_doubles(std::string_view s, std::array<double, N>* out) {
  s = trim(s);
  for (size_t i = 0; i < N; ++i) {
    const size_t start = s.find_first_not_of(" \t");
    if (start == std::string_view::npos) return false;
    s.remove_prefix(start);
    const size_t end = s.find_first_of(" \t");
    if (!parse_double(s.substr(0, end), &(*out)[i])) return false;
    s = end == std::string_view::npos ? std::string_view() : s.substr(end);
  }
  return trim(s).empty();
}

std::string model_names() {
  std::string names;
  for (const MotorModel& m : motor_models()) names += (names.empty() ? "" : ", ") + std::string(m.name);
  return names;
}

enum class Section { kTop, kArm, kBus, kJoint, kGripper };

// Defaults of max_acceleration / max_jerk (arm_config.h).
constexpr double kDefaultAccelerationPerVelocity = 2.0;  // 1/s: full speed in 0.5 s
constexpr double kDefaultJerkPerAcceleration = 20.0;     // 1/s: full acceleration in 50 ms

struct MotorSeen {
  bool model = false, send_id = false, recv_id = false, min = false, max = false;
  bool max_velocity = false, max_torque = false, max_acceleration = false, max_jerk = false;
};

class Parser {
 public:
  explicit Parser(const std::string& source) : source_(source) {}

  Result<ArmConfig> run(std::string_view text) {
    size_t line_start = 0;
    while (line_start <= text.size()) {
      ++line_;
      size_t end = text.find('\n', line_start);
      if (end == std::string_view::npos) end = text.size();
      std::string_view line = text.substr(line_start, end - line_start);
      line_start = end + 1;
      const size_t hash = line.find('#');
      if (hash != std::string_view::npos) line = line.substr(0, hash);
      line = trim(line);
      if (line.empty()) continue;
      Status s = line.front() == '[' ? section(line) : key_value(line);
      if (!s.is_ok()) return s;
      if (end == text.size()) break;
    }
    I2A_RETURN_IF_ERROR(finish());
    return config_;
  }

 private:
  Status err(const std::string& what) const {
    return Status::error("arm config '" + source_ + "': line " + std::to_string(line_) + ": " + what);
  }
  Status err_final(const std::string& what) const {
    return Status::error("arm config '" + source_ + "': " + what);
  }
  std::string where() const {
    switch (section_) {
      case Section::kTop: return "";
      case Section::kArm: return "[arm] ";
      case Section::kBus: return "[bus] ";
      case Section::kJoint: return "[joint " + std::to_string(joint_ + 1) + "] ";
      case Section::kGripper: return "[gripper] ";
    }
    return "";
  }

  Status section(std::string_view line) {
    if (line.back() != ']') return err("expected a section header like [joint 1], got '" + std::string(line) + "'");
    if (!format_seen_) return err("the first setting must be 'format = " + std::string(kFormat) + "'");
    const std::string_view name = trim(line.substr(1, line.size() - 2));
    seen_keys_.clear();
    if (name == "arm" || name == "bus" || name == "gripper") {
      const Section s = name == "arm" ? Section::kArm : name == "bus" ? Section::kBus : Section::kGripper;
      if ((s == Section::kArm && arm_seen_) || (s == Section::kBus && bus_seen_) ||
          (s == Section::kGripper && config_.gripper.present)) {
        return err("section [" + std::string(name) + "] appears twice");
      }
      section_ = s;
      if (s == Section::kArm) arm_seen_ = true;
      if (s == Section::kBus) bus_seen_ = true;
      if (s == Section::kGripper) config_.gripper.present = true;
      return Status::ok();
    }
    if (name.substr(0, 6) == "joint ") {
      uint64_t n = 0;
      if (!parse_uint(name.substr(6), &n) || n == 0 || n > kMaxCanJoints) {
        return err("joint number in [" + std::string(name) + "]: expected 1 to " + std::to_string(kMaxCanJoints));
      }
      if (n != config_.joint_count + 1) {
        return err("[" + std::string(name) + "]: expected [joint " + std::to_string(config_.joint_count + 1) +
                   "] next (joints are numbered 1, 2, ... in order)");
      }
      section_ = Section::kJoint;
      joint_ = config_.joint_count++;
      return Status::ok();
    }
    return err("unknown section [" + std::string(name) + "] (expected [arm], [bus], [joint N] or [gripper])");
  }

  Status key_value(std::string_view line) {
    const size_t eq = line.find('=');
    if (eq == std::string_view::npos) return err(where() + "expected 'key = value', got '" + std::string(line) + "'");
    const std::string key(trim(line.substr(0, eq)));
    const std::string_view value = trim(line.substr(eq + 1));
    if (key.empty()) return err(where() + "empty key");
    if (key != "sphere") {
      for (const std::string& k : seen_keys_) {
        if (k == key) return err(where() + "key '" + key + "' appears twice");
      }
      seen_keys_.push_back(key);
    }
    if (!format_seen_) {
      if (key != "format") return err("the first setting must be 'format = " + std::string(kFormat) + "'");
      if (value != kFormat) {
        return err("format: expected '" + std::string(kFormat) + "', got '" + std::string(value) + "'");
      }
      format_seen_ = true;
      return Status::ok();
    }
    switch (section_) {
      case Section::kTop: return err("key '" + key + "' outside a section");
      case Section::kArm: return arm_key(key, value);
      case Section::kBus: return bus_key(key, value);
      case Section::kJoint: return joint_key(key, value);
      case Section::kGripper: return gripper_key(key, value);
    }
    return Status::ok();
  }

  Status number(const std::string& key, std::string_view v, double* out) {
    if (!parse_double(v, out)) return err(where() + key + ": expected a finite number, got '" + std::string(v) + "'");
    return Status::ok();
  }
  template <size_t N>
  Status numbers(const std::string& key, std::string_view v, std::array<double, N>* out) {
    if (!parse_doubles(v, out)) {
      return err(where() + key + ": expected " + std::to_string(N) + " finite numbers, got '" + std::string(v) + "'");
    }
    return Status::ok();
  }
  Status integer(const std::string& key, std::string_view v, uint64_t lo, uint64_t hi, uint64_t* out) {
    if (!parse_uint(v, out) || *out < lo || *out > hi) {
      return err(where() + key + ": expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                 "], got '" + std::string(v) + "'");
    }
    return Status::ok();
  }

  Status arm_key(const std::string& key, std::string_view v) {
    if (key == "name") {
      config_.name = std::string(v);
      return Status::ok();
    }
    if (key == "base_xyz") return numbers(key, v, &config_.base_xyz);
    if (key == "base_rpy") return numbers(key, v, &config_.base_rpy);
    return err("[arm] unknown key '" + key + "' (expected name, base_xyz, base_rpy)");
  }

  Status bus_key(const std::string& key, std::string_view v) {
    BusConfig& b = config_.bus;
    uint64_t u = 0;
    double d = 0.0;
    if (key == "interface") {
      if (v.empty() || v.size() > 15) return err("[bus] interface: expected a name of 1 to 15 characters");
      b.interface = std::string(v);
      return Status::ok();
    }
    if (key == "fd") {
      if (v != "true" && v != "false") return err("[bus] fd: expected true or false, got '" + std::string(v) + "'");
      b.fd = v == "true";
      return Status::ok();
    }
    if (key == "bitrate") {
      I2A_RETURN_IF_ERROR(integer(key, v, 10000, 1000000, &u));
      b.bitrate = static_cast<uint32_t>(u);
      return Status::ok();
    }
    if (key == "data_bitrate") {
      I2A_RETURN_IF_ERROR(integer(key, v, 0, 8000000, &u));
      b.data_bitrate = static_cast<uint32_t>(u);
      return Status::ok();
    }
    if (key == "reply_timeout_us") {
      I2A_RETURN_IF_ERROR(integer(key, v, 50, 100000, &u));
      b.reply_timeout_ns = static_cast<int64_t>(u) * 1000;
      return Status::ok();
    }
    if (key == "max_temperature_c") {
      I2A_RETURN_IF_ERROR(integer(key, v, 20, 150, &u));
      b.max_temperature_c = static_cast<int>(u);
      return Status::ok();
    }
    if (key == "max_position_jump_rad" || key == "feedback_margin_rad" || key == "stop_kd") {
      I2A_RETURN_IF_ERROR(number(key, v, &d));
      const double hi = key == "stop_kd" ? 5.0 : 1.0;
      const bool positive = key == "max_position_jump_rad";
      if (d < 0.0 || (positive && d == 0.0) || d > hi) {
        return err("[bus] " + key + ": expected a value in " + (positive ? "(0, " : "[0, ") + std::to_string(hi) +
                   "], got '" + std::string(v) + "'");
      }
      (key == "max_position_jump_rad" ? b.max_position_jump_rad : key == "feedback_margin_rad" ? b.feedback_margin_rad
                                                                                                : b.stop_kd) = d;
      return Status::ok();
    }
    return err("[bus] unknown key '" + key +
               "' (expected interface, fd, bitrate, data_bitrate, reply_timeout_us, max_position_jump_rad, "
               "feedback_margin_rad, max_temperature_c, stop_kd)");
  }

  // Returns true in *handled when the key is a motor key.
  Status motor_key(const std::string& key, std::string_view v, MotorConfig* m, MotorSeen* seen, bool* handled) {
    *handled = true;
    uint64_t u = 0;
    if (key == "model") {
      m->model = find_motor_model(v);
      if (m->model == nullptr) {
        return err(where() + "model: unknown motor model '" + std::string(v) + "' (expected one of " + model_names() + ")");
      }
      seen->model = true;
      return Status::ok();
    }
    if (key == "send_id" || key == "recv_id") {
      I2A_RETURN_IF_ERROR(integer(key, v, 0, CAN_SFF_MASK_VALUE, &u));
      (key == "send_id" ? m->send_id : m->recv_id) = static_cast<uint32_t>(u);
      (key == "send_id" ? seen->send_id : seen->recv_id) = true;
      return Status::ok();
    }
    if (key == "direction") {
      if (v != "1" && v != "+1" && v != "-1") return err(where() + "direction: expected 1 or -1, got '" + std::string(v) + "'");
      m->direction = v == "-1" ? -1 : 1;
      return Status::ok();
    }
    if (key == "offset_rad") return number(key, v, &m->offset_rad);
    if (key == "min_rad") {
      seen->min = true;
      return number(key, v, &m->min_rad);
    }
    if (key == "max_rad") {
      seen->max = true;
      return number(key, v, &m->max_rad);
    }
    if (key == "max_velocity") {
      seen->max_velocity = true;
      return number(key, v, &m->max_velocity);
    }
    if (key == "max_acceleration") {
      seen->max_acceleration = true;
      return number(key, v, &m->max_acceleration);
    }
    if (key == "max_jerk") {
      seen->max_jerk = true;
      return number(key, v, &m->max_jerk);
    }
    if (key == "max_torque") {
      seen->max_torque = true;
      return number(key, v, &m->max_torque);
    }
    if (key == "kp") return number(key, v, &m->kp);
    if (key == "kd") return number(key, v, &m->kd);
    *handled = false;
    return Status::ok();
  }

  Status joint_key(const std::string& key, std::string_view v) {
    JointConfig& j = config_.joints[joint_];
    bool handled = false;
    I2A_RETURN_IF_ERROR(motor_key(key, v, &j.motor, &joint_seen_[joint_], &handled));
    if (handled) return Status::ok();
    if (key == "origin_xyz") return numbers(key, v, &j.origin_xyz);
    if (key == "origin_rpy") return numbers(key, v, &j.origin_rpy);
    if (key == "axis") {
      I2A_RETURN_IF_ERROR(numbers(key, v, &j.axis));
      const double n = std::sqrt(j.axis[0] * j.axis[0] + j.axis[1] * j.axis[1] + j.axis[2] * j.axis[2]);
      if (n < 1e-9) return err(where() + "axis: expected a non-zero vector");
      for (double& a : j.axis) a /= n;
      return Status::ok();
    }
    if (key == "sphere") {
      if (j.sphere_count == kMaxCollisionSpheres) {
        return err(where() + "sphere: at most " + std::to_string(kMaxCollisionSpheres) + " spheres per link");
      }
      std::array<double, 4> s{};
      I2A_RETURN_IF_ERROR(numbers(key, v, &s));
      if (s[3] <= 0.0 || s[3] > 1.0) return err(where() + "sphere: radius must be in (0, 1] m");
      j.spheres[j.sphere_count++] = CollisionSphere{{s[0], s[1], s[2]}, s[3]};
      return Status::ok();
    }
    return err(where() + "unknown key '" + key +
               "' (expected model, send_id, recv_id, direction, offset_rad, min_rad, max_rad, max_velocity, "
               "max_acceleration, max_jerk, max_torque, kp, kd, origin_xyz, origin_rpy, axis, sphere)");
  }

  Status gripper_key(const std::string& key, std::string_view v) {
    GripperConfig& g = config_.gripper;
    bool handled = false;
    I2A_RETURN_IF_ERROR(motor_key(key, v, &g.motor, &gripper_seen_, &handled));
    if (handled) return Status::ok();
    if (key == "open_rad") {
      open_seen_ = true;
      return number(key, v, &g.open_rad);
    }
    if (key == "closed_rad") {
      closed_seen_ = true;
      return number(key, v, &g.closed_rad);
    }
    if (key == "max_width_m") {
      I2A_RETURN_IF_ERROR(number(key, v, &g.max_width_m));
      if (g.max_width_m <= 0.0 || g.max_width_m > 1.0) return err(where() + "max_width_m: expected a value in (0, 1]");
      return Status::ok();
    }
    if (key == "tool_xyz") return numbers(key, v, &g.tool_xyz);
    if (key == "tool_rpy") return numbers(key, v, &g.tool_rpy);
    return err(where() + "unknown key '" + key +
               "' (expected the motor keys, open_rad, closed_rad, max_width_m, tool_xyz, tool_rpy)");
  }

  Status check_motor(const std::string& name, MotorConfig* m, const MotorSeen& seen) const {
    const char* required[] = {"model", "send_id", "recv_id", "min_rad", "max_rad"};
    const bool present[] = {seen.model, seen.send_id, seen.recv_id, seen.min, seen.max};
    for (size_t i = 0; i < 5; ++i) {
      if (!present[i]) return err_final(name + ": missing key '" + required[i] + "'");
    }
    const MotorModel& mm = *m->model;
    if (!(m->min_rad < m->max_rad)) return err_final(name + ": min_rad must be below max_rad");
    for (double joint : {m->min_rad, m->max_rad}) {
      const double motor = (joint - m->offset_rad) * m->direction;
      if (std::fabs(motor) > mm.p_max) {
        return err_final(name + ": joint limit " + std::to_string(joint) + " rad is motor angle " +
                         std::to_string(motor) + " rad, outside the " + mm.name + " range +-" + std::to_string(mm.p_max));
      }
    }
    if (!seen.max_velocity) m->max_velocity = mm.v_max;
    if (!seen.max_torque) m->max_torque = mm.t_max;
    if (!(m->max_velocity > 0.0 && m->max_velocity <= mm.v_max)) {
      return err_final(name + ": max_velocity must be in (0, " + std::to_string(mm.v_max) + "] for " + mm.name);
    }
    if (!seen.max_acceleration) m->max_acceleration = kDefaultAccelerationPerVelocity * m->max_velocity;
    if (!(std::isfinite(m->max_acceleration) && m->max_acceleration > 0.0)) {
      return err_final(name + ": max_acceleration must be a positive number of rad/s^2");
    }
    if (!seen.max_jerk) m->max_jerk = kDefaultJerkPerAcceleration * m->max_acceleration;
    if (!(std::isfinite(m->max_jerk) && m->max_jerk > 0.0)) {
      return err_final(name + ": max_jerk must be a positive number of rad/s^3");
    }
    if (!(m->max_torque > 0.0 && m->max_torque <= mm.t_max)) {
      return err_final(name + ": max_torque must be in (0, " + std::to_string(mm.t_max) + "] for " + mm.name);
    }
    if (m->kp < 0.0 || m->kp > mm.kp_max) return err_final(name + ": kp must be in [0, " + std::to_string(mm.kp_max) + "]");
    if (m->kd < 0.0 || m->kd > mm.kd_max) return err_final(name + ": kd must be in [0, " + std::to_string(mm.kd_max) + "]");
    if (m->send_id == m->recv_id) return err_final(name + ": send_id and recv_id must differ");
    return Status::ok();
  }

  Status finish() {
    if (!format_seen_) return err_final("empty: expected 'format = " + std::string(kFormat) + "' first");
    if (config_.joint_count == 0) return err_final("no [joint 1] section");
    BusConfig& b = config_.bus;
    if (b.fd && b.data_bitrate == 0) return err_final("[bus]: fd = true needs data_bitrate");
    if (!b.fd && b.data_bitrate != 0) return err_final("[bus]: data_bitrate is set but fd is false");
    std::vector<std::pair<std::string, const MotorConfig*>> motors;
    for (size_t i = 0; i < config_.joint_count; ++i) {
      const std::string name = "[joint " + std::to_string(i + 1) + "]";
      I2A_RETURN_IF_ERROR(check_motor(name, &config_.joints[i].motor, joint_seen_[i]));
      motors.emplace_back(name, &config_.joints[i].motor);
    }
    if (config_.gripper.present) {
      GripperConfig& g = config_.gripper;
      I2A_RETURN_IF_ERROR(check_motor("[gripper]", &g.motor, gripper_seen_));
      if (!open_seen_ || !closed_seen_) return err_final("[gripper]: missing key 'open_rad' or 'closed_rad'");
      if (g.open_rad == g.closed_rad) return err_final("[gripper]: open_rad and closed_rad must differ");
      for (double a : {g.open_rad, g.closed_rad}) {
        if (a < g.motor.min_rad || a > g.motor.max_rad) {
          return err_final("[gripper]: open_rad and closed_rad must lie within [min_rad, max_rad]");
        }
      }
      motors.emplace_back("[gripper]", &g.motor);
    }
    for (size_t i = 0; i < motors.size(); ++i) {
      for (size_t k = 0; k < motors.size(); ++k) {
        const MotorConfig& a = *motors[i].second;
        const MotorConfig& c = *motors[k].second;
        if (i < k && (a.send_id == c.send_id || a.recv_id == c.recv_id)) {
          return err_final(motors[k].first + ": CAN id already used by " + motors[i].first);
        }
        if (i != k && a.send_id == c.recv_id) {
          return err_final(motors[i].first + ": send_id " + std::to_string(a.send_id) + " is the recv_id of " +
                           motors[k].first);
        }
      }
    }
    return Status::ok();
  }

  static constexpr uint64_t CAN_SFF_MASK_VALUE = 0x7FF;
  std::string source_;
  ArmConfig config_;
  size_t line_ = 0;
  Section section_ = Section::kTop;
  size_t joint_ = 0;
  bool format_seen_ = false, arm_seen_ = false, bus_seen_ = false, open_seen_ = false, closed_seen_ = false;
  std::array<MotorSeen, kMaxCanJoints> joint_seen_{};
  MotorSeen gripper_seen_;
  std::vector<std::string> seen_keys_;
};

}  // namespace

Result<ArmConfig> parse_arm_config(std::string_view text, const std::string& source_name) {
  return Parser(source_name).run(text);
}

Result<ArmConfig> read_arm_config(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::error("arm config '" + path + "': cannot open the file");
  std::ostringstream s;
  s << in.rdbuf();
  return parse_arm_config(s.str(), path);
}

}  // namespace i2a::can
