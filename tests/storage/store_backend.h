#pragma once
// The backends the store's behavioural suite (store_behaviour_test.cc) runs on: each test
// binary instantiates StoreTest with the backends it provides (SQLite in storage_test,
// PostgreSQL in storage_postgres_test), so the same assertions hold for every store.

#include <gtest/gtest.h>

#include <functional>
#include <memory>
#include <ostream>
#include <string>

#include "magcal/store/store.h"
#include "store_test_util.h"

namespace magcal::storage::testing {

struct StoreBackend {
  std::string name;  ///< the test name suffix: "Memory", "File", "Postgres"
  /// Opens a new, empty store; `dir` is a scratch directory of the test.
  std::function<std::unique_ptr<store::Store>(const TempDir& dir)> open;
};

/// gtest prints a parameter in test listings; the backend's name says all (its bytes
/// would include a std::function's uninitialised padding).
inline void PrintTo(const StoreBackend& backend, std::ostream* os) { *os << backend.name; }

inline std::string BackendName(const ::testing::TestParamInfo<StoreBackend>& info) {
  return info.param.name;
}

/// The fixture of the behavioural suite: a fresh store of the backend per test.
class StoreTest : public ::testing::TestWithParam<StoreBackend> {
 protected:
  void SetUp() override {
    try {
      store_ = GetParam().open(dir_);
    } catch (const std::exception& e) {
      FAIL() << "cannot open the " << GetParam().name << " store: " << e.what();
    }
  }
  store::AddCalibrationResult Add(const std::string& serial, bool accepted, int seed,
                                  std::optional<store::NewIdempotency> idem = std::nullopt) {
    return store_->AddCalibration(MakeCalibration(serial, accepted, seed), Render, idem);
  }

  TempDir dir_;
  std::unique_ptr<store::Store> store_;
};

}  // namespace magcal::storage::testing
