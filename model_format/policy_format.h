// Byte-level constants of the policy file format (SPEC.md §1), shared by the
// reader and the writer.
#pragma once

#include <cstddef>
#include <cstdint>

namespace i2a::model_format::wire {

constexpr char kMagic[8] = {'I', '2', 'A', 'P', 'O', 'L', 'C', 'Y'};
constexpr uint16_t kVersionMajor = 1;
// 1.1 adds the architecture "imagine2act_vector_token" and its two tensors,
// 1.2 "imagine2act_goal_anchor" and its embedding; files are written with
// the lowest minor that holds them (the 1.0 architectures still as 1.0).
constexpr uint16_t kVersionMinor = 2;
constexpr uint32_t kByteOrderMark = 0x01020304u;
constexpr uint32_t kHeaderSize = 128;
constexpr uint32_t kAlignment = 64;
constexpr size_t kMaxNameLength = 255;

// Header field offsets.
constexpr size_t kOffMagic = 0;
constexpr size_t kOffVersionMajor = 8;
constexpr size_t kOffVersionMinor = 10;
constexpr size_t kOffByteOrderMark = 12;
constexpr size_t kOffHeaderSize = 16;
constexpr size_t kOffAlignment = 20;
constexpr size_t kOffFileSize = 24;
constexpr size_t kOffMetadataOffset = 32;
constexpr size_t kOffMetadataSize = 40;
constexpr size_t kOffMetadataCount = 48;
constexpr size_t kOffTableOffset = 56;
constexpr size_t kOffTableSize = 64;
constexpr size_t kOffTensorCount = 72;
constexpr size_t kOffDataOffset = 80;
constexpr size_t kOffDataSize = 88;
constexpr size_t kOffMetaChecksum = 96;
constexpr size_t kOffDataChecksum = 104;
constexpr size_t kOffFlags = 112;
constexpr size_t kOffHeaderChecksum = 120;

constexpr uint64_t align_up(uint64_t v) { return (v + (kAlignment - 1)) & ~uint64_t{kAlignment - 1}; }

}  // namespace i2a::model_format::wire
