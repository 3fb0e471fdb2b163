#include "demo/report.h"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <fstream>
#include <utility>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "goal/json_writer.h"

namespace i2a::demo {
namespace {

double quantile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const size_t i = static_cast<size_t>(std::ceil(p * static_cast<double>(v.size()))) - (p > 0 ? 1 : 0);
  return v[std::min(i, v.size() - 1)];
}

double max_of(const std::vector<double>& v) { return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end()); }

__attribute__((format(printf, 1, 2))) std::string fmt(const char* f, ...) {
  char buf[256];
  va_list args;
  va_start(args, f);
  std::vsnprintf(buf, sizeof(buf), f, args);
  va_end(args);
  return buf;
}

Status save(const std::string& path, const cv::Mat& m) {
  if (!cv::imwrite(path, m)) return Status::error("cannot write image '" + path + "'");
  return Status::ok();
}

cv::Mat rgb_image(const std::vector<uint8_t>& rgb, int size) {
  cv::Mat m(size, size, CV_8UC3);
  for (int i = 0; i < size * size; ++i) {
    for (int k = 0; k < 3; ++k) m.data[3 * i + k] = rgb[static_cast<size_t>(3 * i + 2 - k)];
  }
  return m;
}

void text(cv::Mat& m, const std::string& s, cv::Point at, double scale = 0.45, cv::Scalar colour = cv::Scalar(20, 20, 20)) {
  cv::putText(m, s, at, cv::FONT_HERSHEY_SIMPLEX, scale, colour, 1, cv::LINE_AA);
}

// Episodes per outcome class, most frequent first (ties by name).
std::vector<std::pair<std::string, int>> count_endings(const DemoReport& r) {
  std::vector<std::pair<std::string, int>> out;
  for (const EpisodeLine& l : r.episodes) {
    const std::string ending = l.ending.empty() ? outcome_class(l.outcome, world::FailureKind::kNone) : l.ending;
    auto it = std::find_if(out.begin(), out.end(), [&](const auto& p) { return p.first == ending; });
    if (it == out.end()) out.emplace_back(ending, 1);
    else ++it->second;
  }
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.second != b.second ? a.second > b.second : a.first < b.first; });
  return out;
}

}  // namespace

std::string outcome_class(const std::string& outcome, world::FailureKind world_failure) {
  if (outcome.rfind("world: ", 0) == 0) return std::string("world: ") + world::failure_kind_name(world_failure);
  if (outcome.rfind("chunk ", 0) == 0) {
    const size_t rejected = outcome.find(" rejected: ");
    if (rejected != std::string::npos) {
      const size_t from = rejected + 11;
      return "chunk rejected: " + outcome.substr(from, outcome.find(':', from) - from);
    }
  }
  if (outcome.rfind("inference ", 0) == 0 && outcome.find(" failed") != std::string::npos) return "inference failed";
  if (outcome.rfind("error: ", 0) == 0) return "error";
  return outcome;
}

void add_episode(DemoReport* r, const EpisodeResult& e, const std::string& log_path) {
  EpisodeLine l;
  l.index = e.log.episode.scene_index;
  l.family = world::family_name(e.family);
  l.outcome = e.outcome;
  l.ending = outcome_class(e.outcome, e.world_failure);
  l.log = log_path;
  l.success = e.success;
  l.position_error = e.final_error.position;
  l.angle_error = e.final_error.angle;
  l.seconds = e.seconds;
  l.goal_stage_ms = e.goal_stage_ms;
  l.chunks_accepted = e.chunks_accepted;
  l.chunks_rejected = e.chunks_rejected;
  l.ticks = static_cast<int64_t>(e.log.ticks.size());
  l.overruns = e.overruns;
  l.missed_ticks = e.missed_ticks;
  l.limit_interventions = e.limit_interventions;
  l.target_error = e.target_error;
  r->episodes.push_back(l);
  r->wakeup.merge(e.wakeup);
  r->work.merge(e.work);
  for (const StageTiming& t : e.timings) {
    r->encoder_ms.push_back(t.encoder_ms);
    r->denoise_ms.push_back(t.denoise_ms);
    r->inference_ms.push_back(t.total_ms);
  }
  r->check_ms.insert(r->check_ms.end(), e.check_ms.begin(), e.check_ms.end());
  r->goal_ms.push_back(e.goal_stage_ms);
  r->pacer_p50_us = std::max(r->pacer_p50_us, e.pacer_p50_us);
  r->pacer_p99_us = std::max(r->pacer_p99_us, e.pacer_p99_us);
  r->pacer_max_us = std::max(r->pacer_max_us, e.pacer_max_us);
}

