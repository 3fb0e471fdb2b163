// Test and bench support: the simulated motors (i2a-can-sim-motors, path in
// I2A_SIM_MOTORS, arm config in I2A_ARM_CONFIG) as a child process on
// vcan0, started and waited for ("sim-motors: ready"), ended with SIGTERM.
#pragma once

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

namespace i2a::can::testing {

class SimMotorsProcess {
 public:
  explicit SimMotorsProcess(const std::string& fault) {
    const char* exe = std::getenv("I2A_SIM_MOTORS");
    const char* config = std::getenv("I2A_ARM_CONFIG");
    if (exe == nullptr || config == nullptr) return;
    int out[2];
    if (pipe(out) != 0) return;
    pid_ = fork();
    if (pid_ == 0) {
      dup2(out[1], 1);
      close(out[0]);
      std::vector<const char*> args = {exe, "--config", config, "--interface", "vcan0"};
      if (!fault.empty()) {
        args.push_back("--fault");
        args.push_back(fault.c_str());
      }
      args.push_back(nullptr);
      execv(exe, const_cast<char* const*>(args.data()));
      _exit(127);
    }
    close(out[1]);
    // Wait for "sim-motors: ready" so no command is sent before the motors listen.
    char line[256];
    FILE* f = fdopen(out[0], "r");
    ready_ = f != nullptr && std::fgets(line, sizeof(line), f) != nullptr &&
             std::string(line).find("ready") != std::string::npos;
    output_ = f;
  }
  ~SimMotorsProcess() {
    if (pid_ > 0) {
      kill(pid_, SIGTERM);
      int status = 0;
      waitpid(pid_, &status, 0);
    }
    if (output_ != nullptr) std::fclose(output_);
  }
  bool ready() const { return ready_; }

 private:
  pid_t pid_ = -1;
  bool ready_ = false;
  FILE* output_ = nullptr;
};

}  // namespace i2a::can::testing
