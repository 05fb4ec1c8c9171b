#pragma once
// Cryptographic helpers used for content digests (ETags, idempotency
// fingerprints, parameter-set digests) and API-key hashing. Backed by
// Debian's OpenSSL (libcrypto).

#include <cstdint>
#include <initializer_list>
#include <string>
#include <string_view>

namespace magcal {

/// SHA-256 of `data`, as 64 lower-case hex digits.
std::string Sha256Hex(std::string_view data);

/// SHA-256 of the concatenation of `parts` (without building it), as 64 hex digits.
std::string Sha256Hex(std::initializer_list<std::string_view> parts);

/// `n` bytes from the operating system's CSPRNG, as 2n lower-case hex digits.
/// Throws magcal::Error(kInternal) if the generator fails.
std::string RandomHex(std::size_t n);

/// Constant-time comparison of two strings of equal length (false otherwise).
bool ConstantTimeEquals(std::string_view a, std::string_view b);

}  // namespace magcal
