// Products against the real binary (docs/spec/api.md §11, docs/spec/model.md §17): a sensor
// calibrated at the factory is built into a host; its installation is fitted on top of the
// factory set, served as the product's effective set with its lineage; a new factory version
// leaves that set and its ETag alone and says it moved on; acceptance checks are stored as
// found and say which figure failed by how much; bad input is 4xx naming what is wrong.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "calibration_bodies.h"
#include "magcal/sim/simulator.h"
#include "magcal/testing/server_process.h"
#include "magcal/wire/calibration_request.h"

namespace magcal::testing {
namespace {

using nlohmann::json;

class Products : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { server_ = new ServerProcess(); }
  static void TearDownTestSuite() { delete server_; }

  static httplib::Result Post(const std::string& path, const std::string& body) {
    return server_->Client()->Post(path, body, "application/json");
  }
  static json Expect(const httplib::Result& res, int status) {
    EXPECT_TRUE(res);
    if (!res) return json();
    EXPECT_EQ(res->status, status) << res->body.substr(0, 600);
    return res->body.empty() ? json() : json::parse(res->body, nullptr, false);
  }
  static void Factory(const std::string& sensor, std::uint64_t seed) {
    Expect(Post("/v1/sensors/" + sensor + "/calibrations", CalibrationBody(ReducedRun(seed))), 201);
  }
  static json Install(const std::string& product, const std::string& query, const std::string& body,
                      int status = 201) {
    return Expect(Post("/v1/products/" + product + "/installations?" + query, body), status);
  }
  static ServerProcess* server_;
};
ServerProcess* Products::server_ = nullptr;

TEST_F(Products, AKnownAttitudeInstallationRecoversTheHostAndServesTheEffectiveSet) {
  Factory("SN-P-1", 11);
  sim::PoseRunOptions o;
  o.seed = 3;
  const json inst = Install("PR-1", "sensor_serial=SN-P-1", PosesBody(Installed(), o));
  ASSERT_EQ(inst["status"], "accepted") << inst["quality"].dump();
  EXPECT_EQ(inst["version"], 1);
  EXPECT_EQ(inst["factory"]["sensor_serial"], "SN-P-1");
  EXPECT_EQ(inst["factory"]["version"], 1);
  EXPECT_TRUE(inst["attitudes_known"].get<bool>());
  const sim::Host host = TestHost();
  for (std::size_t i = 0; i < 3; ++i) {
    const auto e = static_cast<Eigen::Index>(i);
    EXPECT_NEAR(inst["host"]["hard_iron_nT"][i].get<double>(), host.hard_iron_nT(e), 40.0);
    EXPECT_NEAR(inst["host"]["soft_iron"][i][i].get<double>(), host.soft_iron(e, e), 2e-3);
  }
  // The raw samples are kept byte for byte.
  auto raw = server_->Client()->Get(inst["samples"].get<std::string>());
  ASSERT_TRUE(raw);
  EXPECT_EQ(raw->status, 200);
  EXPECT_EQ(raw->body, PosesBody(Installed(), o));
  // The effective set is served as a sensor's set is, with its lineage.
  auto res = server_->Client()->Get("/v1/products/PR-1/parameters");
  const json set = Expect(res, 200);
  EXPECT_EQ(set["serial"], "PR-1");
  EXPECT_EQ(set["version"], 1);
  EXPECT_EQ(set["digest"], inst["parameters"]["digest"]);
  EXPECT_EQ(res->get_header_value("ETag"), "\"" + set["digest"].get<std::string>() + "\"");
  EXPECT_EQ(set["lineage"]["installation_id"], inst["id"]);
  EXPECT_FALSE(set["lineage"]["factory_moved_on"].get<bool>());
  EXPECT_EQ(set["matrix"], inst["parameters"]["matrix"]);
  auto pinned = server_->Client()->Get("/v1/products/PR-1/installations/1");
  EXPECT_EQ(Expect(pinned, 200)["id"], inst["id"]);
  // The product page is a shell (its script reads the API), served like the station page.
  auto page = server_->Client()->Get("/products/PR-1");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  EXPECT_NE(page->body.find("/assets/product.js"), std::string::npos);
}

TEST_F(Products, AnAttitudeFreeInstallationKeepsTheFactoryMisalignment) {
  Factory("SN-P-2", 12);
  sim::PoseRunOptions o;
  o.attitudes_known = false;
  o.poses = 300;
  o.seed = 4;
  const json inst = Install("PR-2", "sensor_serial=SN-P-2", PosesBody(Installed(), o));
  ASSERT_EQ(inst["status"], "accepted") << inst["quality"].dump();
  EXPECT_FALSE(inst["attitudes_known"].get<bool>());
  // S is symmetric attitude-free, and the rotation gate says it is not observable.
  for (std::size_t r = 0; r < 3; ++r)
    for (std::size_t k = 0; k < 3; ++k)
      EXPECT_NEAR(inst["host"]["soft_iron"][r][k].get<double>(),
                  inst["host"]["soft_iron"][k][r].get<double>(), 1e-9);
  EXPECT_NE(inst["quality"].dump().find("Not observable without attitudes"), std::string::npos);
}

// Lineage: re-calibrating the sensor at the factory leaves the product's effective set and its
// ETag unchanged, and the answer (body and header, on a 304 too) says the factory set moved on.
TEST_F(Products, ANewFactoryVersionLeavesTheEffectiveSetAndItsETagAndSaysItMovedOn) {
  Factory("SN-P-3", 13);
  Install("PR-3", "sensor_serial=SN-P-3", PosesBody(Installed(), {}));
  auto before = server_->Client()->Get("/v1/products/PR-3/parameters");
  const json set1 = Expect(before, 200);
  const std::string etag = before->get_header_value("ETag");
  EXPECT_FALSE(before->has_header("Magcal-Factory-Moved-On"));
  Factory("SN-P-3", 14);  // factory version 2
  auto after = server_->Client()->Get("/v1/products/PR-3/parameters");
  const json set2 = Expect(after, 200);
  EXPECT_EQ(after->get_header_value("ETag"), etag);
  EXPECT_EQ(set2["digest"], set1["digest"]);
  EXPECT_EQ(set2["matrix"], set1["matrix"]);
  EXPECT_EQ(set2["offset"], set1["offset"]);
  EXPECT_TRUE(set2["lineage"]["factory_moved_on"].get<bool>());
  EXPECT_EQ(set2["lineage"]["factory_version"], 1);
  EXPECT_EQ(set2["lineage"]["factory_current_version"], 2);
  EXPECT_NE(set2["lineage"]["note"].get<std::string>().find("moved on to version 2"),
            std::string::npos);
  EXPECT_EQ(after->get_header_value("Magcal-Factory-Moved-On"), "2");
  auto revalidated =
      server_->Client()->Get("/v1/products/PR-3/parameters", {{"If-None-Match", etag}});
  ASSERT_TRUE(revalidated);
  EXPECT_EQ(revalidated->status, 304);
  EXPECT_EQ(revalidated->get_header_value("Magcal-Factory-Moved-On"), "2");
  // A new installation on the new factory set is the product's version 2, on factory version 2.
  const json inst2 = Install("PR-3", "sensor_serial=SN-P-3", PosesBody(Installed(), {}));
  EXPECT_EQ(inst2["version"], 2);
  EXPECT_EQ(inst2["factory"]["version"], 2);
  const json set3 = Expect(server_->Client()->Get("/v1/products/PR-3/parameters"), 200);
  EXPECT_FALSE(set3["lineage"]["factory_moved_on"].get<bool>());
  EXPECT_NE(set3["digest"], set1["digest"]);
  // Version 1 stays what it was.
  EXPECT_EQ(Expect(server_->Client()->Get("/v1/products/PR-3/parameters?version=1"), 200)["digest"],
            set1["digest"]);
}

TEST_F(Products, BadFactoryReferencesAreNamedAndBlindSamplesAreStoredRejectedWithTheirGate) {
  const std::string body = PosesBody(Installed(), {});
  json p = Install("PR-4", "sensor_serial=SN-NOBODY", body, 404);
  EXPECT_NE(p.dump().find("SN-NOBODY"), std::string::npos);
  Factory("SN-P-4", 15);
  p = Install("PR-4", "sensor_serial=SN-P-4&factory_version=7", body, 404);
  EXPECT_NE(p.dump().find("factory version 7"), std::string::npos);
  json rejected_factory = json::parse(CalibrationBody(ReducedRun(16)));
  rejected_factory["gates"] = {{"coverage", 0.999}};
  Expect(Post("/v1/sensors/SN-P-5/calibrations", rejected_factory.dump()), 201);
  p = Install("PR-4", "sensor_serial=SN-P-5", body, 409);
  EXPECT_NE(p.dump().find("SN-P-5"), std::string::npos);
  p = Install("PR-4", "", body, 400);
  EXPECT_NE(p.dump().find("sensor_serial"), std::string::npos);
  p = Install("PR-4", "sensor_serial=SN-P-4", PosesBody(Installed(), {}, {{"nonsense", 1.0}}), 422);
  EXPECT_NE(p.dump().find("/gates/nonsense"), std::string::npos);
  EXPECT_EQ(Expect(server_->Client()->Get("/v1/products/PR-4/parameters"), 404)["status"], 404);
  // Attitude-free over a fifth of the sphere: the samples cannot see the host.
  sim::PoseRunOptions o;
  o.attitudes_known = false;
  o.sphere_fraction = 0.05;
  const json blind = Install("PR-4", "sensor_serial=SN-P-4", PosesBody(Installed(), o));
  EXPECT_EQ(blind["status"], "rejected");
  EXPECT_TRUE(blind["version"].is_null());
  bool coverage_named = false;
  for (const json& g : blind["quality"]["gates"])
    coverage_named |= g["name"] == "coverage" && !g["passed"].get<bool>();
  EXPECT_TRUE(coverage_named) << blind["quality"].dump();
  EXPECT_NE(blind["quality"]["reasons"].dump().find("of the sphere is covered"), std::string::npos);
  // Attitude-free with no field magnitude (the site model refused, no surveyed F): rejected by
  // the field_magnitude gate, nothing fitted.
  o.sphere_fraction = 1.0;
  const json no_f =
      Install("PR-4", "sensor_serial=SN-P-4&field_magnitude=surveyed", PosesBody(Installed(), o));
  EXPECT_EQ(no_f["status"], "rejected");
  EXPECT_TRUE(no_f["host"].is_null());
  ASSERT_FALSE(no_f["quality"]["gates"].empty());
  EXPECT_EQ(no_f["quality"]["gates"][0]["name"], "field_magnitude");
  EXPECT_FALSE(no_f["quality"]["gates"][0]["passed"].get<bool>()) << no_f["quality"].dump();
  Install("PR-4", "sensor_serial=SN-P-4&field_magnitude=maybe", PosesBody(Installed(), o), 400);
  const json list = Expect(server_->Client()->Get("/v1/products/PR-4/installations"), 200);
  ASSERT_EQ(list["items"].size(), 2U);
  EXPECT_EQ(list["items"][1]["id"], blind["id"]);
  EXPECT_EQ(Expect(server_->Client()->Get("/v1/products/PR-4/parameters"), 404)["status"], 404);
}

TEST_F(Products, ChecksAreStoredAsFoundAndAFailedOneSaysWhichFigureByHowMuch) {
  Factory("SN-P-6", 17);
  Install("PR-6", "sensor_serial=SN-P-6", PosesBody(Installed(), {}));
  sim::PoseRunOptions o;
  o.poses = 12;
  o.samples_per_pose = 5;
  o.seed = 8;
  // The product's own set on the product: passes.
  const json good = Expect(Post("/v1/products/PR-6/checks", PosesBody(Installed(), o)), 201);
  EXPECT_TRUE(good["passed"].get<bool>()) << good.dump();
  EXPECT_EQ(good["subject"], "product");
  EXPECT_EQ(good["set"]["version"], 1);
  ASSERT_EQ(good["figures"].size(), 4U);
  EXPECT_EQ(good["poses"].size(), 12U);
  // The factory set of the sensor checked inside the host: the host's field shows.
  const json bad = Expect(Post("/v1/sensors/SN-P-6/checks", PosesBody(Installed(), o)), 201);
  EXPECT_FALSE(bad["passed"].get<bool>());
  EXPECT_EQ(bad["subject"], "sensor");
  ASSERT_FALSE(bad["reasons"].empty());
  EXPECT_NE(bad["reasons"][0].get<std::string>().find("error"), std::string::npos)
      << bad["reasons"].dump();
  // Stored, newest first, with their poses.
  const json sensor = Expect(server_->Client()->Get("/v1/sensors/SN-P-6/checks"), 200);
  ASSERT_EQ(sensor["items"].size(), 1U);
  EXPECT_EQ(sensor["items"][0]["id"], bad["id"]);
  const json product = Expect(server_->Client()->Get("/v1/products/PR-6/checks"), 200);
  ASSERT_EQ(product["items"].size(), 1U);
  auto raw = server_->Client()->Get(good["samples"].get<std::string>());
  ASSERT_TRUE(raw);
  EXPECT_EQ(raw->body, PosesBody(Installed(), o));
  // Too few poses is 422 (nothing stored); a pinned version that does not exist is 404.
  o.poses = 4;
  Expect(Post("/v1/products/PR-6/checks", PosesBody(Installed(), o)), 422);
  o.poses = 12;
  json p = Expect(Post("/v1/products/PR-6/checks?version=5", PosesBody(Installed(), o)), 404);
  EXPECT_NE(p.dump().find("version 5"), std::string::npos);
  EXPECT_EQ(Expect(server_->Client()->Get("/v1/products/PR-6/checks"), 200)["items"].size(), 1U);
}

// A sensor whose current set is a thermal one (docs/spec/api.md §10): an installation or an
// acceptance check on it is 409 naming the version and the way on (not a 500 for a set that
// has no calibration of its own); pinned to a plain plateau calibration, both work.
TEST_F(Products, AThermalCurrentSetIsNamedAndAPlainVersionCanBePinned) {
  const std::string query =
      "?latitude_deg=30.67&longitude_deg=104.06&altitude_m=500&date=2020-01-01&model=igrf13&"
      "yaw_zero=geographic_north&method=robust";
  json ids = json::array();
  double previous = 20.0;
  std::uint64_t seed = 40;
  for (const double t : {-40.0, -10.0, 20.0, 50.0, 70.0}) {
    const std::string csv = wire::RenderSamplesCsv(
        sim::SimulateProtocol(sim::ErrorProfile{}, ThermalPlateauOptions(t, previous, ++seed))
            .table);
    ids.push_back(
        Expect(server_->Client()->Post("/v1/sensors/SN-P-T/calibrations" + query, csv, "text/csv"),
               201)["id"]);
    previous = t;
  }
  const json model = Expect(
      Post("/v1/sensors/SN-P-T/thermal-models", json{{"calibrations", ids}, {"t0_C", 20}}.dump()),
      201);
  ASSERT_EQ(model["version"], 6) << model.dump().substr(0, 400);
  const json refused = Install("PR-T", "sensor_serial=SN-P-T", PosesBody(Installed(), {}), 409);
  EXPECT_NE(refused["detail"].get<std::string>().find(
                "Version 6 of sensor 'SN-P-T' is a thermal parameter set"),
            std::string::npos)
      << refused.dump();
  EXPECT_NE(refused["detail"].get<std::string>().find("?factory_version=N"), std::string::npos);
  sim::PoseRunOptions o;
  o.poses = 12;
  o.samples_per_pose = 5;
  const json check = Expect(Post("/v1/sensors/SN-P-T/checks", PosesBody(Installed(), o)), 409);
  EXPECT_NE(check["detail"].get<std::string>().find("?version=N"), std::string::npos)
      << check.dump();
  const json pinned =
      Install("PR-T", "sensor_serial=SN-P-T&factory_version=3", PosesBody(Installed(), {}));
  EXPECT_EQ(pinned["factory"]["version"], 3) << pinned.dump().substr(0, 400);
  Expect(Post("/v1/sensors/SN-P-T/checks?version=3", PosesBody(Installed(), o)), 201);
}

}  // namespace
}  // namespace magcal::testing