std::string summary_text(const DemoReport& r) {
  int ok = 0, accepted = 0, rejected = 0;
  int64_t overruns = 0, missed = 0, limited = 0;
  std::vector<double> pos, ang;
  for (const EpisodeLine& l : r.episodes) {
    ok += l.success ? 1 : 0;
    accepted += l.chunks_accepted;
    rejected += l.chunks_rejected;
    overruns += l.overruns;
    missed += l.missed_ticks;
    limited += l.limit_interventions;
    pos.push_back(l.position_error * 1000.0);
    ang.push_back(l.angle_error * 180.0 / 3.14159265358979323846);
  }
  std::string s;
  s += "policy: " + r.policy + " (" + r.policy_kind + "), " + std::to_string(r.threads) + " thread(s); scenes: " + r.scene + ", seed " +
       std::to_string(r.seed) + "\n";
  s += fmt("final object error: median %.1f mm / %.1f deg, worst %.1f mm", quantile(pos, 0.5), quantile(ang, 0.5), max_of(pos)) +
       fmt(" / %.1f deg (worst of each)\n", max_of(ang));
  s += fmt("inference ms (median / p99 / max): encoder %.1f / %.1f / %.1f", quantile(r.encoder_ms, 0.5), quantile(r.encoder_ms, 0.99), max_of(r.encoder_ms));
  s += fmt(", denoising %.1f / %.1f / %.1f", quantile(r.denoise_ms, 0.5), quantile(r.denoise_ms, 0.99), max_of(r.denoise_ms));
  s += fmt(", total %.1f / %.1f / %.1f\n", quantile(r.inference_ms, 0.5), quantile(r.inference_ms, 0.99), max_of(r.inference_ms));
  s += fmt("collision check ms (median / max): %.2f / %.2f; goal stage ms per episode (median): %.0f\n", quantile(r.check_ms, 0.5),
           max_of(r.check_ms), quantile(r.goal_ms, 0.5));
  s += fmt("loop tick wake-up latency us: p50 %.0f, p99 %.0f, max %.1f", r.wakeup.percentile_us(0.5), r.wakeup.percentile_us(0.99),
           static_cast<double>(r.wakeup.max_ns()) / 1000.0);
  s += fmt("; work per tick us: p50 %.0f, p99 %.0f, max %.1f\n", r.work.percentile_us(0.5), r.work.percentile_us(0.99),
           static_cast<double>(r.work.max_ns()) / 1000.0);
  s += "ticks " + std::to_string(r.work.count()) + ", overruns " + std::to_string(overruns) + " (" + std::to_string(missed) +
       " missed ticks), rate-limiter interventions " + std::to_string(limited) + "\n";
  s += "chunks accepted " + std::to_string(accepted) + ", rejected " + std::to_string(rejected) + "\n";
  s += "episodes end:";
  const std::vector<std::pair<std::string, int>> endings = count_endings(r);
  for (size_t i = 0; i < endings.size(); ++i) s += (i ? ", " : " ") + endings[i].first + " " + std::to_string(endings[i].second);
  s += "\n";
  s += "success: " + std::to_string(ok) + "/" + std::to_string(r.episodes.size()) + "\n";
  return s;
}

