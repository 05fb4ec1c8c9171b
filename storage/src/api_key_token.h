#pragma once
// The API key format and hash shared by every store backend (SQLite and PostgreSQL keep
// keys the same way, so a key made by one is valid for the other).
//
// A token is "<id>.<secret>": id = 8 random bytes (16 hex digits, public, names the row),
// secret = 32 random bytes (64 hex digits). Only SHA-256(salt || secret) is stored, with a
// per-key random salt. A fast hash is enough here because the secret is 256 bits from the
// OS CSPRNG, not a human password: brute force over 2^256 is out of reach however fast the
// hash, so a slow password KDF (bcrypt, Argon2) would add milliseconds to every request and
// no security. The salt keeps equal secrets (never expected) and precomputed tables useless.

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "magcal/store/records.h"

namespace magcal::storage {

inline constexpr std::size_t kApiKeyIdBytes = 8;
inline constexpr std::size_t kApiKeySecretBytes = 32;
inline constexpr std::size_t kApiKeySaltBytes = 16;
inline constexpr std::size_t kApiKeyMaxLabel = 200;

/// "<id>.<secret>" into its two parts, or nothing if it is not of that form.
std::optional<std::pair<std::string_view, std::string_view>> SplitApiKeyToken(
    std::string_view token);

/// The stored hash of a secret: lower-case hex SHA-256 of salt || secret.
std::string HashApiKeySecret(std::string_view salt, std::string_view secret);

/// Throws kInvalidArgument if `label` is longer than kApiKeyMaxLabel.
void ValidateApiKeyLabel(std::string_view label);

/// A new key of `role` (label checked): a fresh id, created now, its token "<id>.<secret>";
/// `*secret` is the part the store hashes. Nothing is stored.
store::CreatedApiKey NewApiKey(store::Role role, std::string_view label, std::string* secret);

/// A key of an import list, split into id and secret (views into the list's tokens).
struct ParsedApiKey {
  std::string_view id, secret;
};

/// Checks an import list before any of it is stored: every token well-formed, every label
/// at most 200 characters, no id twice. Throws kInvalidArgument naming the key's position.
std::vector<ParsedApiKey> ParseApiKeysToImport(const std::vector<store::ApiKeyToImport>& keys);

/// Throws kInvalidArgument ("key N (id X): ...") if an imported key disagrees with the stored
/// one of its id (another secret, another role).
void CheckImportedKeyMatches(std::size_t index, const store::ApiKeyToImport& key,
                             const ParsedApiKey& parsed, const store::ApiKeyInfo& stored,
                             std::string_view stored_salt, std::string_view stored_hash);

/// Authenticate's verdict on a stored key: its info when `secret` hashes (salted, compared in
/// constant time) to the stored hash and the key is not revoked; std::nullopt otherwise.
std::optional<store::ApiKeyInfo> VerifyStoredKey(const store::ApiKeyInfo& info,
                                                 std::string_view salt, std::string_view hash,
                                                 std::string_view secret);

}  // namespace magcal::storage
