// POST /v1/sensors/{serial}/thermal-models against the real binary (docs/spec/api.md §10,
// docs/spec/model.md §18): plateau calibrations of a simulated thermal sensor are stored,
// the model across them is answered with its verdict (a dry run, or a model that fails) or
// stored as the sensor's thermal parameter set and served as its current set, and every
// unusable request is 4xx naming what is wrong.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "calibration_bodies.h"
#include "magcal/sim/simulator.h"
#include "magcal/testing/server_process.h"
#include "magcal/wire/calibration_request.h"
#include "magcal/wire/resources.h"

namespace magcal::testing {
namespace {

using nlohmann::json;

const char* kQuery =
    "?latitude_deg=30.67&longitude_deg=104.06&altitude_m=500&date=2020-01-01&model=igrf13&"
    "yaw_zero=geographic_north&method=robust";

class ThermalModels : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    server_ = new ServerProcess();
    ids_ = new std::vector<std::string>();
    double previous = 20.0;
    std::uint64_t seed = 30;
    for (const double t : {-40.0, -10.0, 20.0, 50.0, 70.0}) {
      ids_->push_back(Submit("SN-THERM-1", t, previous, ++seed));
      previous = t;
    }
  }
  static void TearDownTestSuite() {
    delete server_;
    delete ids_;
  }
  /// One plateau run of the sensor posted as CSV; its calibration id ("" on failure).
  static std::string Submit(const std::string& serial, std::optional<double> chamber_C,
                            double start_C, std::uint64_t seed, const std::string& extra = "") {
    const sim::SimulationOptions o = ThermalPlateauOptions(chamber_C, start_C, seed);
    const std::string csv =
        wire::RenderSamplesCsv(sim::SimulateProtocol(sim::ErrorProfile{}, o).table);
    auto res = server_->Client()->Post("/v1/sensors/" + serial + "/calibrations" + kQuery + extra,
                                       csv, "text/csv");
    EXPECT_TRUE(res && res->status == 201) << (res ? res->body.substr(0, 400) : "no answer");
    return res && res->status == 201 ? json::parse(res->body)["id"].get<std::string>() : "";
  }
  static std::string CurrentBody(const std::string& serial) {
    auto res = server_->Client()->Get("/v1/sensors/" + serial + "/parameters");
    EXPECT_TRUE(res && res->status == 200) << (res ? res->body : "no answer");
    return res ? res->body : "";
  }
  static httplib::Result Fit(const std::string& serial, const json& body) {
    return server_->Client()->Post("/v1/sensors/" + serial + "/thermal-models", body.dump(),
                                   "application/json");
  }
  /// Expects `status` and a problem whose text names `words`.
  static void ExpectRefused(const httplib::Result& res, int status, const std::string& words) {
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, status) << res->body;
    EXPECT_NE(res->body.find(words), std::string::npos) << res->body;
  }
  static ServerProcess* server_;
  static std::vector<std::string>* ids_;
};
ServerProcess* ThermalModels::server_ = nullptr;
std::vector<std::string>* ThermalModels::ids_ = nullptr;

TEST_F(ThermalModels, FivePlateausGiveAnAcceptedQuadraticModelWithItsVerdict) {
  const std::string before = CurrentBody("SN-THERM-1");
  auto res = Fit("SN-THERM-1", {{"calibrations", *ids_}, {"t0_C", 20}, {"dry_run", true}});
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200) << res->body;
  const json m = json::parse(res->body);
  EXPECT_TRUE(m["passed"].get<bool>()) << m["reasons"].dump();
  EXPECT_EQ(m["temperature"]["order"], 2);
  EXPECT_EQ(m["temperature"]["t0_C"], 20.0);
  EXPECT_LT(m["temperature"]["range_C"][0].get<double>(), -40.0);
  EXPECT_GT(m["temperature"]["range_C"][1].get<double>(), 70.0);
  ASSERT_EQ(m["temperature"]["coefficients"].size(), 12U);
  EXPECT_EQ(m["temperature"]["coefficients"][0].size(), 3U);
  EXPECT_NEAR(m["tempcos"]["gain_ppm_per_C"][0].get<double>(), -3000.0, 30.0);
  EXPECT_NEAR(m["tempcos"]["offset_nT_per_C"][0].get<double>(), 50.0, 2.0);
  EXPECT_EQ(m["leave_one_out"].size(), 5U);
  EXPECT_EQ(m["gates"].size(), 6U);
  // Order 1 asked for: the leave-one-plateau-out gate says it is too low.
  auto low = Fit("SN-THERM-1", {{"calibrations", *ids_}, {"t0_C", 20}, {"order", 1}});
  ASSERT_TRUE(low);
  ASSERT_EQ(low->status, 200) << low->body;
  EXPECT_FALSE(json::parse(low->body)["passed"].get<bool>());
  EXPECT_NE(low->body.find("the order is too low"), std::string::npos) << low->body;
  // Neither the dry run nor the failed model changed the current set.
  EXPECT_EQ(CurrentBody("SN-THERM-1"), before);
}