Status write_report_json(const std::string& path, const DemoReport& r) {
  goal::JsonWriter j;
  int ok = 0;
  for (const EpisodeLine& l : r.episodes) ok += l.success ? 1 : 0;
  j.begin_object().key("format").value("i2a demo report v1").key("policy").value(r.policy).key("policy_kind").value(r.policy_kind);
  j.key("scene").value(r.scene).key("seed").value(static_cast<int64_t>(r.seed)).key("threads").value(r.threads);
  j.key("episodes").value(static_cast<int64_t>(r.episodes.size())).key("successes").value(ok);
  j.key("success_rate").value(r.episodes.empty() ? 0.0 : static_cast<double>(ok) / static_cast<double>(r.episodes.size()));
  const auto stage = [&](const char* name, const std::vector<double>& v) {
    j.key(name).begin_object().key("median_ms").value(quantile(v, 0.5)).key("p99_ms").value(quantile(v, 0.99)).key("max_ms").value(max_of(v));
    j.key("samples").value(v.size()).end_object();
  };
  j.key("inference").begin_object();
  stage("encoder", r.encoder_ms);
  stage("denoising", r.denoise_ms);
  stage("total", r.inference_ms);
  j.end_object();
  stage("collision_check", r.check_ms);
  stage("goal_stage", r.goal_ms);
  j.key("loop").begin_object().key("ticks").value(static_cast<int64_t>(r.wakeup.count()));
  j.key("wakeup_p50_us").value(r.wakeup.percentile_us(0.5)).key("wakeup_p99_us").value(r.wakeup.percentile_us(0.99));
  j.key("wakeup_max_us").value(static_cast<double>(r.wakeup.max_ns()) / 1000.0);
  j.key("pacer_worst_episode_p50_us").value(r.pacer_p50_us).key("pacer_worst_episode_p99_us").value(r.pacer_p99_us).key("pacer_max_us").value(r.pacer_max_us);
  j.key("work_p50_us").value(r.work.percentile_us(0.5)).key("work_p99_us").value(r.work.percentile_us(0.99));
  j.key("work_max_us").value(static_cast<double>(r.work.max_ns()) / 1000.0).end_object();
  j.key("endings").begin_object();
  for (const auto& [ending, count] : count_endings(r)) j.key(ending).value(count);
  j.end_object();
  j.key("per_episode").begin_array();
  for (const EpisodeLine& l : r.episodes) {
    j.begin_object().key("index").value(static_cast<int64_t>(l.index)).key("family").value(l.family).key("success").value(l.success);
    j.key("outcome").value(l.outcome).key("ending").value(l.ending).key("final_position_error_m").value(l.position_error).key("final_angle_error_rad").value(l.angle_error);
    j.key("chunks_accepted").value(l.chunks_accepted).key("chunks_rejected").value(l.chunks_rejected).key("ticks").value(l.ticks);
    j.key("overruns").value(l.overruns).key("missed_ticks").value(l.missed_ticks).key("limit_interventions").value(l.limit_interventions);
    j.key("simulator_error").value(l.target_error).key("goal_stage_ms").value(l.goal_stage_ms).key("seconds").value(l.seconds);
    j.key("flight_log").value(l.log).end_object();
  }
  j.end_array().end_object();
  std::ofstream f(path);
  f << j.str() << "\n";
  f.close();
  if (!f) return Status::error("cannot write '" + path + "'");
  return Status::ok();
}

