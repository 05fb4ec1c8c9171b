#include "magcal/client/cache.h"

#include <cctype>
#include <chrono>
#include <ctime>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "magcal/client/errors.h"
#include "magcal/common/digest.h"

namespace magcal::client {
namespace {

// "http://127.0.0.1:8080" -> "http_127.0.0.1_8080": one directory per server.
std::string ServerId(const std::string& url) {
  std::string id;
  for (const char ch : url) {
    const auto c = static_cast<unsigned char>(ch);
    const bool keep = std::isalnum(c) != 0 || c == '.' || c == '-';
    if (keep) {
      id.push_back(ch);
    } else if (id.empty() || id.back() != '_') {
      id.push_back('_');
    }
  }
  while (!id.empty() && id.back() == '_') id.pop_back();
  return id.empty() ? std::string("default") : id;
}

}  // namespace

ParameterCache::ParameterCache(std::filesystem::path root, const std::string& server_url)
    : dir_(std::move(root) / ServerId(server_url)) {}

std::filesystem::path ParameterCache::PathFor(const std::string& serial,
                                              std::optional<long long> version) const {
  // Serials are [A-Za-z0-9._-]{1,64} (checked before any request); "." and ".."
  // alone would escape the directory, so they are refused here as well.
  if (serial.empty() || serial == "." || serial == ".." || serial.find('/') != std::string::npos) {
    throw ClientError(FailureKind::kBadInput,
                      "serial \"" + serial + "\" cannot name a cache entry");
  }
  return dir_ / serial / (version ? "v" + std::to_string(*version) + ".json" : "current.json");
}

std::optional<CachedAnswer> ParameterCache::Load(const std::string& serial,
                                                 std::optional<long long> version) const {
  std::ifstream in(PathFor(serial, version), std::ios::binary);
  if (!in) return std::nullopt;
  std::stringstream text;
  text << in.rdbuf();
  const nlohmann::json doc = nlohmann::json::parse(text.str(), nullptr, /*allow_exceptions=*/false);
  if (!doc.is_object() || !doc.contains("body") || !doc["body"].is_string()) return std::nullopt;
  CachedAnswer answer;
  answer.body = doc["body"].get<std::string>();
  answer.etag = doc.value("etag", std::string());
  answer.fetched_at = doc.value("fetched_at", std::string());
  if (doc.contains("signature") && !doc["signature"].is_string()) return std::nullopt;
  answer.signature = doc.value("signature", std::string());
  if (doc.contains("factory_moved_on") && doc["factory_moved_on"].is_number_integer())
    answer.factory_moved_on = doc["factory_moved_on"].get<long long>();
  return answer;
}

void ParameterCache::Store(const std::string& serial, std::optional<long long> version,
                           const CachedAnswer& answer) const {
  const std::filesystem::path path = PathFor(serial, version);
  std::error_code ec;
  std::filesystem::create_directories(path.parent_path(), ec);
  if (ec) {
    throw ClientError(
        FailureKind::kBadInput,
        "cannot create the cache directory " + path.parent_path().string() + ": " + ec.message());
  }
  nlohmann::json doc = {
      {"etag", answer.etag}, {"fetched_at", answer.fetched_at}, {"body", answer.body}};
  if (!answer.signature.empty()) doc["signature"] = answer.signature;
  if (answer.factory_moved_on) doc["factory_moved_on"] = *answer.factory_moved_on;
  const std::filesystem::path tmp =
      path.parent_path() / (path.filename().string() + ".tmp-" + RandomHex(6));
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << doc.dump(2) << '\n';
    out.flush();
    if (!out) {
      std::filesystem::remove(tmp, ec);
      throw ClientError(FailureKind::kBadInput, "cannot write the cache file " + tmp.string());
    }
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw ClientError(FailureKind::kBadInput,
                      "cannot replace the cache file " + path.string() + ": " + ec.message());
  }
}

std::string UtcNowIso() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm utc{};
  gmtime_r(&now, &utc);
  char text[32];
  const std::size_t n = std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &utc);
  return std::string(text, n);
}

}  // namespace magcal::client