TEST_F(ThermalModels, APassingModelIsStoredAsTheCurrentThermalParameterSet) {
  const wire::ParameterSet before = wire::ParseParameterSet(CurrentBody("SN-THERM-1"));
  EXPECT_FALSE(before.temperature);
  auto res = Fit("SN-THERM-1", {{"calibrations", *ids_}, {"t0_C", 20}});
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 201) << res->body;
  const std::int64_t v = before.version + 1;
  EXPECT_EQ(res->get_header_value("Location"),
            "/v1/sensors/SN-THERM-1/parameters?version=" + std::to_string(v));
  const json answer = json::parse(res->body);
  EXPECT_TRUE(answer["passed"].get<bool>());
  EXPECT_EQ(answer["version"], v);
  EXPECT_EQ(answer["calibrations"], json(*ids_));
  // The current set is the thermal one: M and c at T₀, the block, a digest that covers it.
  const std::string body = CurrentBody("SN-THERM-1");
  const wire::ParameterSet set = wire::ParseParameterSet(body);
  EXPECT_EQ(set.version, v);
  EXPECT_EQ(set.calibration_id, answer["id"].get<std::string>());
  EXPECT_TRUE(wire::VerifyParameterDigest(set));
  ASSERT_TRUE(set.temperature);
  EXPECT_EQ(set.temperature->t0_C, 20.0);
  EXPECT_EQ(set.temperature->order, 2);
  EXPECT_EQ(set.temperature->min_C, answer["temperature"]["range_C"][0].get<double>());
  for (int i = 0; i < 9; ++i) {
    EXPECT_EQ(set.matrix(i / 3, i % 3),
              set.temperature->coefficients[static_cast<std::size_t>(i)][0]);
  }
  EXPECT_EQ(set.offset(2), set.temperature->coefficients[11][0]);
  EXPECT_EQ(json::parse(body)["temperature"], answer["parameter_set"]["temperature"]);
  wire::ParameterSet flat = set;
  flat.temperature.reset();
  EXPECT_NE(wire::ParameterDigest(flat), set.digest);
  // ETag, 304, the pinned version, the bulk listing.
  auto client = server_->Client();
  auto head = client->Get("/v1/sensors/SN-THERM-1/parameters");
  ASSERT_TRUE(head);
  EXPECT_EQ(head->get_header_value("ETag"), wire::ParameterETag(set));
  auto again = client->Get("/v1/sensors/SN-THERM-1/parameters",
                           {{"If-None-Match", wire::ParameterETag(set)}});
  ASSERT_TRUE(again);
  EXPECT_EQ(again->status, 304);
  auto pinned = client->Get("/v1/sensors/SN-THERM-1/parameters?version=" + std::to_string(v));
  ASSERT_TRUE(pinned);
  EXPECT_EQ(pinned->body, body);
  auto old =
      client->Get("/v1/sensors/SN-THERM-1/parameters?version=" + std::to_string(before.version));
  ASSERT_TRUE(old);
  EXPECT_EQ(wire::ParseParameterSet(old->body), before);
  auto bulk = client->Get("/v1/parameters?page_size=1000");
  ASSERT_TRUE(bulk);
  bool listed = false;
  const json listing = json::parse(bulk->body);
  for (const auto& item : listing["items"]) {
    if (item["serial"] != "SN-THERM-1") continue;
    listed = true;
    EXPECT_EQ(wire::ParameterSetFromJson(item), set);
  }
  EXPECT_TRUE(listed) << bulk->body;
  // The stored model: the 201 answer, by the set's id.
  auto model = client->Get("/v1/thermal-models/" + set.calibration_id);
  ASSERT_TRUE(model);
  EXPECT_EQ(model->status, 200);
  EXPECT_EQ(model->body, res->body);
  auto unknown = client->Get("/v1/thermal-models/0123456789abcdef0123456789abcdef");
  ASSERT_TRUE(unknown);
  EXPECT_EQ(unknown->status, 404);
  // A plain calibration after it becomes current; the thermal version stays pinned.
  Submit("SN-THERM-1", std::nullopt, 20.0, 91);
  const wire::ParameterSet after = wire::ParseParameterSet(CurrentBody("SN-THERM-1"));
  EXPECT_EQ(after.version, v + 1);
  EXPECT_FALSE(after.temperature);
  auto still = client->Get("/v1/sensors/SN-THERM-1/parameters?version=" + std::to_string(v));
  ASSERT_TRUE(still);
  EXPECT_EQ(still->body, body);
}

