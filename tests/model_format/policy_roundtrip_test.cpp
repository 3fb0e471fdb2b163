// Writer -> reader round trips, determinism, atomic writes, the mmap path,
// and the noise schedules against the official tables.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "common/npy.h"
#include "model_format/noise_schedule.h"
#include "model_format/policy_layout.h"
#include "model_format/policy_format.h"
#include "model_format/policy_metadata.h"
#include "model_format/synthetic_policy.h"
#include "tests/model_format/policy_test_util.h"
#include "tests/test_paths.h"

namespace i2a::model_format {
namespace {

using namespace testing;

std::filesystem::path temp_dir() {
  auto dir = std::filesystem::temp_directory_path() / ("i2a_mf_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir;
}

std::vector<uint8_t> read_all(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(PolicyRoundTrip, ConfigAndTensorsSurvive) {
  TinyPolicy p = make_tiny_policy(3);
  const std::vector<uint8_t> bytes = p.bytes();
  AlignedBytes aligned(bytes);
  auto file = PolicyFile::from_bytes(aligned.span());
  ASSERT_TRUE(file.is_ok()) << file.status().message();
  const PolicyConfig& c = file.value()->config();
  EXPECT_EQ(c.embedding_dim, 12u);
  EXPECT_EQ(c.num_heads, 2u);
  EXPECT_EQ(c.image_height, 32u);
  EXPECT_EQ(c.backbone_layers[2], 1u);
  EXPECT_EQ(c.bounds_max[2], p.config.bounds_max[2]);
  EXPECT_EQ(c.source_sha256, p.config.source_sha256);
  ASSERT_EQ(file.value()->tensors().size(), p.tensors.size());
  for (const WriterTensor& t : p.tensors) {
    const TensorView* v = file.value()->find(t.name);
    ASSERT_NE(v, nullptr) << t.name;
    ASSERT_EQ(v->size, t.bytes.size());
    EXPECT_EQ(reinterpret_cast<uintptr_t>(v->data) % 64, 0u) << t.name << " is not 64-byte aligned";
    EXPECT_EQ(std::memcmp(v->data, t.bytes.data(), t.bytes.size()), 0) << t.name;
  }
  EXPECT_EQ(file.value()->find("no.such.tensor"), nullptr);
}

TEST(PolicyRoundTrip, MetadataKeySetIsTheSpecs) {
  // SPEC.md §2 lists 46 keys; the table, the writer and the reader share it.
  EXPECT_EQ(metadata_keys().size(), 46u);
  const auto md = config_to_metadata(tiny_config());
  ASSERT_EQ(md.size(), metadata_keys().size());
  for (size_t i = 1; i < md.size(); ++i) EXPECT_LT(md[i - 1].key, md[i].key);
}

TEST(PolicyRoundTrip, EveryArchitectureWithAndWithoutInstruction) {
  for (auto arch : {Architecture::kImagine2Act, Architecture::kDiffuserActor, Architecture::kImagine2ActVectorToken,
                    Architecture::kImagine2ActGoalAnchor}) {
    for (bool instr : {true, false}) {
      PolicyConfig c = tiny_config();
      c.architecture = arch;
      c.use_instruction = instr;
      if (!instr) c.vl_attention_layers = c.lang_attention_layers = 0;
      auto tensors = synthesize_tensors(&c, 1);
      AlignedBytes aligned(serialize_policy(config_to_metadata(c), tensors));
      auto file = PolicyFile::from_bytes(aligned.span());
      ASSERT_TRUE(file.is_ok()) << architecture_name(arch) << " instruction=" << instr << ": " << file.status().message();
      EXPECT_EQ(file.value()->config().architecture, arch);
      EXPECT_EQ(file.value()->find("encoder.transform_len_agg.weight") != nullptr, arch != Architecture::kDiffuserActor);
      EXPECT_EQ(file.value()->find("encoder.transform_vector_encoder.0.weight") != nullptr,
                arch == Architecture::kImagine2ActVectorToken || arch == Architecture::kImagine2ActGoalAnchor);
      EXPECT_EQ(file.value()->find("prediction_head.goal_anchor_encoder.weight") != nullptr,
                arch == Architecture::kImagine2ActGoalAnchor);
      EXPECT_EQ(file.value()->find("encoder.instruction_encoder.weight") != nullptr, instr);
      // The official architectures stay format 1.0 (older readers open
      // them); the vector-token variant needs 1.1, the goal anchors 1.2.
      EXPECT_EQ(file.value()->summary().version_minor, arch == Architecture::kImagine2ActVectorToken ? 1
                                                       : arch == Architecture::kImagine2ActGoalAnchor ? 2
                                                                                                      : 0);
    }
  }
}

// A variant's file whose header claims one minor version less than the
// variant needs is refused, with both versions and the variant named.
void expect_refused_below_its_minor(Architecture arch, uint16_t minor, const std::string& message) {
  PolicyConfig c = tiny_config();
  c.architecture = arch;
  auto tensors = synthesize_tensors(&c, 1);
  std::vector<uint8_t> bytes = serialize_policy(config_to_metadata(c), tensors);
  ASSERT_EQ(peek<uint16_t>(bytes, wire::kOffVersionMinor), minor);
  poke<uint16_t>(&bytes, wire::kOffVersionMinor, static_cast<uint16_t>(minor - 1));
  fix_checksums(&bytes);
  AlignedBytes aligned(bytes);
  auto file = PolicyFile::from_bytes(aligned.span());
  ASSERT_FALSE(file.is_ok());
  EXPECT_NE(file.status().message().find(message), std::string::npos) << file.status().message();
}

TEST(PolicyRoundTrip, VectorTokenInAFileThatSays10IsRefusedByName) {
  expect_refused_below_its_minor(Architecture::kImagine2ActVectorToken, 1,
                                 "'imagine2act_vector_token' needs format 1.1, the file says 1.0");
}

TEST(PolicyRoundTrip, GoalAnchorsInAFileThatSays11AreRefusedByName) {
  expect_refused_below_its_minor(Architecture::kImagine2ActGoalAnchor, 2,
                                 "'imagine2act_goal_anchor' needs format 1.2, the file says 1.1");
}

TEST(PolicyRoundTrip, SynthIsDeterministicAndSeedMatters) {
  EXPECT_EQ(make_tiny_policy(5).bytes(), make_tiny_policy(5).bytes());
  EXPECT_NE(make_tiny_policy(5).bytes(), make_tiny_policy(6).bytes());
}

TEST(PolicyRoundTrip, WriteIsAtomicAndOpenMapsTheFile) {
  const auto dir = temp_dir();
  const auto path = dir / "tiny.i2a";
  TinyPolicy p = make_tiny_policy(2);
  ASSERT_TRUE(write_policy_file(path.string(), p.config, p.tensors).is_ok());
  EXPECT_FALSE(std::filesystem::exists(path.string() + ".tmp"));
  EXPECT_EQ(read_all(path), p.bytes());
  auto file = PolicyFile::open(path.string());
  ASSERT_TRUE(file.is_ok()) << file.status().message();
  EXPECT_EQ(file.value()->summary().file_size, p.bytes().size());
  std::filesystem::remove_all(dir);
}

TEST(PolicyRoundTrip, OpenNamesThePathOnError) {
  auto missing = PolicyFile::open("/nonexistent/dir/policy.i2a");
  ASSERT_FALSE(missing.is_ok());
  EXPECT_NE(missing.status().message().find("policy '/nonexistent/dir/policy.i2a': cannot open"), std::string::npos);
  const auto dir = temp_dir();
  std::ofstream(dir / "empty.i2a").close();
  auto empty = PolicyFile::open((dir / "empty.i2a").string());
  ASSERT_FALSE(empty.is_ok());
  EXPECT_NE(empty.status().message().find("shorter than the 128-byte header"), std::string::npos);
  auto directory = PolicyFile::open(dir.string());
  ASSERT_FALSE(directory.is_ok());
  EXPECT_NE(directory.status().message().find("not a regular file"), std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST(PolicyRoundTrip, WriterRefusesATensorSetTheReaderWouldReject) {
  TinyPolicy p = make_tiny_policy();
  p.tensors.pop_back();
  const Status st = write_policy_file("/tmp/never_written.i2a", p.config, p.tensors);
  EXPECT_FALSE(st.is_ok());
  EXPECT_FALSE(std::filesystem::exists("/tmp/never_written.i2a"));
}

TEST(PolicyRoundTrip, PaperLayoutHasThePaperParameterCount) {
  uint64_t params = 0, backbone = 0;
  for (const ExpectedTensor& e : expected_tensors(paper_config())) {
    if (e.name.starts_with("diffusion.")) continue;
    uint64_t n = 1;
    for (uint64_t d : e.shape) n *= d;
    params += n;
    if (e.name.starts_with("encoder.backbone.")) backbone += n;
  }
  // The policy doc: 38.4 M backbone parameters including the attention pool
  // (14.8 M, dropped) and BatchNorm (folded into ~0.03 M conv biases); the
  // rest is 3.6 M of which ~0.5 M are dead FPN levels (dropped).
  EXPECT_NEAR(static_cast<double>(backbone), 23.5e6, 0.1e6);
  EXPECT_NEAR(static_cast<double>(params - backbone), 2.9e6, 0.1e6);
}

using i2a::testing::shared_dir;

TEST(NoiseSchedule, MatchesTheOfficialTables) {
  const std::string dir = shared_dir() + "/fixtures/official/small";
  if (shared_dir().empty() || !std::filesystem::exists(dir + "/sched_pos_betas.npy"))
    GTEST_SKIP() << "official golden data not found (I2A_SHARED_DIR=" << shared_dir() << "); skipping";
  struct Table { const char* file; std::vector<float> values; };
  const NoiseSchedule pos = scaled_linear_schedule(100, 1e-4, 0.02);
  const NoiseSchedule rot = squaredcos_cap_v2_schedule(100);
  const Table tables[] = {{"sched_pos_betas.npy", pos.betas}, {"sched_pos_alphas_cumprod.npy", pos.alphas_cumprod},
                          {"sched_rot_betas.npy", rot.betas}, {"sched_rot_alphas_cumprod.npy", rot.alphas_cumprod}};
  for (const Table& t : tables) {
    auto ref = read_npy(dir + "/" + t.file);
    ASSERT_TRUE(ref.is_ok()) << ref.status().message();
    ASSERT_EQ(ref.value().num_elements(), 100);
    for (size_t i = 0; i < 100; ++i) EXPECT_EQ(t.values[i], ref.value().f32()[i]) << t.file << "[" << i << "]";
  }
}

}  // namespace
}  // namespace i2a::model_format
