// i2a inspect POLICY [--tensors] : prints what a policy file holds.
//
// Exit 0 when the file is valid; 1 with the reader's one-line message when it
// is not (the message names the field or tensor at fault).
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>

#include "model_format/policy_file.h"
#include "tools/i2a/commands.h"

namespace i2a::cli {

int inspect_main(int argc, char** argv) {
  std::string path;
  bool list_tensors = true;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--summary") == 0) {
      list_tensors = false;
    } else if (argv[i][0] == '-') {
      std::fprintf(stderr, "usage: i2a inspect POLICY [--summary]\n");
      return 2;
    } else {
      path = argv[i];
    }
  }
  if (path.empty()) {
    std::fprintf(stderr, "usage: i2a inspect POLICY [--summary]\n");
    return 2;
  }
  const auto start = std::chrono::steady_clock::now();
  auto opened = model_format::PolicyFile::open(path);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  if (!opened.is_ok()) {
    std::fprintf(stderr, "i2a inspect: %s\n", opened.status().message().c_str());
    return 1;
  }
  const model_format::PolicyFile& file = *opened.value();
  const model_format::FileSummary& s = file.summary();
  std::printf("policy file   %s\n", path.c_str());
  std::printf("format        %u.%u, %llu bytes (metadata %llu, table %llu, data %llu at offset %llu)\n", s.version_major,
              s.version_minor, static_cast<unsigned long long>(s.file_size), static_cast<unsigned long long>(s.metadata_size),
              static_cast<unsigned long long>(s.table_size), static_cast<unsigned long long>(s.data_size),
              static_cast<unsigned long long>(s.data_offset));
  std::printf("checksums     header %016llx ok, metadata+table %016llx ok, data %016llx ok (XXH64)\n",
              static_cast<unsigned long long>(s.header_checksum), static_cast<unsigned long long>(s.meta_checksum),
              static_cast<unsigned long long>(s.data_checksum));
  std::printf("validation    all checks passed in %.1f ms (layout, shapes, finite weights)\n\n", ms);
  std::printf("metadata (%zu keys)\n", file.metadata().size());
  for (const auto& e : file.metadata())
    std::printf("  %-36s %-6s %s\n", std::string(e.key).c_str(), model_format::value_type_name(e.type), e.value_string().c_str());

  uint64_t params = 0;
  for (const auto& t : file.tensors()) params += t.num_elements();
  std::printf("\ntensors (%zu, %llu values, %.2f MiB)\n", file.tensors().size(), static_cast<unsigned long long>(params),
              static_cast<double>(s.data_size) / (1024.0 * 1024.0));
  if (list_tensors) {
    for (const auto& t : file.tensors())
      std::printf("  %-76s %-4s %-20s @%llu\n", std::string(t.name).c_str(), model_format::dtype_name(t.dtype),
                  t.shape_string().c_str(), static_cast<unsigned long long>(t.offset));
  }
  return 0;
}

}  // namespace i2a::cli
