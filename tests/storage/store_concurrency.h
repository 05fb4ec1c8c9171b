#pragma once
// The store's concurrency check, shared by the SQLite and PostgreSQL test binaries:
// 8 writer threads and 8 reader threads on one store for 1.5 s. No storage error escapes,
// versions per serial are exactly 1..n, and a reader never sees half a calibration.

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <map>
#include <mutex>
#include <thread>

#include "magcal/store/store.h"
#include "store_test_util.h"

namespace magcal::storage::testing {

inline constexpr int kWriters = 8;
inline constexpr int kReaders = 8;
inline constexpr auto kDuration = std::chrono::milliseconds(1500);
inline const std::vector<std::string> kSerials = {"C-1", "C-2", "C-3"};

// Rows of raw samples for a seed: varies so that commits differ in size.
inline int RowsFor(int seed) { return 50 + (seed * 37) % 400; }

struct Written {
  std::string id;
  std::string serial;
  std::optional<std::int64_t> version;
  int seed;
};

// Checks that a calibration read back is whole: its columns, document, digest and raw
// samples all derive from the same seed and the same assignment.
inline std::string CheckWhole(store::Store& store, const store::CalibrationRecord& c) {
  const int seed = static_cast<int>(std::lround(c.parameters.model.matrix(0, 0)));
  const auto expected = MakeCalibration(c.serial, c.version.has_value(), seed, RowsFor(seed));
  if (c.parameters.model.matrix != expected.parameters.model.matrix ||
      c.parameters.model.offset != expected.parameters.model.offset) {
    return "parameters of " + c.id + " are not one seed's";
  }
  const store::Assigned a{c.id, c.version, c.created_at};
  if (c.document != ExpectedDocument(expected, a)) return "document of " + c.id + " differs";
  if (c.version && c.parameter_digest != Render(expected, a).parameter_digest) {
    return "digest of " + c.id + " differs";
  }
  const auto raw = store.FindRawSamples(c.id);
  if (!raw) return "calibration " + c.id + " is visible without its raw samples";
  if (raw->bytes != expected.samples.bytes) return "raw samples of " + c.id + " differ";
  return {};
}

/// What the threads of CheckConcurrentWritersAndReaders share.
struct ConcurrencyRun {
  std::mutex mu;
  std::vector<Written> written;
  std::vector<std::string> failures;
  std::atomic<bool> stop{false};
  std::atomic<int> next_seed{1};
  std::atomic<long> reads{0};
  void Fail(const std::string& what) {
    std::lock_guard<std::mutex> lock(mu);
    if (failures.size() < 20) failures.push_back(what);
  }
};

inline void WriterLoop(store::Store& store, ConcurrencyRun& run, int w) {
  while (!run.stop) {
    const int seed = run.next_seed++;
    const std::string& serial = kSerials[static_cast<std::size_t>(seed + w) % kSerials.size()];
    const bool accepted = seed % 4 != 0;
    try {
      const auto r = store.AddCalibration(
          MakeCalibration(serial, accepted, seed, RowsFor(seed)), Render,
          store::NewIdempotency{serial, "key-" + std::to_string(seed), "f", 201});
      std::lock_guard<std::mutex> lock(run.mu);
      run.written.push_back({r.calibration.id, serial, r.calibration.version, seed});
    } catch (const std::exception& e) {
      run.Fail(std::string("writer: ") + e.what());
    }
  }
}

inline void ReaderLoop(store::Store& store, ConcurrencyRun& run, int r) {
  std::size_t i = static_cast<std::size_t>(r);
  while (!run.stop) {
    const std::string& serial = kSerials[i++ % kSerials.size()];
    try {
      if (const auto cur = store.FindCurrentParameters(serial)) {
        const auto c = store.FindCalibration(cur->calibration_id);
        if (!c) {
          run.Fail("current set names a calibration that is not visible");
        } else if (c->version != cur->version || c->parameter_digest != cur->digest) {
          run.Fail("current set disagrees with its calibration");
        } else if (auto why = CheckWhole(store, *c); !why.empty()) {
          run.Fail(why);
        }
      }
      const auto page = store.ListCalibrations(serial, {"", 20});
      std::optional<std::int64_t> last_version;
      for (const auto& c : page.items) {
        if (!c.version) continue;
        if (last_version && *c.version != *last_version - 1) {
          run.Fail("a page shows a version gap: " + std::to_string(*last_version) + " then " +
                   std::to_string(*c.version));
        }
        last_version = c.version;
      }
      if (!page.items.empty()) {
        if (auto why = CheckWhole(store, page.items.front()); !why.empty()) run.Fail(why);
      }
      ++run.reads;
    } catch (const std::exception& e) {
      run.Fail(std::string("reader: ") + e.what());
    }
  }
}

/// Versions acknowledged per serial are 1..n, and exactly what is stored.
inline void CheckStoredIsAcknowledged(store::Store& store, const std::vector<Written>& written) {
  for (const auto& serial : kSerials) {
    std::vector<std::int64_t> acknowledged;
    std::size_t count = 0;
    for (const auto& w : written) {
      if (w.serial != serial) continue;
      ++count;
      if (w.version) acknowledged.push_back(*w.version);
    }
    std::sort(acknowledged.begin(), acknowledged.end());
    for (std::size_t k = 0; k < acknowledged.size(); ++k) {
      ASSERT_EQ(acknowledged[k], static_cast<std::int64_t>(k + 1)) << serial;
    }
    std::vector<std::int64_t> stored;
    std::size_t stored_count = 0;
    store::PageRequest page{"", 100};
    for (int pages = 0; pages < 10000; ++pages) {
      const auto p = store.ListCalibrations(serial, page);
      for (const auto& c : p.items) {
        ++stored_count;
        if (c.version) stored.push_back(*c.version);
      }
      page.page_token = p.next_page_token;
      if (page.page_token.empty()) break;
    }
    std::sort(stored.begin(), stored.end());
    EXPECT_EQ(stored, acknowledged) << serial;
    EXPECT_EQ(stored_count, count) << serial;
    if (!acknowledged.empty()) {
      EXPECT_EQ(store.FindCurrentParameters(serial)->version, acknowledged.back());
    }
  }
}

/// Runs kWriters writers and kReaders readers on `store` for kDuration and checks what they
/// saw and what is stored.
inline void CheckConcurrentWritersAndReaders(store::Store& store) {
  ConcurrencyRun run;
  std::vector<std::thread> threads;
  for (int w = 0; w < kWriters; ++w) threads.emplace_back([&, w] { WriterLoop(store, run, w); });
  for (int r = 0; r < kReaders; ++r) threads.emplace_back([&, r] { ReaderLoop(store, run, r); });
  std::this_thread::sleep_for(kDuration);
  run.stop = true;
  for (auto& t : threads) t.join();

  for (const auto& f : run.failures) ADD_FAILURE() << f;
  EXPECT_GT(run.written.size(), 20u);
  EXPECT_GT(run.reads.load(), 20);
  CheckStoredIsAcknowledged(store, run.written);
}

}  // namespace magcal::storage::testing
