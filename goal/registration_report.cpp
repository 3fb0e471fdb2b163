#include "goal/registration_report.h"

#include <cmath>
#include <cstdio>

namespace i2a::goal {

void write_registration_verdict(JsonWriter& j, const RegistrationResult& r) {
  j.begin_object();
  j.key("verdict").value(verdict_name(r.verdict));
  j.key("reasons").begin_array();
  for (const std::string& s : r.reasons) j.value(s);
  j.end_array();
  j.key("source_fitness").value(r.fitness);
  j.key("target_fitness").value(r.reverse_fitness);
  j.key("tightness").value(r.tightness);
  j.key("both_ways_deg").value(r.both_ways_angle * 180.0 / M_PI);
  j.key("both_ways_mm").value(1000.0 * r.both_ways_shift);
  j.key("polish_spread_deg").value(r.polish_spread_angle * 180.0 / M_PI);
  j.key("polish_spread_mm").value(1000.0 * r.polish_spread_shift);
  j.key("overlap").value(r.overlap);
  j.key("rmse_m").value(r.rmse);
  j.key("color_agreement").value(r.color_agreement);
  j.key("hypotheses").value(r.hypotheses);
  j.key("alternatives").begin_array();
  for (const RegistrationResult::Alternative& a : r.alternatives) {
    j.begin_object();
    j.key("relative_rank").value(a.relative_rank);
    j.key("rotation_from_estimate_deg").value(a.angle * 180.0 / M_PI);
    j.key("matrix").begin_array();
    const Eigen::Matrix4d m = a.transform.matrix();
    for (int row = 0; row < 4; ++row) {
      const double v[4] = {m(row, 0), m(row, 1), m(row, 2), m(row, 3)};
      j.numbers(v, 4);
    }
    j.end_array();
    j.end_object();
  }
  j.end_array();
  j.end_object();
}

std::string registration_verdict_line(const RegistrationResult& r) {
  if (r.verdict == RegistrationVerdict::kConfident) return "";
  std::string line = verdict_name(r.verdict);
  for (const std::string& s : r.reasons) line += "; " + s;
  if (!r.alternatives.empty()) {
    line += "; alternatives:";
    char buf[64];
    for (const RegistrationResult::Alternative& a : r.alternatives) {
      std::snprintf(buf, sizeof buf, " %.1f deg away at %.2f", a.angle * 180.0 / M_PI, a.relative_rank);
      line += buf;
    }
  }
  return line;
}

}  // namespace i2a::goal
