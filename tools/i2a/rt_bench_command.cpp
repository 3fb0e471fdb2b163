// i2a rt-bench --duration S [--load] [--policy P | --config paper|small]
//              [--json FILE] [--rt enforce|try|off] [--cpu N] [--model panda|fr3]
//
// The 1 kHz loop on one core, paced by MonotonicPacer (clock_nanosleep to
// absolute deadlines) and driving the simulated Franka, while the other
// core runs the inference side: the runtime's own inference (runtime/,
// one thread, the policy file given, or a paper-size or small policy with
// seeded synthetic weights written to a temporary file) on seeded inputs,
// each inference followed by a trajectory chunk handed to the loop through
// the lock-free mailbox, over and over. (Synthetic weights predict nothing
// meaningful, so the chunk follows a smooth reference motion from the
// observation the inference started from; what matters here is the load.)
// An observation thread on the inference core beats the loop's heartbeat
// every 10 ms, as a camera stream would. In the same run, cyclictest
// (Debian rt-tests) is started on the same core at the same priority, and
// with --load stress-ng (Debian) loads both cores. Reports, for the loop
// and for cyclictest: wake-up latency p50 / p99 / p99.9 / max, overruns
// (wake-ups a whole period late), the longest stall, and for the loop the
// limit violations (commands outside the limits: the simulator checks
// every command and refuses the first), the commands the rate limiter had
// to bring inside the limits (after stalls), and the stalls the real FCI
// would not ride out (20 or more missed ticks); and the inference times.
// A benchmark, not a test.
#include <sched.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "common/splitmix64.h"
#include "control/chunk_planner.h"
#include "control/control_loop.h"
#include "control/latency_histogram.h"
#include "control/monotonic_pacer.h"
#include "control/realtime_setup.h"
#include "kernels/dispatch.h"
#include "model_format/policy_writer.h"
#include "model_format/synthetic_policy.h"
#include "robot/franka_model.h"
#include "runtime/policy_engine.h"
#include "targets/sim/sim_target.h"
#include "tools/i2a/commands.h"

