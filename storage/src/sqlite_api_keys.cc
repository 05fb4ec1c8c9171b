// SqliteStore: API keys.
//
// A token is "<id>.<secret>": id = 8 random bytes (16 hex digits, public, names the row),
// secret = 32 random bytes (64 hex digits). Only SHA-256(salt || secret) is stored, with a
// per-key random salt. A fast hash is enough here because the secret is 256 bits from the
// OS CSPRNG, not a human password: brute force over 2^256 is out of reach however fast the
// hash, so a slow password KDF (bcrypt, Argon2) would add milliseconds to every request and
// no security. The salt keeps equal secrets (never expected) and precomputed tables useless.

#include <algorithm>
#include <optional>
#include <utility>

#include "magcal/common/digest.h"
#include "magcal/storage/sqlite_store.h"
#include "reader_lease.h"
#include "sqlite_connection.h"

namespace magcal::storage {
namespace {

constexpr std::size_t kIdBytes = 8;
constexpr std::size_t kSecretBytes = 32;
constexpr std::size_t kSaltBytes = 16;

constexpr const char* kInsertKey =
    "INSERT INTO api_keys (id, role, label, salt, secret_sha256, created_us) "
    "VALUES (?1, ?2, ?3, ?4, ?5, ?6)";
constexpr const char* kSelectKey =
    "SELECT id, role, label, created_us, revoked_us, salt, secret_sha256 FROM api_keys "
    "WHERE id = ?1";
constexpr const char* kListKeys =
    "SELECT id, role, label, created_us, revoked_us FROM api_keys ORDER BY created_us, id";
constexpr const char* kRevokeKey =
    "UPDATE api_keys SET revoked_us = ?2 WHERE id = ?1 AND revoked_us IS NULL";
constexpr const char* kCountActive = "SELECT count(*) FROM api_keys WHERE revoked_us IS NULL";

bool IsLowerHex(std::string_view s) {
  return std::all_of(s.begin(), s.end(),
                     [](char c) { return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'); });
}

store::ApiKeyInfo ReadKeyInfo(const Statement& st) {
  store::ApiKeyInfo k;
  k.id = st.Text(0);
  k.role = store::RoleFromWireName(st.Text(1)).value_or(store::Role::kReader);
  k.label = st.Text(2);
  k.created_at = store::FromUnixMicros(st.Int(3));
  if (!st.IsNull(4)) k.revoked_at = store::FromUnixMicros(st.Int(4));
  return k;
}

// "<id>.<secret>" into its two parts, or nothing if it is not of that form.
std::optional<std::pair<std::string_view, std::string_view>> SplitToken(std::string_view token) {
  const std::size_t id_len = 2 * kIdBytes;
  if (token.size() != id_len + 1 + 2 * kSecretBytes || token[id_len] != '.') return std::nullopt;
  const std::string_view id = token.substr(0, id_len);
  const std::string_view secret = token.substr(id_len + 1);
  if (!IsLowerHex(id) || !IsLowerHex(secret)) return std::nullopt;
  return std::pair{id, secret};
}

std::string HashSecret(std::string_view salt, std::string_view secret) {
  std::string input;
  input.reserve(salt.size() + secret.size());
  input.append(salt).append(secret);
  return Sha256Hex(input);
}

}  // namespace

store::CreatedApiKey SqliteStore::CreateApiKey(store::Role role, std::string_view label) {
  if (label.size() > 200) {
    throw Error(ErrorKind::kInvalidArgument, "an API key label may have at most 200 characters");
  }
  store::CreatedApiKey out;
  out.info.id = RandomHex(kIdBytes);
  out.info.role = role;
  out.info.label = std::string(label);
  out.info.created_at = store::Now();
  const std::string secret = RandomHex(kSecretBytes);
  const std::string salt = RandomHex(kSaltBytes);
  const std::string hash = HashSecret(salt, secret);
  {
    std::lock_guard<std::mutex> lock(writer_mutex_);
    Transaction tx(*writer_, Transaction::Mode::kImmediate);
    writer_->Prepare(kInsertKey)
        .BindText(1, out.info.id)
        .BindText(2, store::WireName(role))
        .BindText(3, label)
        .BindText(4, salt)
        .BindText(5, hash)
        .Bind(6, store::ToUnixMicros(out.info.created_at))
        .Run();
    tx.Commit();
  }
  out.token = out.info.id + "." + secret;
  return out;
}

store::ApiKeyImportResult SqliteStore::ImportApiKeys(
    const std::vector<store::ApiKeyToImport>& keys) {
  struct Parsed {
    std::string_view id, secret;
  };
  std::vector<Parsed> parsed;
  parsed.reserve(keys.size());
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const std::string where = "key " + std::to_string(i + 1) + " of " + std::to_string(keys.size());
    const auto split = SplitToken(keys[i].token);
    if (!split) {
      throw Error(ErrorKind::kInvalidArgument,
                  where + ": not a magcal API key (expected " + std::to_string(2 * kIdBytes) +
                      " lowercase hex digits, '.', " + std::to_string(2 * kSecretBytes) +
                      " lowercase hex digits, as 'keys create' or 'keys generate' print)");
    }
    if (keys[i].label.size() > 200) {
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

  store::ApiKeyImportResult result;
  std::lock_guard<std::mutex> lock(writer_mutex_);
  Transaction tx(*writer_, Transaction::Mode::kImmediate);
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const std::string id(parsed[i].id);
    std::optional<store::ApiKeyInfo> found;
    std::string salt, stored_hash;
    {
      Statement st = writer_->Prepare(kSelectKey);
      st.BindText(1, id);
      if (st.Step()) {
        found = ReadKeyInfo(st);
        salt = st.Text(5);
        stored_hash = st.Text(6);
      }
    }
    if (found) {
      const store::ApiKeyInfo& stored = *found;
      const std::string where = "key " + std::to_string(i + 1) + " (id " + id + ")";
      if (!ConstantTimeEquals(HashSecret(salt, parsed[i].secret), stored_hash)) {
        throw Error(ErrorKind::kInvalidArgument,
                    where +
                        ": this id is stored with another secret; revoke it and import a "
                        "freshly generated key instead");
      }
      if (stored.role != keys[i].role) {
        throw Error(ErrorKind::kInvalidArgument,
                    where + ": stored with role " + std::string(store::WireName(stored.role)) +
                        ", listed as " + std::string(store::WireName(keys[i].role)) +
                        "; a key's role never changes");
      }
      if (stored.revoked_at) {
        ++result.revoked;
        result.revoked_ids.push_back(id);
      } else {
        ++result.already_present;
      }
      continue;
    }
    const std::string new_salt = RandomHex(kSaltBytes);
    writer_->Prepare(kInsertKey)
        .BindText(1, id)
        .BindText(2, store::WireName(keys[i].role))
        .BindText(3, keys[i].label)
        .BindText(4, new_salt)
        .BindText(5, HashSecret(new_salt, parsed[i].secret))
        .Bind(6, store::ToUnixMicros(store::Now()))
        .Run();
    ++result.added;
  }
  tx.Commit();
  return result;
}

std::optional<store::ApiKeyInfo> SqliteStore::Authenticate(std::string_view token) {
  const auto split = SplitToken(token);
  if (!split) return std::nullopt;
  const std::string_view id = split->first;
  const std::string_view secret = split->second;

  std::optional<store::ApiKeyInfo> info;
  std::string salt, stored_hash;
  {
    ReaderLease c(*this);
    Statement st = c->Prepare(kSelectKey);
    st.BindText(1, id);
    if (st.Step()) {
      info = ReadKeyInfo(st);
      salt = st.Text(5);
      stored_hash = st.Text(6);
    }
  }
  if (!info) return std::nullopt;
  // Constant-time: the comparison time says nothing about how many leading digits matched.
  if (!ConstantTimeEquals(HashSecret(salt, secret), stored_hash)) return std::nullopt;
  if (info->revoked_at) return std::nullopt;
  return info;
}

bool SqliteStore::RevokeApiKey(std::string_view key_id) {
  std::lock_guard<std::mutex> lock(writer_mutex_);
  Transaction tx(*writer_, Transaction::Mode::kImmediate);
  writer_->Prepare(kRevokeKey).BindText(1, key_id).Bind(2, store::ToUnixMicros(store::Now())).Run();
  const bool changed = sqlite3_changes(writer_->handle()) > 0;
  tx.Commit();
  return changed;
}

std::vector<store::ApiKeyInfo> SqliteStore::ListApiKeys() {
  ReaderLease c(*this);
  Statement st = c->Prepare(kListKeys);
  std::vector<store::ApiKeyInfo> out;
  while (st.Step()) out.push_back(ReadKeyInfo(st));
  return out;
}

std::int64_t SqliteStore::CountActiveApiKeys() {
  ReaderLease c(*this);
  return c->QueryInt(kCountActive);
}

}  // namespace magcal::storage
