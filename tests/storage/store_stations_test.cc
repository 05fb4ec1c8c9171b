// The station tables of every store (docs/spec/model.md §16): station-bound keys, check
// standards (a second registration is 409), station runs kept with their calibration and read
// back oldest or newest first, append-only events. Runs on each backend (store_backend.h).

#include <gtest/gtest.h>

#include "magcal/common/error.h"
#include "store_backend.h"

namespace magcal::storage::testing {
namespace {

store::NewCalibration StationCalibration(const std::string& serial, int seed,
                                         store::StationRunKind kind) {
  store::NewCalibration c = MakeCalibration(serial, true, seed);
  c.station_id = "line2-table1";
  c.station_run = kind;
  c.monitored = {{"declination_offset_deg", 0.1 * seed}, {"gain_x", 1.0 + 1e-17 * seed}};
  return c;
}

TEST_P(StoreTest, StationKeysCarryTheirStation) {
  const store::CreatedApiKey k = store_->CreateApiKey(store::Role::kStation, "t1", "line2-table1");
  EXPECT_EQ(k.info.station_id, "line2-table1");
  const auto found = store_->Authenticate(k.token);
  ASSERT_TRUE(found.has_value());
  EXPECT_EQ(found->station_id, "line2-table1");
  const store::CreatedApiKey free = store_->CreateApiKey(store::Role::kReader, "r");
  EXPECT_EQ(store_->Authenticate(free.token)->station_id, "");
  // The key alone makes the station known.
  EXPECT_TRUE(store_->FindStation("line2-table1").has_value());
  EXPECT_FALSE(store_->FindStation("line9").has_value());
}

TEST_P(StoreTest, CheckStandardsAreRegisteredOnceAndListed) {
  store::CheckStandard cs{"line2-table1", "CS-1", 7 * 86400, "admin1", {}};
  const store::CheckStandard stored = store_->AddCheckStandard(cs);
  EXPECT_EQ(stored.serial, "CS-1");
  try {
    store_->AddCheckStandard(cs);
    FAIL() << "registered twice";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kConflict);
    EXPECT_NE(std::string(e.what()).find("CS-1"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("line2-table1"), std::string::npos);
  }
  const auto list = store_->ListCheckStandards("line2-table1");
  ASSERT_EQ(list.size(), 1U);
  EXPECT_EQ(list[0].interval_s, 7 * 86400);
  EXPECT_TRUE(store_->ListCheckStandards("other").empty());
}

TEST_P(StoreTest, StationRunsAreKeptWithTheirCalibrationAndReadInOrder) {
  for (int i = 1; i <= 5; ++i) {
    store_->AddCalibration(StationCalibration("CS-1", i, store::StationRunKind::kCheckStandard),
                           Render, std::nullopt);
  }
  store_->AddCalibration(StationCalibration("P-1", 9, store::StationRunKind::kProduction), Render,
                         std::nullopt);
  store::StationRunQuery q;
  q.station_id = "line2-table1";
  q.kind = store::StationRunKind::kCheckStandard;
  const auto oldest = store_->ListStationRuns(q);
  ASSERT_EQ(oldest.size(), 5U);
  EXPECT_EQ(oldest[0].serial, "CS-1");
  EXPECT_TRUE(oldest[0].quality_passed);
  ASSERT_EQ(oldest[0].values.size(), 2U);
  EXPECT_EQ(oldest[0].values[0].quantity, "declination_offset_deg");
  EXPECT_DOUBLE_EQ(oldest[0].values[0].value, 0.1);
  EXPECT_EQ(oldest[4].values[1].value, 1.0 + 1e-17 * 5);  // exact round trip
  q.newest_first = true;
  q.limit = 2;
  const auto newest = store_->ListStationRuns(q);
  ASSERT_EQ(newest.size(), 2U);
  EXPECT_DOUBLE_EQ(newest[0].values[0].value, 0.5);
  q.limit = 100;
  q.newest_first = false;
  q.after = oldest[2].created_at;
  EXPECT_EQ(store_->ListStationRuns(q).size(), 2U);
  q.kind = store::StationRunKind::kProduction;
  q.after.reset();
  EXPECT_EQ(store_->ListStationRuns(q).size(), 1U);
  // Only the quantities asked for are read back.
  q.quantities = {"gain_x", "not_monitored"};
  const auto only = store_->ListStationRuns(q);
  ASSERT_EQ(only.size(), 1U);
  ASSERT_EQ(only[0].values.size(), 1U);
  EXPECT_EQ(only[0].values[0].quantity, "gain_x");
  q.quantities.clear();
  const auto summary = store_->FindStation("line2-table1");
  ASSERT_TRUE(summary.has_value());
  EXPECT_EQ(summary->runs, 6);
  const auto all = store_->ListStations();
  bool listed = false;
  for (const auto& s : all) listed |= s.id == "line2-table1";
  EXPECT_TRUE(listed);
  q.limit = 0;
  EXPECT_THROW(store_->ListStationRuns(q), Error);
}

// A series is counted from the places its runs carry (0005_station_run_ordinals.sql): the count
// agrees with the runs read back, for every series and every start time, with failed runs,
// another station's runs and another standard's runs in between; the shapes that are no series
// (every check standard together, one serial's production runs) are counted by scanning.
TEST_P(StoreTest, StationRunsAreCountedByTheirSeriesFromAnyStart) {
  std::vector<store::Timestamp> times;
  int passed_production = 0;
  for (int i = 0; i < 36; ++i) {
    const bool production = i % 3 == 2;
    const std::string serial =
        production ? "P-" + std::to_string(i % 2) : (i % 3 ? "CS-2" : "CS-1");
    store::NewCalibration c = StationCalibration(
        serial, i + 1,
        production ? store::StationRunKind::kProduction : store::StationRunKind::kCheckStandard);
    const bool passed = i % 4 != 1;
    c.status = passed ? store::CalibrationStatus::kAccepted : store::CalibrationStatus::kRejected;
    c.quality_passed = passed;
    if (i % 7 == 3) c.station_id = "line2-table2";
    passed_production += production && passed && c.station_id == "line2-table1" ? 1 : 0;
    times.push_back(store_->AddCalibration(c, Render, std::nullopt).calibration.created_at);
  }
  store::StationRunQuery q;
  q.station_id = "line2-table1";
  q.limit = 1000;
  EXPECT_EQ(store_->CountStationRuns(q), passed_production);
  ASSERT_GT(passed_production, 5);
  const std::vector<std::pair<store::StationRunKind, std::string>> shapes = {
      {store::StationRunKind::kProduction, ""},
      {store::StationRunKind::kCheckStandard, "CS-1"},
      {store::StationRunKind::kCheckStandard, "CS-2"},
      {store::StationRunKind::kCheckStandard, ""},
      {store::StationRunKind::kProduction, "P-1"}};
  for (const auto& [kind, serial] : shapes) {
    q.kind = kind;
    q.serial = serial;
    for (std::size_t k = 0; k <= times.size(); ++k) {
      q.after = k == 0 ? std::nullopt : std::optional<store::Timestamp>(times[k - 1]);
      EXPECT_EQ(store_->CountStationRuns(q),
                static_cast<std::int64_t>(store_->ListStationRuns(q).size()))
          << store::WireName(kind) << " '" << serial << "' after run " << k;
    }
  }
}

TEST_P(StoreTest, StationEventsAreAppendedAndListedNewestFirst) {
  store::NewStationEvent e{"line2-table1", store::StationEventKind::kStatus,
                           "out_of_control: beyond_3sigma on declination_offset_deg", "magcal",
                           store::Now()};
  store_->AddStationEvent(e);
  e.kind = store::StationEventKind::kAction;
  e.text = "steel cabinet moved away";
  e.who = "A. Operator";
  const store::StationEvent action = store_->AddStationEvent(e);
  EXPECT_GT(action.seq, 0);
  const auto all = store_->ListStationEvents("line2-table1", std::nullopt, 10);
  ASSERT_EQ(all.size(), 2U);
  EXPECT_EQ(all[0].text, "steel cabinet moved away");
  EXPECT_LT(all[1].created_at, all[0].created_at);
  const auto actions =
      store_->ListStationEvents("line2-table1", store::StationEventKind::kAction, 10);
  ASSERT_EQ(actions.size(), 1U);
  EXPECT_EQ(actions[0].who, "A. Operator");
}

}  // namespace
}  // namespace magcal::storage::testing