namespace i2a::cli {
namespace {

using robot::JointVector;

struct Options {
  double duration_s = 10.0;
  bool load = false;
  std::string json;
  control::RtMode rt = control::RtMode::kTry;
  int cpu = -1;  // default: the last CPU
  robot::RobotModel model = robot::RobotModel::kPanda;
  std::string policy;             // empty: synthesise `config`
  std::string config = "paper";   // paper | small
};

int usage(const char* problem) {
  if (problem != nullptr) std::fprintf(stderr, "i2a rt-bench: %s\n", problem);
  std::fprintf(stderr,
               "usage: i2a rt-bench --duration S [--load] [--policy P | --config paper|small] [--json FILE] "
               "[--rt enforce|try|off] [--cpu N] [--model panda|fr3]\n");
  return 2;
}

// A child process (cyclictest, stress-ng) with its stdout in a file.
struct Child {
  pid_t pid = -1;
  std::string output;
};

Child spawn(const std::vector<std::string>& args, const std::string& output) {
  Child child;
  child.output = output;
  const pid_t pid = fork();
  if (pid == 0) {
    if (std::freopen(output.c_str(), "w", stdout) == nullptr) _exit(127);
    if (std::freopen("/dev/null", "w", stderr) == nullptr) _exit(127);
    std::vector<char*> argv;
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execvp(argv[0], argv.data());
    _exit(127);
  }
  child.pid = pid;
  return child;
}

int wait_child(Child& child, bool terminate) {
  if (child.pid <= 0) return -1;
  if (terminate) kill(child.pid, SIGTERM);
  int status = 0;
  while (waitpid(child.pid, &status, 0) < 0 && errno == EINTR) {
  }
  child.pid = -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// cyclictest -h prints "<us> <count>" per bin, then "# Max Latencies: N".
bool parse_cyclictest(const std::string& path, control::LatencyHistogram* histogram, std::string* why) {
  std::ifstream in(path);
  if (!in) {
    *why = "no output";
    return false;
  }
  int64_t max_us = -1;
  for (std::string line; std::getline(in, line);) {
    if (line.empty()) continue;
    if (line[0] == '#') {
      if (line.rfind("# Max Latencies:", 0) == 0) max_us = std::strtoll(line.c_str() + 16, nullptr, 10);
      continue;
    }
    std::istringstream fields(line);
    long long us = 0, count = 0;
    if (fields >> us >> count && count > 0) histogram->add_bin(static_cast<int>(us), static_cast<uint64_t>(count));
  }
  if (histogram->count() == 0) {
    *why = "no histogram in its output (is rt-tests installed? cyclictest needs root for SCHED_FIFO)";
    return false;
  }
  if (max_us >= 0) histogram->set_max_ns(max_us * 1000);
  return true;
}

// Seeded inputs of the shapes the policy expects (B = 1): colours in
// [0, 1], points inside the workspace bounds, the gripper at its centre.
struct SyntheticInputs {
  std::vector<float> rgb, pcd, instruction, gripper, gt;
  runtime::PolicyInputs in;
};

SyntheticInputs synthetic_inputs(const model_format::PolicyConfig& c) {
  SyntheticInputs x;
  SplitMix64 rng(7);
  const int64_t nc = c.num_cameras, H = c.image_height, W = c.image_width;
  const size_t pixels = static_cast<size_t>(nc * 3 * H * W);
  x.rgb.resize(pixels);
  x.pcd.resize(pixels);
  for (size_t i = 0; i < pixels; ++i) {
    const size_t axis = (i / static_cast<size_t>(H * W)) % 3;
    x.rgb[i] = static_cast<float>(rng.uniform());
    x.pcd[i] = static_cast<float>(c.bounds_min[axis] + (c.bounds_max[axis] - c.bounds_min[axis]) * rng.uniform());
  }
  x.instruction.resize(static_cast<size_t>(c.instruction_tokens) * c.instruction_dim);
  for (float& v : x.instruction) v = static_cast<float>(rng.uniform() - 0.5);
  x.gripper.assign(static_cast<size_t>(c.nhist) * 8, 0.0f);
  for (uint32_t r = 0; r < c.nhist; ++r) {
    float* g = x.gripper.data() + r * 8;
    for (size_t a = 0; a < 3; ++a) g[a] = static_cast<float>(0.5 * (c.bounds_min[a] + c.bounds_max[a]));
    g[6] = 1.0f;  // identity quaternion (xyzw), open
    g[7] = 1.0f;
  }
  x.gt.assign(16, 0.0f);
  for (size_t i = 0; i < 4; ++i) x.gt[i * 5] = 1.0f;
  x.in.rgb = runtime::TensorSpan::of(x.rgb, {1, nc, 3, H, W});
  x.in.pcd = runtime::TensorSpan::of(x.pcd, {1, nc, 3, H, W});
  if (c.use_instruction) {
    x.in.instruction = runtime::TensorSpan::of(x.instruction, {1, int64_t{c.instruction_tokens}, int64_t{c.instruction_dim}});
  }
  x.in.curr_gripper = runtime::TensorSpan::of(x.gripper, {1, int64_t{c.nhist}, 8});
  if (c.has_transformation_token()) x.in.gt_matrix = runtime::TensorSpan::of(x.gt, {1, 4, 4});
  x.in.traj_len = 1;
  return x;
}

// The policy to run: the file given, or a synthetic one written to `tmp`.
Result<std::unique_ptr<runtime::Engine>> load_engine(const Options& options, const std::string& tmp, std::string* synthesised) {
  std::string path = options.policy;
  if (path.empty()) {
    model_format::PolicyConfig c = options.config == "paper" ? model_format::paper_config() : model_format::small_config();
    c.bounds_min = {-0.15, -0.6, 0.67};
    c.bounds_max = {0.69, 0.56, 1.55};
    c.bounds_source = "rt-bench";
    path = tmp + "_" + options.config + ".i2a";
    auto tensors = model_format::synthesize_tensors(&c, 1);
    I2A_RETURN_IF_ERROR(model_format::write_policy_file(path, c, tensors));
    *synthesised = path;
  }
  auto engine = runtime::Engine::load(path);
  if (!engine.is_ok()) return engine.status();
  runtime::EngineOptions engine_options;
  engine_options.threads = 1;  // the other core is the loop's
  engine_options.max_batch = 1;
  engine_options.max_traj_len = 1;
  I2A_RETURN_IF_ERROR(engine.value()->prepare(engine_options));
  return std::move(engine.value());
}

JointVector reference(robot::RobotModel, double t) {
  JointVector q = robot::kReadyPose;
  q[0] += 0.6 * std::sin(0.9 * t);
  q[1] += 0.25 * std::sin(1.1 * t);
  q[3] += 0.35 * std::sin(0.8 * t);
  q[5] += 0.25 * std::sin(1.3 * t);
  q[6] += 0.5 * std::sin(0.7 * t);
  return q;
}

struct Summary {
  double p50 = 0, p99 = 0, p999 = 0, max = 0, longest_stall_ms = 0;
  long long overruns = 0;
};

Summary summarize(const control::LatencyHistogram& h, long long overruns, double longest_stall_ms) {
  Summary s;
  s.p50 = h.percentile_us(0.5);
  s.p99 = h.percentile_us(0.99);
  s.p999 = h.percentile_us(0.999);
  s.max = static_cast<double>(h.max_ns()) / 1000.0;
  s.overruns = overruns;
  s.longest_stall_ms = longest_stall_ms;
  return s;
}

std::string json_entry(const Summary& s, const std::string& violations) {
  char buffer[512];
  std::snprintf(buffer, sizeof(buffer),
                "{\"p50_us\": %.0f, \"p99_us\": %.0f, \"p999_us\": %.0f, \"max_us\": %.1f, \"overruns\": %lld, "
                "\"longest_stall_ms\": %.3f, \"limit_violations\": %s",
                s.p50, s.p99, s.p999, s.max, s.overruns, s.longest_stall_ms, violations.c_str());
  return buffer;
}

}  // namespace

int rt_bench_main(int argc, char** argv) {
  Options options;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> const char* { return i + 1 < argc ? argv[++i] : nullptr; };
    if (arg == "--duration") {
      const char* v = value();
      if (v == nullptr) return usage("--duration needs seconds");
      char* end = nullptr;
      options.duration_s = std::strtod(v, &end);
      if (end == v || *end != '\0' || !(options.duration_s > 0.0) || options.duration_s > 86400.0) {
        return usage("--duration: expected seconds in (0, 86400]");
      }
    } else if (arg == "--load") {
      options.load = true;
    } else if (arg == "--json") {
      const char* v = value();
      if (v == nullptr) return usage("--json needs a file");
      options.json = v;
    } else if (arg == "--rt") {
      const char* v = value();
      if (v == nullptr) return usage("--rt needs enforce, try or off");
      const Status st = control::parse_rt_mode(v, &options.rt);
      if (!st.is_ok()) return usage(st.message().c_str());
    } else if (arg == "--cpu") {
      const char* v = value();
      if (v == nullptr) return usage("--cpu needs a CPU number");
      options.cpu = std::atoi(v);
    } else if (arg == "--model") {
      const char* v = value();
      if (v != nullptr && std::strcmp(v, "panda") == 0) {
        options.model = robot::RobotModel::kPanda;
      } else if (v != nullptr && std::strcmp(v, "fr3") == 0) {
        options.model = robot::RobotModel::kFr3;
      } else {
        return usage("--model: expected panda or fr3");
      }
    } else if (arg == "--policy") {
      const char* v = value();
      if (v == nullptr) return usage("--policy needs a policy file");
      options.policy = v;
    } else if (arg == "--config") {
      const char* v = value();
      if (v == nullptr || (std::strcmp(v, "paper") != 0 && std::strcmp(v, "small") != 0)) {
        return usage("--config: expected paper or small");
      }
      options.config = v;
    } else {
      return usage(("unknown argument '" + arg + "'").c_str());
    }
  }
  const int cpus = static_cast<int>(std::max(1L, sysconf(_SC_NPROCESSORS_ONLN)));
  const int loop_cpu = options.cpu >= 0 ? options.cpu : cpus - 1;
  const int inference_cpu = cpus > 1 ? (loop_cpu == 0 ? 1 : 0) : -1;
  const int seconds = static_cast<int>(std::ceil(options.duration_s));
  constexpr int kPriority = 80;

