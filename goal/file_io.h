// Whole-file reads and all-or-nothing writes for the goal stage's inputs and
// outputs.
//
// read_file_bytes() refuses files larger than `max_bytes` before reading.
// StagedOutputs collects every output file in memory-backed temporaries
// ("<name>.partial" beside the target) and only renames them into place in
// commit(), after all of them were written; on any failure, or if commit()
// is never called, the temporaries are removed and no target is touched.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "common/status.h"

namespace i2a::goal {

Status read_file_bytes(const std::string& path, size_t max_bytes, std::string* out);

class StagedOutputs {
 public:
  explicit StagedOutputs(std::string directory) : dir_(std::move(directory)) {}
  ~StagedOutputs();
  StagedOutputs(const StagedOutputs&) = delete;
  StagedOutputs& operator=(const StagedOutputs&) = delete;

  // Writes `bytes` to "<dir>/<name>.partial"; creates <dir> if needed.
  Status stage(const std::string& name, const std::string& bytes);
  // Stages an already-written temporary (e.g. from cv::imwrite) by name.
  std::string partial_path(const std::string& name) const;
  Status adopt(const std::string& name);
  // Renames every staged file into place.
  Status commit();

 private:
  std::string dir_;
  std::vector<std::string> names_;
  bool committed_ = false;
};

}  // namespace i2a::goal
