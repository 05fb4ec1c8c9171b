#pragma once
// The on-disk cache of parameter answers of a production station, so that a
// line keeps working when the service is down. One file per (server, serial,
// current | version N):
//
//   <root>/<server id>/<serial>/current.json
//   <root>/<server id>/<serial>/v<N>.json
//
// each holding {"etag": "...", "fetched_at": "<UTC>", "body": "<answer text>",
// "signature": "<Magcal-Signature>", "factory_moved_on": N (a product's, when it did)} where body
// is the parameter answer exactly as the server sent it (so its digest and signature can be
// verified again on every use). Files are replaced atomically (write to a temporary file, then
// rename), so a crash never leaves half a file.

#include <filesystem>
#include <optional>
#include <string>

namespace magcal::client {

/// One cached parameter answer.
struct CachedAnswer {
  std::string body;        ///< the parameter answer as the server sent it
  std::string etag;        ///< its strong ETag, quotes included
  std::string fetched_at;  ///< UTC timestamp when the server last confirmed it (200 or 304)
  std::string signature;   ///< its Magcal-Signature header; empty when it came unsigned
  /// A product's set: the factory version the server last said it has moved on to
  /// (Magcal-Factory-Moved-On, docs/spec/api.md §11.3); none when it has not.
  std::optional<long long> factory_moved_on = std::nullopt;
};

class ParameterCache {
 public:
  /// `root` is the cache directory (created on first Store); `server_url`
  /// separates the entries of different servers.
  ParameterCache(std::filesystem::path root, const std::string& server_url);

  /// The cached answer for `serial`, current (no version) or pinned; nothing
  /// when absent or unreadable (a damaged entry is treated as a miss).
  [[nodiscard]] std::optional<CachedAnswer> Load(const std::string& serial,
                                                 std::optional<long long> version) const;
  /// Stores (replaces) an entry atomically. Throws ClientError(kBadInput)
  /// naming the path when the directory cannot be written.
  void Store(const std::string& serial, std::optional<long long> version,
             const CachedAnswer& answer) const;
  /// The file an entry lives in.
  [[nodiscard]] std::filesystem::path PathFor(const std::string& serial,
                                              std::optional<long long> version) const;

 private:
  std::filesystem::path dir_;
};

/// The current UTC time as "2026-12-13T08:00:00Z".
std::string UtcNowIso();

}  // namespace magcal::client
