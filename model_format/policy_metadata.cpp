#include "model_format/policy_metadata.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <string>

namespace i2a::model_format {
namespace {

// One metadata key: its wire type and element count (0 = any, for strings),
// and how it reads from / writes into a PolicyConfig.
struct KeySpec {
  const char* key;
  ValueType type;
  uint32_t count;
  std::function<void(const PolicyConfig&, std::vector<uint8_t>*)> encode;
  std::function<Status(const MetadataEntry&, PolicyConfig*)> decode;
};

template <typename T>
void append(std::vector<uint8_t>* out, T v) {
  uint8_t b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  out->insert(out->end(), b, b + sizeof(T));
}

template <typename T>
T element(const MetadataEntry& e, size_t i) {
  T v;
  std::memcpy(&v, e.value + i * sizeof(T), sizeof(T));
  return v;
}

Status bad_value(const MetadataEntry& e, const std::string& what) {
  return Status::error("metadata '" + std::string(e.key) + "': " + what);
}

template <typename Access>
KeySpec u32_key(const char* key, Access access) {
  return {key, ValueType::kU32, 1,
          [access](const PolicyConfig& c, std::vector<uint8_t>* out) {
            append<uint32_t>(out, access(const_cast<PolicyConfig&>(c)));
          },
          [access](const MetadataEntry& e, PolicyConfig* c) {
            access(*c) = element<uint32_t>(e, 0);
            return Status::ok();
          }};
}

template <typename Access>
KeySpec bool_key(const char* key, Access access) {
  return {key, ValueType::kBool, 1,
          [access](const PolicyConfig& c, std::vector<uint8_t>* out) {
            append<uint8_t>(out, access(const_cast<PolicyConfig&>(c)) ? 1 : 0);
          },
          [access](const MetadataEntry& e, PolicyConfig* c) {
            const auto v = element<uint8_t>(e, 0);
            if (v > 1) return bad_value(e, "bool must be 0 or 1, got " + std::to_string(v));
            access(*c) = v == 1;
            return Status::ok();
          }};
}

template <typename Access>
KeySpec f64_key(const char* key, Access access) {
  return {key, ValueType::kF64, 1,
          [access](const PolicyConfig& c, std::vector<uint8_t>* out) {
            append<double>(out, access(const_cast<PolicyConfig&>(c)));
          },
          [access](const MetadataEntry& e, PolicyConfig* c) {
            const auto v = element<double>(e, 0);
            if (!std::isfinite(v)) return bad_value(e, "must be finite");
            access(*c) = v;
            return Status::ok();
          }};
}

template <typename Access>
KeySpec string_key(const char* key, Access access) {
  return {key, ValueType::kString, 0,
          [access](const PolicyConfig& c, std::vector<uint8_t>* out) {
            const std::string& s = access(const_cast<PolicyConfig&>(c));
            out->insert(out->end(), s.begin(), s.end());
          },
          [access](const MetadataEntry& e, PolicyConfig* c) {
            access(*c).assign(reinterpret_cast<const char*>(e.value), e.count);
            return Status::ok();
          }};
}

// A string key whose value must be one of `allowed`; index of the match is
// handed to `set`, `get` returns the index to write.
KeySpec choice_key(const char* key, std::vector<std::string> allowed,
                   std::function<size_t(const PolicyConfig&)> get,
                   std::function<void(PolicyConfig*, size_t)> set) {
  return {key, ValueType::kString, 0,
          [allowed, get](const PolicyConfig& c, std::vector<uint8_t>* out) {
            const std::string& s = allowed[get(c)];
            out->insert(out->end(), s.begin(), s.end());
          },
          [allowed, set](const MetadataEntry& e, PolicyConfig* c) {
            const std::string v(reinterpret_cast<const char*>(e.value), e.count);
            for (size_t i = 0; i < allowed.size(); ++i) {
              if (v == allowed[i]) {
                set(c, i);
                return Status::ok();
              }
            }
            std::string list;
            for (const auto& a : allowed) list += (list.empty() ? "'" : ", '") + a + "'";
            return bad_value(e, "'" + v + "' is not one of " + list);
          }};
}

KeySpec fixed_key(const char* key, const char* value) {
  return choice_key(key, {value}, [](const PolicyConfig&) { return size_t{0}; },
                    [](PolicyConfig*, size_t) {});
}

template <typename T, size_t N, typename Access>
KeySpec array_key(const char* key, ValueType type, Access access) {
  return {key, type, static_cast<uint32_t>(N),
          [access](const PolicyConfig& c, std::vector<uint8_t>* out) {
            for (size_t i = 0; i < N; ++i) append<T>(out, access(const_cast<PolicyConfig&>(c), i));
          },
          [access](const MetadataEntry& e, PolicyConfig* c) {
            for (size_t i = 0; i < N; ++i) {
              const T v = element<T>(e, i);
              if constexpr (std::is_floating_point_v<T>) {
                if (!std::isfinite(v)) return bad_value(e, "element " + std::to_string(i) + " must be finite");
              }
              access(*c, i) = v;
            }
            return Status::ok();
          }};
}

const std::vector<KeySpec>& key_table() {
  static const std::vector<KeySpec> table = [] {
    std::vector<KeySpec> t;
    // Index = the enum's value; "imagine2act_vector_token" needs format 1.1,
    // "imagine2act_goal_anchor" 1.2 (checked by the reader against the
    // header's minor version).
    t.push_back(choice_key("general.architecture",
                           {"imagine2act", "diffuser_actor", "imagine2act_vector_token", "imagine2act_goal_anchor"},
                           [](const PolicyConfig& c) { return static_cast<size_t>(c.architecture); },
                           [](PolicyConfig* c, size_t i) { c->architecture = static_cast<Architecture>(i); }));
    t.push_back(string_key("general.exporter_version", [](PolicyConfig& c) -> std::string& { return c.exporter_version; }));
    t.push_back(string_key("general.source_name", [](PolicyConfig& c) -> std::string& { return c.source_name; }));
    t.push_back(string_key("general.source_sha256", [](PolicyConfig& c) -> std::string& { return c.source_sha256; }));
    t.push_back(u32_key("model.embedding_dim", [](PolicyConfig& c) -> uint32_t& { return c.embedding_dim; }));
    t.push_back(u32_key("model.num_heads", [](PolicyConfig& c) -> uint32_t& { return c.num_heads; }));
    t.push_back(u32_key("model.nhist", [](PolicyConfig& c) -> uint32_t& { return c.nhist; }));
    t.push_back(u32_key("model.num_cameras", [](PolicyConfig& c) -> uint32_t& { return c.num_cameras; }));
    t.push_back(array_key<uint32_t, 2>("model.image_size", ValueType::kU32,
                                       [](PolicyConfig& c, size_t i) -> uint32_t& { return i == 0 ? c.image_height : c.image_width; }));
    t.push_back(bool_key("model.use_instruction", [](PolicyConfig& c) -> bool& { return c.use_instruction; }));
    t.push_back(u32_key("model.instruction_tokens", [](PolicyConfig& c) -> uint32_t& { return c.instruction_tokens; }));
    t.push_back(u32_key("model.instruction_dim", [](PolicyConfig& c) -> uint32_t& { return c.instruction_dim; }));
    t.push_back(u32_key("model.fps_factor", [](PolicyConfig& c) -> uint32_t& { return c.fps_factor; }));
    t.push_back(fixed_key("model.rotation", "6D"));
    t.push_back(choice_key("model.quaternion_order", {"xyzw", "wxyz"},
                           [](const PolicyConfig& c) { return c.quaternion_order == QuaternionOrder::kXyzw ? size_t{0} : size_t{1}; },
                           [](PolicyConfig* c, size_t i) { c->quaternion_order = i == 0 ? QuaternionOrder::kXyzw : QuaternionOrder::kWxyz; }));
    t.push_back(bool_key("model.relative", [](PolicyConfig& c) -> bool& { return c.relative; }));
    // Derived from the architecture; stored so a reader of the file alone
    // sees it, and checked for consistency after decoding.
    t.push_back({"model.transformation_token", ValueType::kBool, 1,
                 [](const PolicyConfig& c, std::vector<uint8_t>* out) { append<uint8_t>(out, c.has_transformation_token() ? 1 : 0); },
                 [](const MetadataEntry& e, PolicyConfig*) {
                   const auto v = element<uint8_t>(e, 0);
                   return v > 1 ? bad_value(e, "bool must be 0 or 1") : Status::ok();
                 }});
    t.push_back(fixed_key("backbone.type", "clip_rn50"));
    t.push_back(array_key<uint32_t, 4>("backbone.layers", ValueType::kU32,
                                       [](PolicyConfig& c, size_t i) -> uint32_t& { return c.backbone_layers[i]; }));
    t.push_back(u32_key("backbone.width", [](PolicyConfig& c) -> uint32_t& { return c.backbone_width; }));
    t.push_back({"backbone.bn_folded", ValueType::kBool, 1,
                 [](const PolicyConfig&, std::vector<uint8_t>* out) { append<uint8_t>(out, 1); },
                 [](const MetadataEntry& e, PolicyConfig*) {
                   return element<uint8_t>(e, 0) == 1 ? Status::ok() : bad_value(e, "must be true: format 1.0 stores folded BatchNorm only");
                 }});
    t.push_back(array_key<float, 3>("backbone.rgb_mean", ValueType::kF32,
                                    [](PolicyConfig& c, size_t i) -> float& { return c.rgb_mean[i]; }));
    t.push_back(array_key<float, 3>("backbone.rgb_std", ValueType::kF32,
                                    [](PolicyConfig& c, size_t i) -> float& { return c.rgb_std[i]; }));
    t.push_back(fixed_key("fpn.out_level", "res3"));
    t.push_back(u32_key("encoder.vl_attention_layers", [](PolicyConfig& c) -> uint32_t& { return c.vl_attention_layers; }));
    t.push_back(u32_key("encoder.gripper_context_layers", [](PolicyConfig& c) -> uint32_t& { return c.gripper_context_layers; }));
    t.push_back(u32_key("head.lang_attention_layers", [](PolicyConfig& c) -> uint32_t& { return c.lang_attention_layers; }));
    t.push_back(u32_key("head.cross_attn_layers", [](PolicyConfig& c) -> uint32_t& { return c.cross_attn_layers; }));
    t.push_back(u32_key("head.self_attn_layers", [](PolicyConfig& c) -> uint32_t& { return c.self_attn_layers; }));
    t.push_back(u32_key("head.rotation_self_attn_layers", [](PolicyConfig& c) -> uint32_t& { return c.rotation_self_attn_layers; }));
    t.push_back(u32_key("head.position_self_attn_layers", [](PolicyConfig& c) -> uint32_t& { return c.position_self_attn_layers; }));
    t.push_back(array_key<double, 6>("workspace.bounds", ValueType::kF64,
                                     [](PolicyConfig& c, size_t i) -> double& { return i < 3 ? c.bounds_min[i] : c.bounds_max[i - 3]; }));
    t.push_back(f64_key("workspace.bounds_buffer", [](PolicyConfig& c) -> double& { return c.bounds_buffer; }));
    t.push_back(string_key("workspace.bounds_source", [](PolicyConfig& c) -> std::string& { return c.bounds_source; }));
    t.push_back(u32_key("diffusion.train_timesteps", [](PolicyConfig& c) -> uint32_t& { return c.diffusion.train_timesteps; }));
    t.push_back(u32_key("diffusion.inference_steps", [](PolicyConfig& c) -> uint32_t& { return c.diffusion.inference_steps; }));
    t.push_back(fixed_key("diffusion.prediction_type", "epsilon"));
    t.push_back(fixed_key("diffusion.variance_type", "fixed_small"));
    t.push_back(bool_key("diffusion.clip_sample", [](PolicyConfig& c) -> bool& { return c.diffusion.clip_sample; }));
    t.push_back(f64_key("diffusion.clip_sample_range", [](PolicyConfig& c) -> double& { return c.diffusion.clip_sample_range; }));
    t.push_back(fixed_key("diffusion.position.beta_schedule", "scaled_linear"));
    t.push_back(f64_key("diffusion.position.beta_start", [](PolicyConfig& c) -> double& { return c.diffusion.position_beta_start; }));
    t.push_back(f64_key("diffusion.position.beta_end", [](PolicyConfig& c) -> double& { return c.diffusion.position_beta_end; }));
    t.push_back(fixed_key("diffusion.rotation.beta_schedule", "squaredcos_cap_v2"));
    t.push_back(f64_key("diffusion.rotation.beta_start", [](PolicyConfig& c) -> double& { return c.diffusion.rotation_beta_start; }));
    t.push_back(f64_key("diffusion.rotation.beta_end", [](PolicyConfig& c) -> double& { return c.diffusion.rotation_beta_end; }));
    std::sort(t.begin(), t.end(), [](const KeySpec& a, const KeySpec& b) { return std::strcmp(a.key, b.key) < 0; });
    return t;
  }();
  return table;
}

const KeySpec* find_spec(std::string_view key) {
  for (const KeySpec& s : key_table())
    if (key == s.key) return &s;
  return nullptr;
}

size_t value_size(ValueType t) {
  switch (t) {
    case ValueType::kBool: return 1;
    case ValueType::kU32: return 4;
    case ValueType::kU64: return 8;
    case ValueType::kF32: return 4;
    case ValueType::kF64: return 8;
    case ValueType::kString: return 1;
  }
  return 0;
}

}  // namespace

std::vector<std::string_view> metadata_keys() {
  std::vector<std::string_view> keys;
  for (const KeySpec& s : key_table()) keys.emplace_back(s.key);
  return keys;
}

std::vector<RawMetadata> config_to_metadata(const PolicyConfig& config) {
  std::vector<RawMetadata> out;
  for (const KeySpec& s : key_table()) {
    RawMetadata m{s.key, s.type, 0, {}};
    s.encode(config, &m.value);
    m.count = static_cast<uint32_t>(m.value.size() / value_size(s.type));
    out.push_back(std::move(m));
  }
  return out;
}

Status metadata_to_config(std::span<const MetadataEntry> entries, PolicyConfig* config) {
  PolicyConfig c;
  std::vector<bool> seen(key_table().size(), false);
  for (const MetadataEntry& e : entries) {
    const KeySpec* spec = find_spec(e.key);
    if (spec == nullptr)
      return Status::error("metadata '" + std::string(e.key) + "': unknown key (format 1.0 has a fixed key set, see SPEC.md §2)");
    seen[static_cast<size_t>(spec - key_table().data())] = true;
    if (e.type != spec->type)
      return bad_value(e, std::string("expected type ") + value_type_name(spec->type) + ", got " + value_type_name(e.type));
    if (spec->count != 0 && e.count != spec->count)
      return bad_value(e, "expected " + std::to_string(spec->count) + " element(s), got " + std::to_string(e.count));
    I2A_RETURN_IF_ERROR(spec->decode(e, &c));
  }
  for (size_t i = 0; i < seen.size(); ++i)
    if (!seen[i]) return Status::error(std::string("metadata '") + key_table()[i].key + "': missing (required by format 1.0)");
  // The derived flag must agree with the architecture.
  for (const MetadataEntry& e : entries) {
    if (e.key == "model.transformation_token" && (element<uint8_t>(e, 0) == 1) != c.has_transformation_token())
      return bad_value(e, std::string("contradicts general.architecture '") + architecture_name(c.architecture) + "'");
  }
  I2A_RETURN_IF_ERROR(validate_config(c));
  *config = std::move(c);
  return Status::ok();
}

}  // namespace i2a::model_format