TEST_F(ThermalModels, UnusablePlateausAre422NamingTheCalibration) {
  const std::vector<std::string>& id = *ids_;
  ExpectRefused(Fit("SN-THERM-1", {{"calibrations", {id[0], id[4]}}, {"t0_C", 20}}), 422,
                "at least 3 plateau calibrations");
  const std::string other = Submit("SN-THERM-2", 35.0, 20.0, 77);
  ExpectRefused(Fit("SN-THERM-1", {{"calibrations", {id[0], id[2], other}}, {"t0_C", 20}}), 422,
                "/calibrations/2");
  ExpectRefused(Fit("SN-THERM-1", {{"calibrations", {id[0], id[2], other}}, {"t0_C", 20}}), 422,
                "another sensor");
  const std::string rejected = Submit("SN-THERM-1", 35.0, 20.0, 78, "&gate.coverage=0.999");
  ExpectRefused(Fit("SN-THERM-1", {{"calibrations", {id[0], id[2], rejected}}, {"t0_C", 20}}), 422,
                "was rejected");
  const std::string plain = Submit("SN-THERM-1", std::nullopt, 20.0, 79);
  ExpectRefused(Fit("SN-THERM-1", {{"calibrations", {id[0], plain, id[4]}}, {"t0_C", 20}}), 422,
                "recorded no temperature");
  const std::string near20 = Submit("SN-THERM-1", 22.0, 20.0, 80);
  ExpectRefused(Fit("SN-THERM-1", {{"calibrations", {id[0], id[2], near20, id[4]}}, {"t0_C", 20}}),
                422, "closer than the minimum separation of 5.0 °C");
  ExpectRefused(Fit("SN-THERM-1", {{"calibrations", {id[0], id[2], near20, id[4]}},
                                   {"t0_C", 20},
                                   {"min_plateau_separation_C", 1},
                                   {"dry_run", true}}),
                200, "\"passed\"");
  ExpectRefused(Fit("SN-THERM-1", {{"calibrations", {id[0], id[2], "0123abcd"}}, {"t0_C", 20}}),
                422, "Calibration 0123abcd does not exist");
}

/// The JSON body (docs/spec/api.md §3.1) of one plateau run of the thermal sensor.
std::string PlateauBody(double chamber_C, double start_C, std::uint64_t seed) {
  return CalibrationBody(
      sim::SimulateProtocol(sim::ErrorProfile{}, ThermalPlateauOptions(chamber_C, start_C, seed)));
}

