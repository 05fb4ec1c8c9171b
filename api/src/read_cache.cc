#include "read_cache.h"

namespace magcal::api::detail {
namespace {

std::string VersionKey(const std::string& serial, std::int64_t version) {
  return serial + "\n" + std::to_string(version);  // a serial never holds a newline
}

}  // namespace

std::shared_ptr<const RenderedParameters> ReadCache::FindVersion(const std::string& serial,
                                                                 std::int64_t version) {
  std::lock_guard lock(mu_);
  auto* found = versions_.Find(VersionKey(serial, version));
  return found != nullptr ? *found : nullptr;
}

void ReadCache::PutVersion(const std::string& serial,
                           std::shared_ptr<const RenderedParameters> set) {
  const std::string key = VersionKey(serial, set->version);  // before `set` is moved from
  std::lock_guard lock(mu_);
  versions_.Put(key, std::move(set));
}

std::shared_ptr<const RenderedParameters> ReadCache::FindCurrent(const std::string& serial) {
  std::lock_guard lock(mu_);
  auto* found = current_.Find(serial);
  return found != nullptr && Fresh(*found) ? found->value : nullptr;
}

void ReadCache::PutCurrent(const std::string& serial, std::shared_ptr<const RenderedParameters> set,
                           std::uint64_t generation) {
  if (ttl_.count() <= 0) return;
  std::lock_guard lock(mu_);
  versions_.Put(VersionKey(serial, set->version), set);
  current_.Put(serial, {std::move(set), Clock::now(), generation});
}

std::shared_ptr<const std::string> ReadCache::FindField(const std::string& inputs) {
  std::lock_guard lock(mu_);
  auto* found = fields_.Find(inputs);
  return found != nullptr ? *found : nullptr;
}

void ReadCache::PutField(const std::string& inputs, std::shared_ptr<const std::string> body) {
  std::lock_guard lock(mu_);
  fields_.Put(inputs, std::move(body));
}

std::optional<bool> ReadCache::FindKeysExist() {
  std::lock_guard lock(mu_);
  if (!keys_exist_ || !Fresh(*keys_exist_)) return std::nullopt;
  return keys_exist_->value;
}

void ReadCache::PutKeysExist(bool exist, std::uint64_t generation) {
  if (ttl_.count() <= 0) return;
  std::lock_guard lock(mu_);
  keys_exist_ = Timed<bool>{exist, Clock::now(), generation};
}

std::optional<store::ApiKeyInfo> ReadCache::FindKey(const std::string& token_sha256) {
  std::lock_guard lock(mu_);
  auto* found = keys_.Find(token_sha256);
  if (found == nullptr || !Fresh(*found)) return std::nullopt;
  return found->value;
}

void ReadCache::PutKey(const std::string& token_sha256, store::ApiKeyInfo key,
                       std::uint64_t generation) {
  if (ttl_.count() <= 0) return;
  std::lock_guard lock(mu_);
  keys_.Put(token_sha256, {std::move(key), Clock::now(), generation});
}

}  // namespace magcal::api::detail
