// One named corrupt-file case per reader error (SPEC.md §4): each case breaks
// one thing in an otherwise valid tiny policy and checks the exact message.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <string>

#include "model_format/policy_format.h"
#include "tests/model_format/policy_test_util.h"

namespace i2a::model_format {
namespace {

using namespace testing;
using namespace wire;

struct CorruptCase {
  const char* name;
  // Edits the structured policy before serialisation (may be empty).
  std::function<void(TinyPolicy*)> edit_policy;
  // Edits the serialised bytes (may be empty).
  std::function<void(std::vector<uint8_t>*)> edit_bytes;
  const char* expected;  // substring of the reader's message
};

RawMetadata* meta(TinyPolicy* p, const std::string& key) {
  for (RawMetadata& m : p->metadata)
    if (m.key == key) return &m;
  ADD_FAILURE() << "no key " << key;
  return &p->metadata[0];
}

WriterTensor* tensor(TinyPolicy* p, const std::string& name) {
  for (WriterTensor& t : p->tensors)
    if (t.name == name) return &t;
  ADD_FAILURE() << "no tensor " << name;
  return &p->tensors[0];
}

void set_u32(RawMetadata* m, uint32_t v) { std::memcpy(m->value.data(), &v, 4); }
void set_string(RawMetadata* m, const std::string& s) {
  m->value.assign(s.begin(), s.end());
  m->count = static_cast<uint32_t>(s.size());
}

// Offset of the first metadata entry's fields (key "backbone.bn_folded").
constexpr size_t kFirstKeyLen = kHeaderSize;
size_t first_entry_type_offset(const std::vector<uint8_t>& b) { return kHeaderSize + 2 + peek<uint16_t>(b, kFirstKeyLen); }
size_t table_offset(const std::vector<uint8_t>& b) { return peek<uint64_t>(b, kOffTableOffset); }
size_t first_tensor_field(const std::vector<uint8_t>& b) { return table_offset(b) + 2 + peek<uint16_t>(b, table_offset(b)); }

const std::vector<CorruptCase>& cases() {
  static const std::vector<CorruptCase> kCases = {
      // Header framing.
      {"shorter_than_header", {}, [](auto* b) { b->resize(100); }, "shorter than the 128-byte header"},
      {"bad_magic", {}, [](auto* b) { (*b)[0] = 'X'; fix_checksums(b); }, "bad magic"},
      {"wrong_byte_order", {}, [](auto* b) { poke<uint32_t>(b, kOffByteOrderMark, 0x04030201u); fix_checksums(b); }, "byte-order mark is 0x0000000004030201"},
      {"future_major_version", {}, [](auto* b) { poke<uint16_t>(b, kOffVersionMajor, 2); fix_checksums(b); }, "format version 2.0 is not supported"},
      {"future_minor_version", {}, [](auto* b) { poke<uint16_t>(b, kOffVersionMinor, 3); fix_checksums(b); }, "format version 1.3 is not supported"},
      {"header_checksum", {}, [](auto* b) { (*b)[kOffFileSize] ^= 1; }, "header checksum mismatch"},
      {"bad_header_size", {}, [](auto* b) { poke<uint32_t>(b, kOffHeaderSize, 256); fix_checksums(b); }, "header_size is 256, expected 128"},
      {"bad_alignment", {}, [](auto* b) { poke<uint32_t>(b, kOffAlignment, 32); fix_checksums(b); }, "alignment is 32, expected 64"},
      {"nonzero_flags", {}, [](auto* b) { poke<uint64_t>(b, kOffFlags, 1); fix_checksums(b); }, "flags are 0x0000000000000001"},
      {"truncated_file", {}, [](auto* b) { b->resize(b->size() - 64); }, "(truncated)"},
      {"trailing_bytes", {}, [](auto* b) { b->resize(b->size() + 64, 0); }, "(trailing bytes)"},
      {"metadata_offset", {}, [](auto* b) { poke<uint64_t>(b, kOffMetadataOffset, 192); fix_checksums(b); }, "metadata_offset is 192, expected 128"},
      {"metadata_past_end", {}, [](auto* b) { poke<uint64_t>(b, kOffMetadataSize, ~0ULL - 64); fix_checksums(b); }, "metadata section"},
      {"table_offset", {}, [](auto* b) { poke<uint64_t>(b, kOffTableOffset, table_offset(*b) + 64); fix_checksums(b); }, "table_offset is"},
      {"table_past_end", {}, [](auto* b) { poke<uint64_t>(b, kOffTableSize, 1ULL << 62); fix_checksums(b); }, "tensor table (4611686018427387904 bytes) runs past"},
      {"data_offset", {}, [](auto* b) { poke<uint64_t>(b, kOffDataOffset, peek<uint64_t>(*b, kOffDataOffset) + 64); fix_checksums(b); }, "data_offset is"},
      {"data_size", {}, [](auto* b) { poke<uint64_t>(b, kOffDataSize, 64); fix_checksums(b); }, "data_size is 64, expected"},
      {"metadata_padding", {}, [](auto* b) { (*b)[table_offset(*b) - 1] = 1; fix_checksums(b); }, "non-zero padding after the metadata section"},
      {"table_padding", {}, [](auto* b) { (*b)[peek<uint64_t>(*b, kOffDataOffset) - 1] = 1; fix_checksums(b); }, "non-zero padding after the tensor table"},
      // Checksums of the sections.
      {"metadata_checksum", {}, [](auto* b) { (*b)[kHeaderSize + 5] ^= 0x20; }, "metadata/table checksum mismatch"},
      {"data_checksum", {}, [](auto* b) { (*b)[b->size() - 1] ^= 1; }, "data checksum mismatch"},
      // Metadata framing and content.
      {"metadata_count_implausible", {}, [](auto* b) { poke<uint64_t>(b, kOffMetadataCount, 1000000); fix_checksums(b); }, "metadata_count 1000000 is implausible"},
      {"metadata_entry_truncated", {}, [](auto* b) { poke<uint64_t>(b, kOffMetadataCount, 47); fix_checksums(b); }, "metadata entry 46: truncated"},
      {"metadata_trailing", {}, [](auto* b) { poke<uint64_t>(b, kOffMetadataCount, 45); fix_checksums(b); }, "bytes after its last entry"},
      {"metadata_key_syntax", [](TinyPolicy* p) { p->metadata[0].key = "Backbone.bn_folded"; }, {}, "key is not of [a-z0-9_.]"},
      {"metadata_unknown_type", {}, [](auto* b) { (*b)[first_entry_type_offset(*b)] = 9; fix_checksums(b); }, "unknown value type 9"},
      {"metadata_reserved", {}, [](auto* b) { (*b)[first_entry_type_offset(*b) + 1] = 1; fix_checksums(b); }, "reserved byte is not 0"},
      {"metadata_value_past_section", {}, [](auto* b) { poke<uint32_t>(b, first_entry_type_offset(*b) + 2, 1u << 30); fix_checksums(b); }, "runs past the section"},
      {"metadata_unsorted", [](TinyPolicy* p) { std::swap(p->metadata[0], p->metadata[1]); }, {}, "keys must be unique and sorted"},
      {"metadata_duplicate", [](TinyPolicy* p) { p->metadata.insert(p->metadata.begin() + 1, p->metadata[0]); }, {}, "keys must be unique and sorted"},
      {"metadata_unknown_key", [](TinyPolicy* p) { p->metadata.push_back({"zzz.extra", ValueType::kU32, 1, {0, 0, 0, 0}}); }, {}, "metadata 'zzz.extra': unknown key"},
      {"metadata_missing_key", [](TinyPolicy* p) { p->metadata.erase(p->metadata.begin()); }, {}, "metadata 'backbone.bn_folded': missing"},
      {"metadata_wrong_type", [](TinyPolicy* p) { RawMetadata* m = meta(p, "model.nhist"); m->type = ValueType::kF32; }, {}, "metadata 'model.nhist': expected type u32, got f32"},
      {"metadata_wrong_count", [](TinyPolicy* p) { RawMetadata* m = meta(p, "model.image_size"); m->count = 1; m->value.resize(4); }, {}, "metadata 'model.image_size': expected 2 element(s), got 1"},
      {"metadata_bad_bool", [](TinyPolicy* p) { meta(p, "model.use_instruction")->value[0] = 2; }, {}, "bool must be 0 or 1"},
      {"metadata_bad_choice", [](TinyPolicy* p) { set_string(meta(p, "model.quaternion_order"), "zyxw"); }, {}, "'zyxw' is not one of 'xyzw', 'wxyz'"},
      {"metadata_bad_fixed_string", [](TinyPolicy* p) { set_string(meta(p, "diffusion.prediction_type"), "v_prediction"); }, {}, "'v_prediction' is not one of 'epsilon'"},
      {"metadata_non_finite", [](TinyPolicy* p) { double v = std::numeric_limits<double>::quiet_NaN(); std::memcpy(meta(p, "workspace.bounds")->value.data(), &v, 8); }, {}, "metadata 'workspace.bounds': element 0 must be finite"},
      {"config_heads_do_not_divide", [](TinyPolicy* p) { set_u32(meta(p, "model.num_heads"), 5); }, {}, "metadata 'model.num_heads': 5 does not divide embedding_dim 12"},
      {"config_bounds_inverted", [](TinyPolicy* p) { double v = 9.0; std::memcpy(meta(p, "workspace.bounds")->value.data(), &v, 8); }, {}, "min must be < max on axis x"},
      {"config_image_not_multiple_of_32", [](TinyPolicy* p) { set_u32(meta(p, "model.image_size"), 48); }, {}, "height must be a multiple of 32"},
      {"config_relative", [](TinyPolicy* p) { meta(p, "model.relative")->value[0] = 1; }, {}, "relative actions are not supported"},
      {"config_token_contradicts_arch", [](TinyPolicy* p) { meta(p, "model.transformation_token")->value[0] = 0; }, {}, "contradicts general.architecture 'imagine2act'"},
      {"config_bn_not_folded", [](TinyPolicy* p) { meta(p, "backbone.bn_folded")->value[0] = 0; }, {}, "must be true: format 1.0 stores folded BatchNorm only"},
      {"config_bad_sha256", [](TinyPolicy* p) { set_string(meta(p, "general.source_sha256"), "abc"); }, {}, "must be 64 lowercase hex digits"},
      // Tensor table framing.
      {"tensor_count_too_large", {}, [](auto* b) { poke<uint64_t>(b, kOffTensorCount, 1ULL << 40); fix_checksums(b); }, "does not fit a table of"},
      {"tensor_entry_truncated", {}, [](auto* b) { poke<uint64_t>(b, kOffTensorCount, peek<uint64_t>(*b, kOffTensorCount) + 1); fix_checksums(b); }, "truncated or bad name length"},
      {"tensor_table_trailing", {}, [](auto* b) { poke<uint64_t>(b, kOffTensorCount, peek<uint64_t>(*b, kOffTensorCount) - 1); fix_checksums(b); }, "tensor table has"},
      {"tensor_name_syntax", [](TinyPolicy* p) { p->tensors[0].name = "encoder.backbone.conv1 weight"; }, {}, "name is not of [A-Za-z0-9_.]"},
      {"tensor_duplicate_name", [](TinyPolicy* p) { p->tensors[1].name = p->tensors[0].name; }, {}, "tensor 'encoder.backbone.conv1.weight': duplicate name"},
      {"tensor_unknown_dtype", {}, [](auto* b) { (*b)[first_tensor_field(*b)] = 42; fix_checksums(b); }, "unknown dtype 42"},
      {"tensor_packed_layout", {}, [](auto* b) { (*b)[first_tensor_field(*b) + 1] = 3; fix_checksums(b); }, "layout 3 is reserved for packed weights"},
      {"tensor_ndim_too_large", {}, [](auto* b) { (*b)[first_tensor_field(*b) + 2] = 9; fix_checksums(b); }, "ndim 9 exceeds 8"},
      {"tensor_reserved", {}, [](auto* b) { (*b)[first_tensor_field(*b) + 3] = 1; fix_checksums(b); }, "tensor 'encoder.backbone.conv1.weight': reserved byte is not 0"},
      {"tensor_zero_dim", {}, [](auto* b) { poke<uint64_t>(b, first_tensor_field(*b) + 4, 0); fix_checksums(b); }, "dimension 0 is 0"},
      {"tensor_dim_overflow", {}, [](auto* b) { poke<uint64_t>(b, first_tensor_field(*b) + 4, 1ULL << 62); fix_checksums(b); }, "tensor 'encoder.backbone.conv1.weight': element count overflows"},
      {"tensor_size_mismatch", {}, [](auto* b) { poke<uint64_t>(b, first_tensor_field(*b) + 4 + 32 + 8, 8); fix_checksums(b); }, "tensor 'encoder.backbone.conv1.weight': size is 8 bytes"},
      {"tensor_offset_not_running_sum", {}, [](auto* b) { poke<uint64_t>(b, first_tensor_field(*b) + 4 + 32, 64); fix_checksums(b); }, "offset is 64, expected the running padded sum 0"},
      {"tensor_data_past_section", {}, [](auto* b) {
         poke<uint64_t>(b, first_tensor_field(*b) + 4, 1000);
         poke<uint64_t>(b, first_tensor_field(*b) + 4 + 40, 108000);
         fix_checksums(b); }, "tensor 'encoder.backbone.conv1.weight': data [0, +108000) runs past the data section"},
      {"tensor_padding_nonzero", {}, [](auto* b) { (*b)[peek<uint64_t>(*b, kOffDataOffset) + 108] = 1; fix_checksums(b); }, "tensor 'encoder.backbone.conv1.weight': non-zero padding after its data"},
      // Architecture: the tensor set and shapes the metadata implies.
      {"layout_missing_tensor", [](TinyPolicy* p) { p->tensors.erase(p->tensors.begin() + 5); }, {}, "tensor 'encoder.backbone.conv3.bias': missing (required by imagine2act"},
      {"layout_unexpected_tensor", [](TinyPolicy* p) { p->tensors.push_back({"encoder.goal_gripper_embed.weight", DType::kF32, {1, 12}, std::vector<uint8_t>(48, 0)}); }, {}, "tensor 'encoder.goal_gripper_embed.weight': unexpected"},
      {"layout_wrong_shape", [](TinyPolicy* p) { WriterTensor* t = tensor(p, "prediction_head.traj_encoder.weight"); t->shape = {9, 12}; }, {}, "tensor 'prediction_head.traj_encoder.weight': expected f32 shape (12, 9), got f32 shape (9, 12)"},
      {"layout_wrong_dtype", [](TinyPolicy* p) { WriterTensor* t = tensor(p, "prediction_head.traj_encoder.bias"); t->dtype = DType::kI32; }, {}, "expected f32 shape (12,), got i32 shape (12,)"},
      {"layout_arch_mismatch", [](TinyPolicy* p) { set_string(meta(p, "general.architecture"), "diffuser_actor"); meta(p, "model.transformation_token")->value[0] = 0; }, {}, "tensor 'prediction_head.curr_gripper_emb.0.weight': expected f32 shape (12, 24), got f32 shape (12, 36)"},
      // Values.
      {"weight_nan", [](TinyPolicy* p) { float v = std::numeric_limits<float>::quiet_NaN(); std::memcpy(tensor(p, "prediction_head.time_emb.1.weight")->bytes.data() + 8, &v, 4); }, {}, "tensor 'prediction_head.time_emb.1.weight': element 2 is NaN"},
      {"weight_inf", [](TinyPolicy* p) { float v = -std::numeric_limits<float>::infinity(); std::memcpy(tensor(p, "diffusion.rotation.betas")->bytes.data(), &v, 4); }, {}, "tensor 'diffusion.rotation.betas': element 0 is Inf"},
  };
  return kCases;
}

class CorruptFile : public ::testing::TestWithParam<size_t> {};

TEST_P(CorruptFile, IsRejectedWithItsNamedError) {
  const CorruptCase& c = cases()[GetParam()];
  TinyPolicy policy = make_tiny_policy();
  if (c.edit_policy) c.edit_policy(&policy);
  std::vector<uint8_t> bytes = policy.bytes();
  if (c.edit_bytes) c.edit_bytes(&bytes);
  const std::string error = load_error(bytes);
  EXPECT_NE(error.find(c.expected), std::string::npos) << "case " << c.name << "\n  expected: " << c.expected << "\n  got:      '" << error << "'";
}

INSTANTIATE_TEST_SUITE_P(Reader, CorruptFile, ::testing::Range<size_t>(0, cases().size()),
                         [](const ::testing::TestParamInfo<size_t>& param_info) { return std::string(cases()[param_info.param].name); });

TEST(CorruptFile, UnmodifiedTinyPolicyLoads) { EXPECT_EQ(load_error(make_tiny_policy().bytes()), ""); }

TEST(CorruptFile, EveryTruncationIsRejected) {
  const std::vector<uint8_t> bytes = make_tiny_policy().bytes();
  ASSERT_LT(bytes.size(), 200000u) << "tiny policy grew; truncation sweep would be slow";
  for (size_t n = 0; n < bytes.size(); ++n) {
    const std::string error = load_error(std::span(bytes.data(), n));
    ASSERT_FALSE(error.empty()) << "truncation to " << n << " of " << bytes.size() << " bytes was accepted";
    ASSERT_TRUE(error.find("truncated") != std::string::npos || error.find("shorter than") != std::string::npos)
        << "truncation to " << n << " bytes gave: " << error;
  }
  std::printf("all %zu truncations of the %zu-byte tiny policy rejected\n", bytes.size(), bytes.size());
}

TEST(CorruptFile, EveryHeaderBitFlipIsRejected) {
  const std::vector<uint8_t> bytes = make_tiny_policy().bytes();
  for (size_t bit = 0; bit < kHeaderSize * 8; ++bit) {
    std::vector<uint8_t> b = bytes;
    b[bit / 8] ^= static_cast<uint8_t>(1u << (bit % 8));
    ASSERT_FALSE(load_error(b).empty()) << "flip of header bit " << bit << " was accepted";
  }
}

}  // namespace
}  // namespace i2a::model_format