TEST_F(ThermalModels, OnePostWithEveryPlateauEndsInTheSameModelAsTheTwoStepRoute) {
  std::vector<std::string> bodies;
  double previous = 20.0;
  std::uint64_t seed = 60;
  for (const double t : {-40.0, -10.0, 20.0, 50.0, 70.0}) {
    bodies.push_back(PlateauBody(t, previous, ++seed));
    previous = t;
  }
  auto client = server_->Client();
  // Two steps: each plateau a calibration, then the model across them.
  json ids = json::array();
  for (const std::string& body : bodies) {
    auto res = client->Post("/v1/sensors/SN-THERM-A/calibrations", body, "application/json");
    ASSERT_TRUE(res && res->status == 201) << (res ? res->body : "no answer");
    ids.push_back(json::parse(res->body)["id"]);
  }
  auto two = Fit("SN-THERM-A", {{"calibrations", ids}, {"t0_C", 20}});
  ASSERT_TRUE(two);
  ASSERT_EQ(two->status, 201) << two->body;
  // One step: the same plateaus in one body.
  json plateaus = json::array();
  for (const std::string& body : bodies) plateaus.push_back(json::parse(body));
  auto one = client->Post("/v1/sensors/SN-THERM-B/thermal-calibrations",
                          json{{"plateaus", plateaus}, {"t0_C", 20}}.dump(), "application/json");
  ASSERT_TRUE(one);
  ASSERT_EQ(one->status, 201) << one->body.substr(0, 600);
  EXPECT_EQ(one->get_header_value("Location"), "/v1/sensors/SN-THERM-B/parameters?version=6");
  const json a = json::parse(two->body);
  const json b = json::parse(one->body);
  EXPECT_EQ(b["temperature"], a["temperature"]);
  EXPECT_EQ(b["tempcos"], a["tempcos"]);
  EXPECT_EQ(b["parameter_set"]["matrix"], a["parameter_set"]["matrix"]);
  EXPECT_EQ(b["parameter_set"]["offset"], a["parameter_set"]["offset"]);
  ASSERT_EQ(b["calibrations"].size(), 5U);
  // Each plateau is a stored calibration of its own, its samples kept.
  for (const auto& id : b["calibrations"]) {
    auto c = client->Get("/v1/calibrations/" + id.get<std::string>());
    ASSERT_TRUE(c && c->status == 200);
    EXPECT_EQ(json::parse(c->body)["serial"], "SN-THERM-B");
    auto samples = client->Get("/v1/calibrations/" + id.get<std::string>() + "/samples");
    ASSERT_TRUE(samples && samples->status == 200);
  }
  EXPECT_EQ(wire::ParseParameterSet(CurrentBody("SN-THERM-B")).temperature,
            wire::ParseParameterSet(CurrentBody("SN-THERM-A")).temperature);
  // The sensor list counts calibrations, not the thermal set that took version 6.
  auto sensors = client->Get("/v1/sensors?page_size=1000");
  ASSERT_TRUE(sensors && sensors->status == 200);
  const json list = json::parse(sensors->body);
  bool listed = false;
  for (const auto& item : list["items"]) {
    if (item["serial"] != "SN-THERM-B") continue;
    listed = true;
    EXPECT_EQ(item["current_version"], 6);
    EXPECT_EQ(item["calibration_count"], 5);
    EXPECT_EQ(item["accepted_count"], 5);
    EXPECT_EQ(item["rejected_count"], 0);
  }
  EXPECT_TRUE(listed) << sensors->body;
}

// One acquisition across every plateau (docs/spec/api.md §10, model.md §18.6b): the run's
// segments are grouped by their median temperature into plateaus, each stored as a calibration,
// and the model is the one the plateau bodies give.
TEST_F(ThermalModels, OneRunAcrossEveryPlateauIsSplitByTemperatureIntoTheSameModel) {
  std::vector<sim::Simulation> runs;
  double previous = 20.0;
  std::uint64_t seed = 80;
  for (const double t : {-40.0, -10.0, 20.0, 50.0, 70.0}) {
    runs.push_back(
        sim::SimulateProtocol(sim::ErrorProfile{}, ThermalPlateauOptions(t, previous, ++seed)));
    previous = t;
  }
  // The run: every plateau's segments renumbered after the previous ones, in time order.
  sim::Simulation whole = runs.front();
  whole.table = {};
  json plateaus = json::array();
  for (std::size_t k = 0; k < runs.size(); ++k) {
    plateaus.push_back(json::parse(CalibrationBody(runs[k])));
    const int shift = 1000 * static_cast<int>(k);
    for (Segment seg : runs[k].table.segments) {
      seg.id += shift;
      whole.table.segments.push_back(seg);
    }
    for (Sample row : runs[k].table.rows) {
      row.segment += shift;
      whole.table.rows.push_back(row);
    }
    const auto& t = runs[k].table.temperature_C;
    whole.table.temperature_C.insert(whole.table.temperature_C.end(), t.begin(), t.end());
  }
  const json run = json::parse(CalibrationBody(whole));
  auto client = server_->Client();
  auto split = client->Post("/v1/sensors/SN-THERM-D/thermal-calibrations",
                            json{{"run", run}, {"t0_C", 20}}.dump(), "application/json");
  ASSERT_TRUE(split);
  ASSERT_EQ(split->status, 201) << split->body.substr(0, 600);
  auto listed = client->Post("/v1/sensors/SN-THERM-E/thermal-calibrations",
                             json{{"plateaus", plateaus}, {"t0_C", 20}}.dump(), "application/json");
  ASSERT_TRUE(listed);
  ASSERT_EQ(listed->status, 201) << listed->body.substr(0, 600);
  const json a = json::parse(split->body);
  const json b = json::parse(listed->body);
  ASSERT_EQ(a["calibrations"].size(), 5U);
  EXPECT_EQ(a["temperature"]["order"], b["temperature"]["order"]);
  EXPECT_EQ(a["temperature"]["range_C"], b["temperature"]["range_C"]);
  for (std::size_t i = 0; i < 12; ++i) {
    for (std::size_t k = 0; k < a["temperature"]["coefficients"][i].size(); ++k) {
      const double x = a["temperature"]["coefficients"][i][k];
      const double y = b["temperature"]["coefficients"][i][k];
      EXPECT_NEAR(x, y, 1e-9 * std::max(1.0, std::abs(y))) << "parameter " << i << " term " << k;
    }
  }
  // Each plateau is a calibration of its own, coldest first, its samples that plateau's rows.
  auto first = client->Get("/v1/calibrations/" + a["calibrations"][0].get<std::string>());
  ASSERT_TRUE(first && first->status == 200);
  EXPECT_LT(json::parse(first->body)["temperature"]["mean_C"].get<double>(), -30.0)
      << first->body.substr(0, 400);
  // A run without temperatures cannot be split; both members, or neither, are 400.
  sim::Simulation plain = runs.front();
  plain.table.temperature_C.clear();
  ExpectRefused(
      client->Post("/v1/sensors/SN-THERM-F/thermal-calibrations",
                   json{{"run", json::parse(CalibrationBody(plain))}, {"t0_C", 20}}.dump(),
                   "application/json"),
      422, "the run carries no temperature_C column");
  ExpectRefused(
      client->Post("/v1/sensors/SN-THERM-F/thermal-calibrations",
                   json{{"run", json::object()}, {"plateaus", json::array()}, {"t0_C", 20}}.dump(),
                   "application/json"),
      400, "either plateaus");
}

