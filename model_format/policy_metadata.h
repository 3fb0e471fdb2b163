// The metadata key set of format 1.0 (SPEC.md §2) and its mapping onto
// PolicyConfig, in one table so the writer and the reader cannot disagree.
#pragma once

#include <span>
#include <string_view>
#include <vector>

#include "common/status.h"
#include "model_format/policy_config.h"
#include "model_format/policy_file.h"
#include "model_format/policy_writer.h"

namespace i2a::model_format {

// Every key of format 1.0, sorted bytewise.
std::vector<std::string_view> metadata_keys();

// Fills *config from entries already checked for framing, syntax and order.
// Fails on a missing, unknown, mistyped or out-of-range key, naming it.
Status metadata_to_config(std::span<const MetadataEntry> entries, PolicyConfig* config);

}  // namespace i2a::model_format
