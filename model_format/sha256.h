// SHA-256 of a byte string as 64 lowercase hex digits (OpenSSL's libcrypto).
#pragma once

#include <cstddef>
#include <string>

namespace i2a::model_format {

std::string sha256_hex(const void* data, size_t size);

}  // namespace i2a::model_format