Status write_summary_plots(const std::string& dir, const DemoReport& r) {
  {
    // Tick wake-up latency histogram (log count), up to the p99.9 * 1.5.
    const int W = 800, H = 400, left = 60, bottom = 50;
    cv::Mat m(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
    const int top_us = std::clamp(static_cast<int>(r.wakeup.percentile_us(0.999) * 1.5) + 5, 20, control::LatencyHistogram::kBins);
    double peak = 1.0;
    for (int i = 0; i < top_us; ++i) peak = std::max(peak, static_cast<double>(r.wakeup.bin(i)));
    const double bar = static_cast<double>(W - left - 20) / top_us;
    for (int i = 0; i < top_us; ++i) {
      const double c = static_cast<double>(r.wakeup.bin(i));
      if (c <= 0) continue;
      const int h = static_cast<int>((H - bottom - 30) * std::log10(1.0 + c) / std::log10(1.0 + peak));
      cv::rectangle(m, cv::Point(left + static_cast<int>(i * bar), H - bottom - h), cv::Point(left + static_cast<int>((i + 1) * bar), H - bottom),
                    cv::Scalar(180, 110, 40), cv::FILLED);
    }
    cv::line(m, cv::Point(left, H - bottom), cv::Point(W - 20, H - bottom), cv::Scalar(0, 0, 0));
    for (int k = 0; k <= 4; ++k) {
      const int us = top_us * k / 4;
      text(m, std::to_string(us), cv::Point(left + static_cast<int>(us * bar) - 8, H - bottom + 18));
    }
    text(m, "loop tick wake-up latency (us after the deadline), count on a log scale", cv::Point(left, 22), 0.5);
    text(m, fmt("p50 %.0f us  p99 %.0f us  max %.0f us", r.wakeup.percentile_us(0.5), r.wakeup.percentile_us(0.99),
                static_cast<double>(r.wakeup.max_ns()) / 1000.0) + "  ticks " + std::to_string(r.wakeup.count()),
         cv::Point(left, H - 12));
    I2A_RETURN_IF_ERROR(save(dir + "/tick_latency.png", m));
  }
  {
    // Per-stage latency bars (median, with the max as a thin line).
    const std::vector<std::pair<std::string, const std::vector<double>*>> stages = {
        {"encoder", &r.encoder_ms}, {"denoising", &r.denoise_ms}, {"inference", &r.inference_ms},
        {"collision check", &r.check_ms}, {"goal stage", &r.goal_ms}};
    const int W = 800, H = 400, left = 60, bottom = 60;
    cv::Mat m(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
    double top = 1.0;
    for (const auto& s : stages) top = std::max(top, max_of(*s.second));
    const int slot = (W - left - 20) / static_cast<int>(stages.size());
    for (size_t i = 0; i < stages.size(); ++i) {
      const double med = quantile(*stages[i].second, 0.5), mx = max_of(*stages[i].second);
      const int x0 = left + static_cast<int>(i) * slot + slot / 4, x1 = x0 + slot / 2;
      const int h = static_cast<int>((H - bottom - 40) * med / top), hm = static_cast<int>((H - bottom - 40) * mx / top);
      cv::rectangle(m, cv::Point(x0, H - bottom - h), cv::Point(x1, H - bottom), cv::Scalar(60, 140, 60), cv::FILLED);
      cv::line(m, cv::Point((x0 + x1) / 2, H - bottom - h), cv::Point((x0 + x1) / 2, H - bottom - hm), cv::Scalar(0, 0, 0));
      text(m, stages[i].first, cv::Point(x0 - 10, H - bottom + 18));
      text(m, fmt("%.1f ms", med), cv::Point(x0, H - bottom - h - 6));
    }
    cv::line(m, cv::Point(left, H - bottom), cv::Point(W - 20, H - bottom), cv::Scalar(0, 0, 0));
    text(m, "per-stage latency: median (bar) and max (line), ms", cv::Point(left, 22), 0.5);
    I2A_RETURN_IF_ERROR(save(dir + "/stage_latency.png", m));
  }
  return Status::ok();
}

Status write_episode_images(const std::string& dir, const std::string& stem, const EpisodeResult& e) {
  if (!e.initial_rgb.empty()) I2A_RETURN_IF_ERROR(save(dir + "/" + stem + "_initial.png", rgb_image(e.initial_rgb, e.image_size)));
  if (!e.goal_rgb.empty()) I2A_RETURN_IF_ERROR(save(dir + "/" + stem + "_goal.png", rgb_image(e.goal_rgb, e.goal_image_size)));
  if (!e.final_rgb.empty()) I2A_RETURN_IF_ERROR(save(dir + "/" + stem + "_final.png", rgb_image(e.final_rgb, e.image_size)));
  // Commanded (q_c) against followed (measured q) joint paths over the
  // episode's ticks, one panel per joint.
  const std::vector<TickSample>& t = e.log.ticks;
  if (t.size() < 2) return Status::ok();
  const int W = 900, P = 110, H = P * robot::kArmDof + 40, left = 70;
  cv::Mat m(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  const double t0 = static_cast<double>(t.front().tick), t1 = static_cast<double>(t.back().tick);
  for (int j = 0; j < robot::kArmDof; ++j) {
    double lo = 1e9, hi = -1e9;
    for (const TickSample& s : t) {
      lo = std::min({lo, s.q[static_cast<size_t>(j)], s.q_c[static_cast<size_t>(j)]});
      hi = std::max({hi, s.q[static_cast<size_t>(j)], s.q_c[static_cast<size_t>(j)]});
    }
    if (hi - lo < 1e-3) hi = lo + 1e-3;
    const int y0 = 30 + j * P;
    const auto px = [&](const TickSample& s, double q) {
      return cv::Point(left + static_cast<int>((W - left - 20) * (static_cast<double>(s.tick) - t0) / std::max(1.0, t1 - t0)),
                       y0 + P - 15 - static_cast<int>((P - 25) * (q - lo) / (hi - lo)));
    };
    const size_t step = std::max<size_t>(1, t.size() / 2000);
    for (size_t i = step; i < t.size(); i += step) {
      cv::line(m, px(t[i - step], t[i - step].q[static_cast<size_t>(j)]), px(t[i], t[i].q[static_cast<size_t>(j)]), cv::Scalar(40, 40, 220), 3);
      cv::line(m, px(t[i - step], t[i - step].q_c[static_cast<size_t>(j)]), px(t[i], t[i].q_c[static_cast<size_t>(j)]), cv::Scalar(30, 30, 30), 1);
    }
    text(m, "q" + std::to_string(j + 1), cv::Point(10, y0 + P / 2));
    text(m, fmt("%.2f", hi), cv::Point(25, y0 + 12), 0.35);
    text(m, fmt("%.2f", lo), cv::Point(25, y0 + P - 15), 0.35);
  }
  text(m, "joint paths (rad) over " + std::to_string(static_cast<int64_t>(t1 - t0)) + " ticks: commanded (thin black), followed (thick red)",
       cv::Point(left, 20), 0.5);
  return save(dir + "/" + stem + "_joints.png", m);
}

}  // namespace i2a::demo