  const std::string tmp =
      (std::filesystem::temp_directory_path() / ("i2a_rt_bench_" + std::to_string(getpid()))).string();
  // The inference engine, loaded and prepared before anything runs.
  if (Status st = kernels::init_kernels(); !st.is_ok()) {
    std::fprintf(stderr, "i2a rt-bench: %s\n", st.message().c_str());
    return 1;
  }
  std::string synthesised;
  auto loaded = load_engine(options, tmp, &synthesised);
  if (!synthesised.empty()) std::remove(synthesised.c_str());  // mapped; the name is not needed
  if (!loaded.is_ok()) {
    std::fprintf(stderr, "i2a rt-bench: policy %s: %s\n",
                 options.policy.empty() ? ("synthetic " + options.config).c_str() : options.policy.c_str(),
                 loaded.status().message().c_str());
    return 1;
  }
  std::unique_ptr<runtime::Engine> engine = std::move(loaded.value());
  SyntheticInputs inputs = synthetic_inputs(engine->config());
  std::vector<float> prediction(8);

  // Other processes of the same run.
  Child stress;
  if (options.load) {
    stress = spawn({"stress-ng", "--cpu", std::to_string(cpus), "--io", "1", "--vm", "1", "--vm-bytes", "128M",
                    "--timeout", std::to_string(seconds + 2) + "s", "--quiet"},
                   tmp + "_stress.txt");
  }
  Child cyclic = spawn({"cyclictest", "-m", "-q", "-t1", "-a", std::to_string(loop_cpu), "-p", std::to_string(kPriority),
                        "-i", "1000", "-h", "20000", "-D", std::to_string(seconds)},
                       tmp + "_cyclictest.txt");

