#pragma once
// Request bodies of the black-box server tests: a reduced simulated paper protocol
// (36 samples per turn, one turn, both repetitions) rendered as the JSON a station
// POSTs. Deterministic in the seed.

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "magcal/sim/host.h"
#include "magcal/sim/simulator.h"
#include "magcal/wire/calibration_request.h"

namespace magcal::testing {

inline sim::Simulation ReducedRun(std::uint64_t seed) {
  sim::SimulationOptions o = sim::SimulationOptions::ScenarioA();
  o.samples_per_turn = 36;
  o.turns = 1;
  o.seed = seed;
  return sim::SimulateProtocol(sim::ErrorProfile{}, o);
}

/// A reduced run of a thermal sensor (gain tempcos up to −3000 ppm/°C, offset tempcos up to
/// 50 nT/°C, a quadratic term): a chamber plateau at `chamber_C` after `start_C`, or a plain
/// run without one.
inline sim::SimulationOptions ThermalPlateauOptions(std::optional<double> chamber_C, double start_C,
                                                    std::uint64_t seed) {
  sim::SimulationOptions o = sim::SimulationOptions::ScenarioA();
  o.samples_per_turn = 36;
  o.turns = 1;
  o.seed = seed;
  if (chamber_C) {
    sim::ThermalRun run;
    run.profile.gain_tempco_ppm_per_C = {-3000.0, 1200.0, 400.0};
    run.profile.gain_quadratic_ppm_per_C2 = {3.0, -2.0, 1.0};
    run.profile.offset_tempco_nT_per_C = {50.0, -20.0, 10.0};
    run.chamber_C = *chamber_C;
    run.start_C = start_C;
    o.thermal = run;
  }
  return o;
}

inline std::string CalibrationBody(const sim::Simulation& s, const std::string& method = "robust") {
  wire::CalibrationRequest r;
  r.station_id = "line2-table1";
  r.site = {30.67, 104.06, 500.0, "2020-01-01"};
  r.reference.model = "igrf13";
  // The simulator's field is IGRF-13 at 2020.0 with its declination: the
  // simulated turntable's yaw zero points to geographic north.
  r.yaw_zero = wire::YawZero::kGeographicNorth;
  r.method = ParseMethod(method).value();
  // Moved in, not assigned from the literal: GCC 12 at -O3 warns there (-Wrestrict, a false
  // positive) in the Release build.
  r.output_unit = std::string("V");
  r.table = s.table;
  return wire::RenderCalibrationJson(r);
}

/// A reduced robust run posted as `station`; `steel`: the field the sensor sees is turned 0.3°
/// east and 300 nT stronger than the model the station names (docs/spec/model.md §16.5).
inline std::string StationBody(std::uint64_t seed, bool steel,
                               const std::string& station = "line2-table1") {
  sim::SimulationOptions o = sim::SimulationOptions::ScenarioA();
  o.samples_per_turn = 36;
  o.turns = 1;
  o.seed = seed;
  if (steel) {
    const ReferenceField f = o.true_field;
    o.true_field = ReferenceField::FromFid(f.total_nT() + 300.0, f.inclination_deg(),
                                           f.declination_deg() + 0.3);
  }
  std::string body = CalibrationBody(sim::SimulateProtocol(sim::ErrorProfile{}, o));
  const std::string from = "\"station_id\":\"line2-table1\"";
  const auto at = body.find(from);
  if (at != std::string::npos) body.replace(at, from.size(), "\"station_id\":\"" + station + "\"");
  return body;
}

/// The host every product of these tests is built in: 800 nT of hard iron, 2 % of soft iron.
inline sim::Host TestHost() {
  sim::Host h;
  h.soft_iron << 1.02, 0.01, -0.005, 0.01, 0.985, 0.004, -0.005, 0.004, 1.01;
  h.hard_iron_nT = {600.0, -450.0, 250.0};
  return h;
}

/// A body of poses of `installed` at the test site (as the reduced factory run's).
inline std::string PosesBody(const SensorModel& installed, sim::PoseRunOptions o,
                             const nlohmann::json& gates = nlohmann::json::object()) {
  wire::CalibrationRequest r;
  r.station_id = "line2-table1";
  r.site = {30.67, 104.06, 500.0, "2020-01-01"};
  r.reference.model = "igrf13";
  r.yaw_zero = wire::YawZero::kGeographicNorth;
  r.method = Method::kAuto;
  r.output_unit = std::string("V");
  r.table = sim::SimulatePoses(installed, o);
  nlohmann::json body = nlohmann::json::parse(wire::RenderCalibrationJson(r));
  if (!gates.empty()) body["gates"] = gates;
  return body.dump();
}

inline SensorModel Installed() { return TestHost().Installed(sim::ErrorProfile{}.Truth()); }

}  // namespace magcal::testing
