#include "api_key_token.h"

#include <algorithm>

#include "magcal/common/digest.h"
#include "magcal/common/error.h"

namespace magcal::storage {
namespace {

bool IsLowerHex(std::string_view s) {
  return std::all_of(s.begin(), s.end(),
                     [](char c) { return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'); });
}

}  // namespace

std::optional<std::pair<std::string_view, std::string_view>> SplitApiKeyToken(
    std::string_view token) {
  const std::size_t id_len = 2 * kApiKeyIdBytes;
  if (token.size() != id_len + 1 + 2 * kApiKeySecretBytes || token[id_len] != '.') {
    return std::nullopt;
  }
  const std::string_view id = token.substr(0, id_len);
  const std::string_view secret = token.substr(id_len + 1);
  if (!IsLowerHex(id) || !IsLowerHex(secret)) return std::nullopt;
  return std::pair{id, secret};
}

std::string HashApiKeySecret(std::string_view salt, std::string_view secret) {
  std::string input;
  input.reserve(salt.size() + secret.size());
  input.append(salt).append(secret);
  return Sha256Hex(input);
}

void ValidateApiKeyLabel(std::string_view label) {
  if (label.size() > kApiKeyMaxLabel) {
    throw Error(ErrorKind::kInvalidArgument, "an API key label may have at most 200 characters");
  }
}

std::vector<ParsedApiKey> ParseApiKeysToImport(const std::vector<store::ApiKeyToImport>& keys) {
  std::vector<ParsedApiKey> parsed;
  parsed.reserve(keys.size());
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const std::string where = "key " + std::to_string(i + 1) + " of " + std::to_string(keys.size());
    const auto split = SplitApiKeyToken(keys[i].token);
    if (!split) {
      throw Error(ErrorKind::kInvalidArgument,
                  where + ": not a magcal API key (expected " + std::to_string(2 * kApiKeyIdBytes) +
                      " lowercase hex digits, '.', " + std::to_string(2 * kApiKeySecretBytes) +
                      " lowercase hex digits, as 'keys create' or 'keys generate' print)");
    }
    if (keys[i].label.size() > kApiKeyMaxLabel) {
      throw Error(ErrorKind::kInvalidArgument, where + ": a label may have at most 200 characters");
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (parsed[j].id == split->first) {
        throw Error(ErrorKind::kInvalidArgument, where + ": id " + std::string(split->first) +
                                                     " is listed twice (also key " +
                                                     std::to_string(j + 1) + ")");
      }
    }
    parsed.push_back({split->first, split->second});
  }
  return parsed;
}

void CheckImportedKeyMatches(std::size_t index, const store::ApiKeyToImport& key,
                             const ParsedApiKey& parsed, const store::ApiKeyInfo& stored,
                             std::string_view stored_salt, std::string_view stored_hash) {
  const std::string where =
      "key " + std::to_string(index + 1) + " (id " + std::string(parsed.id) + ")";
  if (!ConstantTimeEquals(HashApiKeySecret(stored_salt, parsed.secret), stored_hash)) {
    throw Error(ErrorKind::kInvalidArgument,
                where +
                    ": this id is stored with another secret; revoke it and import a "
                    "freshly generated key instead");
  }
  if (stored.role != key.role) {
    throw Error(ErrorKind::kInvalidArgument,
                where + ": stored with role " + std::string(store::WireName(stored.role)) +
                    ", listed as " + std::string(store::WireName(key.role)) +
                    "; a key's role never changes");
  }
}

store::CreatedApiKey NewApiKey(store::Role role, std::string_view label, std::string* secret) {
  ValidateApiKeyLabel(label);
  store::CreatedApiKey out;
  out.info.id = RandomHex(kApiKeyIdBytes);
  out.info.role = role;
  out.info.label = std::string(label);
  out.info.created_at = store::Now();
  *secret = RandomHex(kApiKeySecretBytes);
  out.token = out.info.id + "." + *secret;
  return out;
}

std::optional<store::ApiKeyInfo> VerifyStoredKey(const store::ApiKeyInfo& info,
                                                 std::string_view salt, std::string_view hash,
                                                 std::string_view secret) {
  // Constant-time: the comparison time says nothing about how many leading digits matched.
  if (!ConstantTimeEquals(HashApiKeySecret(salt, secret), hash)) return std::nullopt;
  if (info.revoked_at) return std::nullopt;
  return info;
}

}  // namespace magcal::storage