  // The loop.
  control::MonotonicPacer pacer;
  targets::SimConfig sim_config;
  sim_config.model = robot::franka_arm(options.model);
  sim_config.initial_q = reference(options.model, 0.0);
  sim_config.pacer = &pacer;
  sim_config.max_missed_ticks = 1 << 30;  // counted below as what the FCI would not ride out
  targets::SimTarget sim(sim_config);
  auto loop = std::make_unique<control::ControlLoop>(control::LoopConfig{robot::franka_arm(options.model)});
  std::atomic<bool> done{false};
  control::RtReport rt_report;
  Status rt_status;
  targets::TargetError error = targets::TargetError::kNone;
  std::atomic<int> rt_ready{0};
  std::atomic<int64_t> fci_stops{0};

  class Handler final : public targets::TickHandler {
   public:
    Handler(control::ControlLoop& l, std::atomic<bool>& d, std::atomic<int64_t>& s) : loop(l), done(d), stops(s) {}
    targets::JointCommand on_tick(const targets::RobotState& state, int elapsed) noexcept override {
      const int64_t begin = control::MonotonicPacer::now_ns();
      if (elapsed > 20) stops.fetch_add(1, std::memory_order_relaxed);
      targets::JointCommand c = loop.on_tick(state, elapsed);
      if (done.load(std::memory_order_acquire)) loop.request_finish();
      work.add(control::MonotonicPacer::now_ns() - begin);
      return c;
    }
    control::LatencyHistogram work;  // the loop's own time per tick (1 us bins)
    control::ControlLoop& loop;
    std::atomic<bool>& done;
    std::atomic<int64_t>& stops;
  } handler(*loop, done, fci_stops);

