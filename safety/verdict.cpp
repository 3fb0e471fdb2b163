#include "safety/verdict.h"

#include <cstdio>


namespace i2a::safety {

const char* reason_name(Reason reason) {
  switch (reason) {
    case Reason::kNone: return "none";
    case Reason::kCollision: return "collision";
    case Reason::kSelfCollision: return "self_collision";
    case Reason::kJointLimit: return "joint_limit";
    case Reason::kUnreachable: return "unreachable";
    case Reason::kOutsideWorkspace: return "outside_workspace";
    case Reason::kNonFiniteInput: return "non_finite_input";
  }
  return "unknown";
}

const char* obstacle_kind_name(ObstacleKind kind) {
  switch (kind) {
    case ObstacleKind::kNone: return "none";
    case ObstacleKind::kPoint: return "point";
    case ObstacleKind::kPlane: return "plane";
    case ObstacleKind::kWall: return "wall";
    case ObstacleKind::kBody: return "body";
    case ObstacleKind::kJointLimit: return "joint_limit";
  }
  return "unknown";
}

std::string verdict_summary(const Verdict& v) {
  char line[512];
  if (v.accepted) {
    std::snprintf(line, sizeof line, "accepted (%d states checked)", v.states_checked);
    return line;
  }
  std::string what = reason_name(v.reason);
  if (*v.body != '\0') what += std::string(" of ") + v.body;
  if (v.obstacle_kind != ObstacleKind::kNone) {
    what += std::string(" with ") + obstacle_kind_name(v.obstacle_kind) + " " + v.obstacle;
  }
  char tail[256];
  if (std::isfinite(v.where.x())) {
    std::snprintf(tail, sizeof tail, " at (%.4f, %.4f, %.4f)", v.where.x(), v.where.y(), v.where.z());
    what += tail;
  }
  std::snprintf(tail, sizeof tail, ", chunk pose %d", v.chunk_index);
  what += tail;
  if (std::isfinite(v.s)) {
    std::snprintf(tail, sizeof tail, ", s %.6g", v.s);
    what += tail;
  }
  if (std::isfinite(v.t)) {
    std::snprintf(tail, sizeof tail, ", t %.6g s", v.t);
    what += tail;
  }
  std::snprintf(line, sizeof line, "rejected: %s", what.c_str());
  return line;
}

namespace {

void json_string(std::string* out, const char* s) {
  *out += '"';
  for (const char* p = s; *p != '\0'; ++p) {
    const unsigned char ch = static_cast<unsigned char>(*p);
    if (ch == '"' || ch == '\\') {
      *out += '\\';
      *out += static_cast<char>(ch);
    } else if (ch < 0x20) {
      char esc[8];
      std::snprintf(esc, sizeof esc, "\\u%04x", ch);
      *out += esc;
    } else {
      *out += static_cast<char>(ch);
    }
  }
  *out += '"';
}

// 17 significant digits (round trip); JSON has no NaN: null.
void json_number(std::string* out, double v) {
  if (!std::isfinite(v)) {
    *out += "null";
    return;
  }
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  *out += buf;
}

}  // namespace

std::string verdict_json(const Verdict& v) {
  std::string o = "{";
  o += "\"accepted\": ";
  o += v.accepted ? "true" : "false";
  o += ", \"reason\": ";
  json_string(&o, reason_name(v.reason));
  o += ", \"chunk_index\": " + std::to_string(v.chunk_index);
  o += ", \"s\": ";
  json_number(&o, v.s);
  o += ", \"t\": ";
  json_number(&o, v.t);
  o += ", \"body\": ";
  json_string(&o, v.body);
  o += ", \"obstacle_kind\": ";
  json_string(&o, obstacle_kind_name(v.obstacle_kind));
  o += ", \"obstacle\": ";
  json_string(&o, v.obstacle);
  o += ", \"where\": [";
  for (int i = 0; i < 3; ++i) {
    if (i > 0) o += ", ";
    json_number(&o, v.where[i]);
  }
  o += "], \"states_checked\": " + std::to_string(v.states_checked);
  o += ", \"summary\": ";
  json_string(&o, verdict_summary(v).c_str());
  o += "}";
  return o;
}

}  // namespace i2a::safety
