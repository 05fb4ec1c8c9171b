#pragma once
// Cryptographic helpers used for content digests (ETags, idempotency
// fingerprints, parameter-set digests) and API-key hashing. Backed by
// Debian's OpenSSL (libcrypto).

#include <cstdint>
#include <initializer_list>
#include <memory>
#include <string>
#include <string_view>

struct evp_md_ctx_st;  // OpenSSL's EVP_MD_CTX

namespace magcal {

/// SHA-256 of `data`, as 64 lower-case hex digits.
std::string Sha256Hex(std::string_view data);

/// SHA-256 of the concatenation of `parts` (without building it), as 64 hex digits.
std::string Sha256Hex(std::initializer_list<std::string_view> parts);

/// SHA-256 fed piece by piece, as the pieces arrive: Hex() is Sha256Hex of their
/// concatenation. Throws magcal::Error(kInternal) if libcrypto fails.
class Sha256Stream {
 public:
  Sha256Stream();
  void Update(std::string_view piece);
  /// The digest of everything fed, as 64 hex digits; the stream starts afresh after it.
  std::string Hex();

 private:
  struct Free {
    void operator()(evp_md_ctx_st* ctx) const;
  };
  std::unique_ptr<evp_md_ctx_st, Free> ctx_;
};

/// `n` bytes from the operating system's CSPRNG, as 2n lower-case hex digits.
/// Throws magcal::Error(kInternal) if the generator fails.
std::string RandomHex(std::size_t n);

/// Constant-time comparison of two strings of equal length (false otherwise).
bool ConstantTimeEquals(std::string_view a, std::string_view b);

}  // namespace magcal
