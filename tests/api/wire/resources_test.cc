#include "magcal/wire/resources.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <functional>

#include "magcal/wire/validation.h"

namespace magcal::wire {
namespace {

ParameterSet Sample() {
  Matrix3 m;
  m << 5.0e-5, 1.2e-7, -3.3e-7, 6.3e-7, 4.9e-5, 2.0e-8, -1.78e-6, 1.1e-7, 5.1e-5;
  return MakeParameterSet("MAG-0001", 4, "0123456789abcdef0123456789abcdef", "2026-12-13T08:00:00Z",
                          "V", m, Vector3(2.5013, 2.4987, 2.5101));
}

TEST(ParameterSet, CompensationMatrixIsTheInverse) {
  const ParameterSet s = Sample();
  EXPECT_TRUE((s.compensation_matrix * s.matrix).isApprox(Matrix3::Identity(), 1e-12));
}

/// The set of the documented canonical form (no digest needed).
ParameterSet CanonicalSample() {
  ParameterSet s;
  s.serial = "S1";
  s.version = 2;
  s.unit = "V";
  s.matrix = Matrix3::Identity() * 0.5;
  s.offset = Vector3(1.0, -0.000125, 1e-5);
  return s;
}

TEST(ParameterSet, CanonicalJsonIsExactlyTheDocumentedForm) {
  const ParameterSet s = CanonicalSample();
  EXPECT_EQ(
      CanonicalParameterJson(s),
      R"({"matrix":[[0.5,0.0,0.0],[0.0,0.5,0.0],[0.0,0.0,0.5]],"offset":[1.0,-0.000125,1e-05],)"
      R"("serial":"S1","unit":"V","version":2})");
}

TEST(ParameterSet, DigestIsStableAndVerifies) {
  const ParameterSet s = Sample();
  EXPECT_EQ(s.digest, ParameterDigest(Sample()));
  EXPECT_EQ(s.digest.rfind("sha256:", 0), 0U);
  EXPECT_EQ(s.digest.size(), 7U + 64U);
  EXPECT_TRUE(VerifyParameterDigest(s));
  EXPECT_EQ(ParameterETag(s), "\"" + s.digest + "\"");
  ParameterSet tampered = s;
  tampered.matrix(1, 1) = std::nextafter(tampered.matrix(1, 1), 1.0);
  EXPECT_FALSE(VerifyParameterDigest(tampered));
  ParameterSet other_version = s;
  other_version.version = 5;
  EXPECT_FALSE(VerifyParameterDigest(other_version));
}

TEST(ParameterSet, RoundTripsThroughJsonExactlyAndStillVerifies) {
  const ParameterSet s = Sample();
  const ParameterSet back = ParseParameterSet(Dump(ToJson(s)));
  EXPECT_EQ(back, s);
  EXPECT_TRUE(VerifyParameterDigest(back));
}

ThermalBlock SampleBlock() {
  ThermalBlock b;
  b.t0_C = 20.0;
  b.min_C = -40.5;
  b.max_C = 70.25;
  b.order = 1;
  for (int i = 0; i < 12; ++i) {
    b.coefficients.push_back({0.5 * i, 1e-7 * (i - 6)});
    b.std.push_back({1e-9, 2e-10});
  }
  return b;
}

TEST(ParameterSet, ThermalCanonicalJsonHoldsTheTemperatureBlockBetweenSerialAndUnit) {
  ParameterSet s = CanonicalSample();
  const std::string flat = CanonicalParameterJson(s);
  s.temperature = SampleBlock();
  s.temperature->coefficients.assign(12, {0.0, 0.0});
  s.temperature->std.assign(12, {0.0, 0.0});
  const std::string zeros =
      "[[0.0,0.0],[0.0,0.0],[0.0,0.0],[0.0,0.0],[0.0,0.0],[0.0,0.0],"
      "[0.0,0.0],[0.0,0.0],[0.0,0.0],[0.0,0.0],[0.0,0.0],[0.0,0.0]]";
  EXPECT_EQ(
      CanonicalParameterJson(s),
      R"({"matrix":[[0.5,0.0,0.0],[0.0,0.5,0.0],[0.0,0.0,0.5]],"offset":[1.0,-0.000125,1e-05],)"
      R"("serial":"S1","temperature":{"coefficients":)" +
          zeros + R"(,"order":1,"range_C":[-40.5,70.25],"std":)" + zeros +
          R"(,"t0_C":20.0},"unit":"V","version":2})");
  EXPECT_NE(CanonicalParameterJson(s), flat);
}

TEST(ParameterSet, ThermalSetDigestCoversTheBlockAndRoundTrips) {
  const ParameterSet plain = Sample();
  const ParameterSet s =
      MakeParameterSet(plain.serial, plain.version, plain.calibration_id, plain.created_at,
                       plain.unit, plain.matrix, plain.offset, SampleBlock());
  EXPECT_NE(s.digest, plain.digest);
  EXPECT_TRUE(VerifyParameterDigest(s));
  ParameterSet tampered = s;
  tampered.temperature->coefficients[4][1] = std::nextafter(1e-7 * -2, 1.0);
  EXPECT_FALSE(VerifyParameterDigest(tampered));
  tampered = s;
  tampered.temperature->max_C = 70.0;
  EXPECT_FALSE(VerifyParameterDigest(tampered));
  const ParameterSet back = ParseParameterSet(Dump(ToJson(s)));
  EXPECT_EQ(back, s);
  EXPECT_TRUE(VerifyParameterDigest(back));
  // A set without a block renders without the member and keeps its old digest.
  EXPECT_FALSE(ToJson(plain).contains("temperature"));
  EXPECT_EQ(plain.digest,
            MakeParameterSet(plain.serial, plain.version, plain.calibration_id, plain.created_at,
                             plain.unit, plain.matrix, plain.offset, std::nullopt)
                .digest);
}

TEST(ParameterSet, MalformedTemperatureBlocksAreRefusedNamingThePointer) {
  const auto refused = [](const std::function<void(nlohmann::json&)>& change,
                          const std::string& pointer) {
    nlohmann::json doc = ToJson(MakeParameterSet("S", 1, "id", "t", "V", Matrix3::Identity(),
                                                 Vector3::Zero(), SampleBlock()));
    change(doc["temperature"]);
    try {
      (void)ParameterSetFromJson(doc);
      ADD_FAILURE() << "accepted " << doc["temperature"].dump();
    } catch (const ValidationError& e) {
      EXPECT_EQ(e.errors().at(0).pointer, pointer) << e.what();
    }
  };
  refused([](nlohmann::json& t) { t["order"] = 3; }, "/temperature/order");
  refused([](nlohmann::json& t) { t["range_C"] = {30, 10}; }, "/temperature/range_C");
  refused([](nlohmann::json& t) { t["coefficients"][3] = {1.0}; }, "/temperature/coefficients/3");
  refused([](nlohmann::json& t) { t["std"].erase(0); }, "/temperature/std");
  refused([](nlohmann::json& t) { t.erase("t0_C"); }, "/temperature/t0_C");
}

TEST(ParameterSet, SingularMatrixIsRefused) {
  EXPECT_THROW((void)MakeParameterSet("S", 1, "id", "t", "V", Matrix3::Zero(), Vector3::Zero()),
               magcal::Error);
}

CalibrationResource SampleResource() {
  CalibrationResource r;
  r.id = "abc";
  r.serial = "MAG-0001";
  r.version = 4;
  r.status = "rejected";
  r.created_at = "2026-12-13T08:00:00Z";
  r.station_id = "line2-table1";
  r.method = "robust";
  r.reference_field = {"igrf14", 33968.3, -1348.9, 37938.9, 50941.4, 48.138, -2.274};
  r.parameters.unit = "V";
  r.parameters.matrix = Sample().matrix;
  r.parameters.offset = Sample().offset;
  DeriveStagedTerms(r.parameters);
  r.parameters.estimated_field = EstimatedField{48.1, -2.2};
  r.quality.passed = false;
  r.quality.gates = {{"residual_rms", true, 1.1, 2.0, ""},
                     {"coverage", false, 0.1, 0.3, "Only 10% of the sphere was covered."},
                     {"offset_bounds", true, 61000.0, 50000.0, "reported, not judged", false}};
  r.quality.reasons = {"Only 10% of the sphere was covered."};
  r.quality.field_error_nT = {{4000.5, 5000.25, 4900.0}, {1000.0, 1200.0, 1100.5}};
  r.quality.roll_error_deg = BeforeAfter{{6.0, 7.0, 6.5}, {2.0, 2.5, 2.25}};
  r.quality.evaluated_on = "validate";
  r.quality.evaluation_samples = 78000;
  r.quality.evaluation_outliers = 31;
  r.quality.solver = SolverDoc{"CONVERGENCE", 7, 1234.5, 610.25, true};
  r.quality.noise_model = NoiseModelDoc{0.0011, 0.043, "estimated", 0.05};
  r.quality.parameter_std = ParameterStd{Matrix3::Constant(1e-9), Vector3::Constant(1e-4)};
  r.quality.samples_used = 390000;
  r.quality.outliers_rejected = 12;
  return r;
}

TEST(CalibrationResource, RoundTripsThroughJsonExactly) {
  const CalibrationResource r = SampleResource();
  EXPECT_EQ(ParseCalibrationResource(Dump(ToJson(r))), r);
  CalibrationResource no_optional = r;
  no_optional.version.reset();
  no_optional.parameters.estimated_field.reset();
  no_optional.quality.roll_error_deg.reset();
  no_optional.quality.parameter_std.reset();
  no_optional.quality.solver.reset();
  no_optional.quality.noise_model.reset();
  no_optional.quality.field_error_nT.after.p95.reset();
  const nlohmann::json j = ToJson(no_optional);
  EXPECT_TRUE(j.at("version").is_null());
  EXPECT_FALSE(j.at("quality").contains("roll_error_deg"));
  EXPECT_EQ(ParseCalibrationResource(j.dump()), no_optional);
}

TEST(CalibrationResource, CarriesTheParameterCovarianceAndTheTemperaturesExactly) {
  CalibrationResource r = SampleResource();
  ParameterCovariance c = ParameterCovariance::Identity() * 1e-18;
  c(0, 9) = c(9, 0) = -3.25e-15;  // M and c correlated
  c(11, 11) = 4e-10;
  r.quality.parameter_covariance = c;
  r.temperature = TemperatureStats{-40.25, -40.0, -39.75, 16128};
  const nlohmann::json j = ToJson(r);
  EXPECT_EQ(j.at("quality").at("parameter_covariance").size(), 12U);
  EXPECT_EQ(j.at("quality").at("parameter_covariance").at(0).at(9), -3.25e-15);
  EXPECT_EQ(j.at("temperature").at("mean_C"), -40.0);
  EXPECT_EQ(j.at("temperature").at("samples"), 16128);
  EXPECT_EQ(ParseCalibrationResource(Dump(j)), r);
  EXPECT_FALSE(ToJson(SampleResource()).contains("temperature"));  // absent without
  EXPECT_FALSE(ToJson(SampleResource()).at("quality").contains("parameter_covariance"));
  nlohmann::json bad = j;
  bad["quality"]["parameter_covariance"][3].erase(0);
  EXPECT_THROW((void)ParseCalibrationResource(bad.dump()), ValidationError);
}

TEST(CalibrationResource, CarriesSolverNoiseModelAndInlierFigures) {
  const nlohmann::json q = ToJson(SampleResource()).at("quality");
  EXPECT_EQ(q.at("solver").at("termination"), "CONVERGENCE");
  EXPECT_EQ(q.at("solver").at("iterations"), 7);
  EXPECT_EQ(q.at("solver").at("initial_cost"), 1234.5);
  EXPECT_EQ(q.at("solver").at("final_cost"), 610.25);
  EXPECT_EQ(q.at("solver").at("converged"), true);
  EXPECT_EQ(q.at("noise_model").at("angle_sigma_deg"), 0.043);
  EXPECT_EQ(q.at("noise_model").at("angle_sigma_source"), "estimated");
  EXPECT_EQ(q.at("noise_model").at("sensor_noise"), 0.0011);
  EXPECT_EQ(q.at("field_error_nT").at("after").at("p95"), 1100.5);
  EXPECT_EQ(q.at("roll_error_deg").at("before").at("p95"), 6.5);
  EXPECT_EQ(q.at("evaluation_samples"), 78000);
  EXPECT_EQ(q.at("evaluation_outliers"), 31);
  // Documents stored before these members existed still parse, without them.
  nlohmann::json old = ToJson(SampleResource());
  for (const char* m : {"solver", "noise_model", "evaluation_samples", "evaluation_outliers"})
    old["quality"].erase(m);
  old["quality"]["field_error_nT"]["after"].erase("p95");
  const CalibrationResource parsed = ParseCalibrationResource(old.dump());
  EXPECT_FALSE(parsed.quality.solver);
  EXPECT_FALSE(parsed.quality.noise_model);
  EXPECT_FALSE(parsed.quality.evaluation_outliers);
  EXPECT_FALSE(parsed.quality.field_error_nT.after.p95);
  old["quality"]["solver"] = {{"termination", "CONVERGENCE"}};
  EXPECT_THROW((void)ParseCalibrationResource(old.dump()), ValidationError);
}

TEST(CalibrationResource, GatesSayWhetherTheyWereJudged) {
  nlohmann::json j = ToJson(SampleResource());
  EXPECT_EQ(j["quality"]["gates"][0]["judged"], true);
  EXPECT_EQ(j["quality"]["gates"][2]["judged"], false);
  // Documents stored before `judged` existed read as judged gates.
  j["quality"]["gates"][1].erase("judged");
  EXPECT_TRUE(ParseCalibrationResource(j.dump()).quality.gates[1].judged);
  j["quality"]["gates"][0]["judged"] = "no";
  EXPECT_THROW((void)ParseCalibrationResource(j.dump()), ValidationError);
}

TEST(CalibrationResource, StagedTermsComeFromTheMatrixRows) {
  const CalibrationResource r = SampleResource();
  EXPECT_DOUBLE_EQ(r.parameters.sensitivity(0), r.parameters.matrix.row(0).norm());
  EXPECT_DOUBLE_EQ(*r.parameters.misalignment.a21,
                   r.parameters.matrix(1, 0) / r.parameters.matrix.row(1).norm());
  EXPECT_DOUBLE_EQ(*r.parameters.misalignment.a12,
                   r.parameters.matrix(0, 1) / r.parameters.matrix.row(0).norm());
  EXPECT_TRUE(r.parameters.misalignment.reason.empty());
}

TEST(CalibrationResource, AZeroRowHasNoUnitRowAndSaysSoInsteadOfANaN) {
  CalibrationResource r = SampleResource();
  r.parameters.matrix.row(1).setZero();  // a dead Y output
  DeriveStagedTerms(r.parameters);
  EXPECT_FALSE(r.parameters.misalignment.a21.has_value());
  EXPECT_TRUE(r.parameters.misalignment.a31.has_value());
  EXPECT_THAT(r.parameters.misalignment.reason, ::testing::HasSubstr("The Y row of the matrix"));
  const nlohmann::json j = nlohmann::json::parse(Dump(ToJson(r)));  // no NaN: Dump would throw
  EXPECT_TRUE(j["parameters"]["misalignment"]["a21"].is_null());
  const CalibrationResource back = ParseCalibrationResource(j.dump());
  EXPECT_EQ(back.parameters.misalignment, r.parameters.misalignment);
  // Two dead outputs are named once each, in axis order.
  r.parameters.matrix.row(0).setZero();
  DeriveStagedTerms(r.parameters);
  EXPECT_FALSE(r.parameters.misalignment.a12.has_value());
  EXPECT_THAT(r.parameters.misalignment.reason,
              ::testing::HasSubstr("The X, Y rows of the matrix are zero"));
}

TEST(CalibrationResource, ParserNamesTheMissingMember) {
  nlohmann::json j = ToJson(SampleResource());
  j["quality"]["gates"][1].erase("limit");
  try {
    (void)ParseCalibrationResource(j.dump());
    FAIL();
  } catch (const ValidationError& e) {
    EXPECT_EQ(e.errors().at(0).pointer, "/quality/gates/1/limit");
  }
  EXPECT_THROW((void)ParseCalibrationResource("{"), ValidationError);
}

TEST(FieldAnswer, UsesTheApiKeyNamesAndRoundTrips) {
  FieldAnswer a{"igrf14", "2020-01-01", 2020.0,  30.67,   104.06, 500,    33968.3,
                -1348.9,  37938.9,      33995.1, 50941.4, 48.138, -2.274, {10.5, -3.25, 20.125}};
  const nlohmann::json j = ToJson(a);
  for (const char* key :
       {"model", "date", "decimal_year", "latitude_deg", "longitude_deg", "altitude_m", "north_nT",
        "east_nT", "down_nT", "horizontal_nT", "total_nT", "inclination_deg", "declination_deg"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j.at("secular_variation").at("down_nT_per_year"), 20.125);
  EXPECT_EQ(ParseFieldAnswer(Dump(j)), a);
}

TEST(Problem, RendersRfc9457WithPointersAndParameters) {
  Problem p;
  p.type = "https://magcal.example/problems/invalid-samples";
  p.title = "Unprocessable calibration request";
  p.status = 422;
  p.detail = "2 problems";
  p.instance = "/v1/sensors/S/calibrations";
  AppendErrors(p,
               {{"/samples/rows/17/4", "A cell must be a number.", {}, true},
                {{}, "Must be a number.", "latitude_deg", true}},
               3);
  const nlohmann::json j = ToJson(p);
  EXPECT_EQ(j.at("errors").at(0).at("pointer"), "/samples/rows/17/4");
  EXPECT_EQ(j.at("errors").at(1).at("parameter"), "latitude_deg");
  EXPECT_EQ(j.at("errors_omitted"), 3);
  EXPECT_EQ(ParseProblem(j.dump()), p);
}

TEST(Pages, CarryTheNextPageTokenOnlyWhenThereIsOne) {
  Page<ParameterSet> page{{Sample(), Sample()}, "tok"};
  EXPECT_EQ(ParseParameterPage(Dump(ToJson(page))), page);
  page.next_page_token.reset();
  const nlohmann::json j = ToJson(page);
  EXPECT_FALSE(j.contains("next_page_token"));
  EXPECT_EQ(ParseParameterPage(j.dump()), page);
  Page<CalibrationResource> calibrations{{SampleResource()}, std::nullopt};
  EXPECT_EQ(ParseCalibrationPage(Dump(ToJson(calibrations))), calibrations);
}

TEST(Dump, RefusesNonFiniteNumbers) {
  EXPECT_THROW((void)Dump(nlohmann::json{{"x", std::nan("")}}), magcal::Error);
  EXPECT_EQ(Dump(nlohmann::json{{"x", 0.1}}), R"({"x":0.1})");
}

}  // namespace
}  // namespace magcal::wire