  std::thread rt([&] {
    rt_status = control::setup_realtime(options.rt, loop_cpu, kPriority, &rt_report);
    rt_ready.store(rt_status.is_ok() ? 1 : -1);
    if (!rt_status.is_ok()) return;
    pacer.start();
    error = sim.run(handler);
  });
  while (rt_ready.load() == 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  if (rt_ready.load() < 0) {
    rt.join();
    wait_child(cyclic, true);
    wait_child(stress, true);
    std::fprintf(stderr, "i2a rt-bench: %s\n", rt_status.message().c_str());
    return 1;
  }

  // The inference side on the other core.
  if (inference_cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(inference_cpu, &set);
    pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
  }
  control::ChunkPlanner planner(*loop, control::PlannerConfig{robot::franka_arm(options.model)});
  // Observations keep flowing while an inference runs (a camera stream).
  std::atomic<bool> observing{true};
  std::thread observer([&] {
    while (observing.load(std::memory_order_acquire)) {
      loop->heartbeat();
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  });
  SplitMix64 rng(1);
  long long chunks = 0, planner_errors = 0, inference_errors = 0;
  std::string first_planner_error, first_inference_error;
  std::vector<double> inference_ms;
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(options.duration_s);
  while (std::chrono::steady_clock::now() < end) {
    const control::LoopStatus observed = loop->status();  // the observation
    runtime::NoiseSource noise;
    noise.seed = static_cast<uint64_t>(inference_ms.size()) + 1;
    if (Status st = engine->infer(inputs.in, noise, prediction); !st.is_ok()) {
      if (inference_errors++ == 0) first_inference_error = st.message();
      loop->request_brake();  // a failed inference stops the arm
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      continue;
    }
    inference_ms.push_back(engine->last_timing().total_ms);
    if (observed.mode == control::ControlMode::kBrake) continue;
    std::vector<JointVector> waypoints;
    const double t_obs = static_cast<double>(observed.tick) * 1e-3;
    for (int i = 1; i <= 8; ++i) {
      JointVector q = reference(options.model, t_obs + 0.15 * i);
      for (double& x : q) x += 0.003 * (2 * rng.uniform() - 1);
      waypoints.push_back(q);
    }
    control::SubmitResult result;
    const Status st = planner.submit(waypoints, observed.tick, observed.q, &result);
    if (!st.is_ok()) {
      if (planner_errors++ == 0) first_planner_error = st.message();
    } else if (result.id != 0) {
      ++chunks;
    }
  }
  observing.store(false, std::memory_order_release);
  observer.join();
  done.store(true, std::memory_order_release);
  rt.join();
  wait_child(cyclic, false);
  wait_child(stress, true);

  const control::LoopCounters& counters = loop->counters();
  const bool refused = error != targets::TargetError::kNone;
  // A violation is a command outside the limits reaching the robot: the
  // simulator checks every one and refuses the first (the run ends there).
  // The guard's changes (after a stall, the command is brought back inside
  // the limits) are counted apart: they keep violations from happening.
  const long long violations = refused && error != targets::TargetError::kCommunicationConstraintsViolation ? 1 : 0;
  const long long rate_limited = counters.limit_interventions.load();
  const Summary loop_summary = summarize(pacer.latency(), pacer.overruns(), static_cast<double>(pacer.longest_stall_ns()) / 1e6);
  control::LatencyHistogram cyclic_histogram;
  std::string cyclic_problem;
  const bool have_cyclic = parse_cyclictest(cyclic.output, &cyclic_histogram, &cyclic_problem);
  long long cyclic_overruns = 0;
  // cyclictest's overruns: samples a whole period (1000 us) or more late.
  {
    std::ifstream in(cyclic.output);
    for (std::string line; std::getline(in, line);) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream fields(line);
      long long us = 0, count = 0;
      if (fields >> us >> count && us >= 1000) cyclic_overruns += count;
    }
  }
  const Summary cyclic_summary =
      summarize(cyclic_histogram, cyclic_overruns, static_cast<double>(cyclic_histogram.max_ns()) / 1e6);

  std::printf("i2a rt-bench: %.1f s, loop on CPU %d (%s%s%s), inference on CPU %d%s\n", options.duration_s, loop_cpu,
              rt_report.fifo ? "SCHED_FIFO" : "no SCHED_FIFO", rt_report.memory_locked ? ", mlockall" : "",
              rt_report.pinned ? ", pinned" : "", inference_cpu, options.load ? ", stress-ng on all CPUs" : "");
  if (!rt_report.missing.empty()) std::printf("  real-time set-up incomplete: %s\n", rt_report.missing.c_str());
  std::printf("  %-11s %8s %8s %8s %10s %9s %12s\n", "", "p50 us", "p99 us", "p99.9 us", "max us", "overruns",
              "stall ms");
  auto row = [](const char* name, const Summary& s) {
    std::printf("  %-11s %8.0f %8.0f %8.0f %10.1f %9lld %12.3f\n", name, s.p50, s.p99, s.p999, s.max, s.overruns,
                s.longest_stall_ms);
  };
  row("loop", loop_summary);
  if (have_cyclic) {
    row("cyclictest", cyclic_summary);
    std::printf("  loop p99 / cyclictest p99 = %.2f (target <= 1.2)\n",
                cyclic_summary.p99 > 0 ? loop_summary.p99 / cyclic_summary.p99 : 0.0);
  } else {
    std::printf("  cyclictest: %s\n", cyclic_problem.c_str());
  }
  std::printf("  loop work per tick (ControlLoop::on_tick): p50 <= %.0f us, p99 <= %.0f us, max %.1f us\n",
              handler.work.percentile_us(0.5), handler.work.percentile_us(0.99),
              static_cast<double>(handler.work.max_ns()) / 1000.0);
  std::printf("  ticks %lld, missed %lld, stalls the FCI would stop on (>= 20 missed) %lld\n",
              static_cast<long long>(counters.ticks.load()), static_cast<long long>(counters.missed_ticks.load()),
              static_cast<long long>(fci_stops.load()));
  std::printf("  chunks handed over %lld (switched %lld, stale %lld, mismatched %lld), planner errors %lld%s%s\n", chunks,
              static_cast<long long>(counters.chunks_switched.load()), static_cast<long long>(counters.chunks_stale.load()),
              static_cast<long long>(counters.chunks_mismatched.load()), planner_errors,
              first_planner_error.empty() ? "" : ": ", first_planner_error.c_str());
  std::printf("  limit violations %lld (simulator: %s); commands the rate limiter brought inside the limits %lld\n",
              violations, refused ? targets::target_error_name(error) : "none", rate_limited);
  std::sort(inference_ms.begin(), inference_ms.end());
  const auto inference_at = [&](double p) {
    return inference_ms.empty() ? 0.0
                                : inference_ms[std::min(inference_ms.size() - 1,
                                                        static_cast<size_t>(p * static_cast<double>(inference_ms.size() - 1) + 0.5))];
  };
  const std::string policy_name = options.policy.empty() ? "synthetic " + options.config : options.policy;
  std::printf("  inference (%s, 1 thread): %zu runs, median %.1f ms, max %.1f ms, errors %lld%s%s\n", policy_name.c_str(),
              inference_ms.size(), inference_at(0.5), inference_ms.empty() ? 0.0 : inference_ms.back(), inference_errors,
              first_inference_error.empty() ? "" : ": ", first_inference_error.c_str());
  if (refused) {
    // The error report: the last ticks before the stop, written after it.
    const std::string report = (options.json.empty() ? std::string("i2a_rt_bench") : options.json) + ".ticks.csv";
    const Status written = loop->log().write_csv(report, targets::target_error_name(error));
    std::printf("  error report (last %d ticks): %s\n", loop->log().size(),
                written.is_ok() ? report.c_str() : written.message().c_str());
  }

  if (!options.json.empty()) {
    std::FILE* f = std::fopen(options.json.c_str(), "w");
    if (f == nullptr) {
      std::fprintf(stderr, "i2a rt-bench: cannot write '%s': %s\n", options.json.c_str(), std::strerror(errno));
      return 1;
    }
    std::fprintf(f, "{\n  \"duration_s\": %.3f,\n  \"load\": %s,\n  \"model\": \"%s\",\n", options.duration_s,
                 options.load ? "true" : "false", robot::robot_model_name(options.model));
    std::fprintf(f, "  \"realtime\": {\"sched_fifo\": %s, \"mlockall\": %s, \"pinned\": %s, \"cpu\": %d},\n",
                 rt_report.fifo ? "true" : "false", rt_report.memory_locked ? "true" : "false",
                 rt_report.pinned ? "true" : "false", loop_cpu);
    std::fprintf(f,
                 "  \"loop\": %s, \"ticks\": %lld, \"missed_ticks\": %lld, \"fci_would_stop\": %lld, "
                 "\"chunks_switched\": %lld, \"chunks_stale\": %lld, \"rate_limited_ticks\": %lld, "
                 "\"tick_work_p99_us\": %.0f, \"tick_work_max_us\": %.1f, \"simulator_error\": \"%s\"},\n",
                 json_entry(loop_summary, std::to_string(violations)).c_str(),
                 static_cast<long long>(counters.ticks.load()), static_cast<long long>(counters.missed_ticks.load()),
                 static_cast<long long>(fci_stops.load()), static_cast<long long>(counters.chunks_switched.load()),
                 static_cast<long long>(counters.chunks_stale.load()), rate_limited, handler.work.percentile_us(0.99),
                 static_cast<double>(handler.work.max_ns()) / 1000.0, refused ? targets::target_error_name(error) : "none");
    std::fprintf(f,
                 "  \"inference\": {\"policy\": \"%s\", \"threads\": 1, \"runs\": %zu, \"median_ms\": %.3f, "
                 "\"max_ms\": %.3f, \"errors\": %lld},\n",
                 policy_name.c_str(), inference_ms.size(), inference_at(0.5),
                 inference_ms.empty() ? 0.0 : inference_ms.back(), inference_errors);
    if (have_cyclic) {
      std::fprintf(f, "  \"cyclictest\": %s}\n}\n", json_entry(cyclic_summary, "null").c_str());
    } else {
      std::fprintf(f, "  \"cyclictest\": null\n}\n");
    }
    std::fclose(f);
  }
  std::remove(cyclic.output.c_str());
  if (options.load) std::remove(stress.output.c_str());
  return refused ? 1 : 0;
}

}  // namespace i2a::cli
