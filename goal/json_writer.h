// JsonWriter: a small streaming JSON builder for reports (no parsing).
//
// Keys and values are appended in call order; the writer inserts commas and
// escapes strings. Doubles are written with 17 significant digits (round
// trip); NaN and infinities, which JSON cannot hold, become null.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace i2a::goal {

class JsonWriter {
 public:
  JsonWriter& begin_object();
  JsonWriter& end_object();
  JsonWriter& begin_array();
  JsonWriter& end_array();
  JsonWriter& key(std::string_view k);
  JsonWriter& value(double v);
  JsonWriter& value(int64_t v);
  JsonWriter& value(int v) { return value(static_cast<int64_t>(v)); }
  JsonWriter& value(size_t v) { return value(static_cast<int64_t>(v)); }
  JsonWriter& value(bool v);
  JsonWriter& value(std::string_view v);
  JsonWriter& value(const char* v) { return value(std::string_view(v)); }
  JsonWriter& null();
  JsonWriter& numbers(const double* v, size_t n);  // array of doubles
  JsonWriter& raw(std::string_view json);          // a complete JSON value built elsewhere
  const std::string& str() const { return out_; }

 private:
  void separate();
  void write_string(std::string_view v);
  std::string out_;
  std::vector<bool> first_;  // per open container: no element yet
  bool after_key_ = false;
};

}  // namespace i2a::goal