TEST_F(ThermalModels, AOnePostBodyWithABadPlateauStoresNothingAndNamesIt) {
  json plateaus = json::array();
  for (const double t : {-10.0, 20.0, 50.0}) plateaus.push_back(json::parse(PlateauBody(t, 20, 7)));
  json bad = plateaus;
  bad[1]["samples"]["rows"][3][4] = "x";
  ExpectRefused(
      server_->Client()->Post("/v1/sensors/SN-THERM-C/thermal-calibrations",
                              json{{"plateaus", bad}, {"t0_C", 20}}.dump(), "application/json"),
      400, "/plateaus/1/samples/rows/3/4");
  ExpectRefused(
      server_->Client()->Post("/v1/sensors/SN-THERM-C/thermal-calibrations",
                              json{{"plateaus", {plateaus[0], plateaus[1]}}, {"t0_C", 20}}.dump(),
                              "application/json"),
      422, "at least 3 plateaus");
  ExpectRefused(server_->Client()->Post("/v1/sensors/SN-THERM-C/thermal-calibrations",
                                        json{{"plateaus", plateaus}}.dump(), "application/json"),
                400, "/t0_C");
  // Over 16 MiB: 413 before it is parsed.
  const std::string huge = "{\"t0_C\": 20, \"plateaus\": [" + std::string(17u << 20, ' ') + "]}";
  ExpectRefused(server_->Client()->Post("/v1/sensors/SN-THERM-C/thermal-calibrations", huge,
                                        "application/json"),
                413, "at most 16 MiB");
  auto none = server_->Client()->Get("/v1/sensors/SN-THERM-C/calibrations");
  ASSERT_TRUE(none);
  EXPECT_EQ(none->status, 404) << none->body;
}

TEST_F(ThermalModels, MalformedRequestsAre400NamingTheMember) {
  ExpectRefused(Fit("SN-THERM-1", {{"calibrations", *ids_}}), 400, "/t0_C");
  ExpectRefused(Fit("SN-THERM-1", {{"calibrations", *ids_}, {"t0_C", 20}, {"colour", 1}}), 400,
                "Unknown member 'colour'");
  ExpectRefused(Fit("SN-THERM-1", {{"calibrations", "x"}, {"t0_C", 20}}), 400, "/calibrations");
  ExpectRefused(
      Fit("SN-THERM-1", {{"calibrations", *ids_}, {"t0_C", 20}, {"sensor_class", "squid"}}), 400,
      "fluxgate, amr or hall");
  auto text = server_->Client()->Post("/v1/sensors/SN-THERM-1/thermal-models", "{}", "text/plain");
  ASSERT_TRUE(text);
  EXPECT_EQ(text->status, 415) << text->body;
}

}  // namespace
}  // namespace magcal::testing
