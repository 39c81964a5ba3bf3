#pragma once
// SHA-256 (FIPS 180-4), used to verify checkpoint blobs on load. Not for secrets: no attempt
// is made at constant time.

#include <cstdint>
#include <span>
#include <string>

namespace vorex {

// The SHA-256 digest of "data" as 64 lower-case hexadecimal digits.
std::string Sha256Hex(std::span<const uint8_t> data);

}  // namespace vorex
