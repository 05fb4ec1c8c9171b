// The installation and acceptance-check figures of docs/estimators.md "Installation
// calibration and the acceptance check" (docs/spec/model.md §17), on simulated units:
// each a production sensor (sim::DrawSensorProfile) with its own factory calibration
// (tests/core/estimate/test_support.h, FactoryCalibration), built into a host of the
// family of issue 32 (|h| up to 5 000 nT, every entry of S within ±5 % of I).
//
//   magcal_installation_rates --units 200            # the documented figures
//   magcal_installation_rates --units 200 --check    # the CTest: exit 1 if a figure is off

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "magcal/estimate/acceptance_check.h"
#include "magcal/estimate/installation.h"
#include "magcal/sim/host.h"
#include "repro_cli.h"
#include "test_support.h"

namespace {

using magcal::CheckInput;
using magcal::FactorySet;
using magcal::InstallationInput;
using magcal::InstallationOutcome;
using magcal::SensorModel;
using magcal::sim::Host;
using magcal::sim::PoseRunOptions;

struct Args {
  int units = 200;
  int poses = 100;             // installation poses (10 samples each)
  int free_samples = 600;      // attitude-free orientations
  double free_fraction = 0.6;  // of the sphere
  int check_poses = 12;
  double install_angle_error_deg = 0.0;  // the installation fixture's per-pose setting σ
  bool check = false;
};

// The fixture of the acceptance check (declared σ; the simulation draws with the same σ).
constexpr magcal::FixtureUncertainty kFixture{0.02, 5.0, 0.01, 0.01};

struct Unit {
  magcal::sim::ErrorProfile profile;
  FactorySet factory;
  Host host;
  SensorModel installed;  // the truth of the built product
};

Unit MakeUnit(int u, const magcal::sim::HostFamily& family) {
  const auto seed = static_cast<std::uint64_t>(u + 1);
  Unit unit;
  unit.profile = magcal::sim::DrawSensorProfile(seed);
  unit.factory = magcal::testing::FactoryCalibration(unit.profile, seed);
  unit.host = magcal::sim::DrawHost(family, seed + 100000);
  unit.installed = unit.host.Installed(unit.profile.Truth());
  return unit;
}

// The installation runs: known attitudes (a.poses poses of 10 samples, exact angles) and
// attitude-free (a.free_samples orientations over a.free_fraction of the sphere).
PoseRunOptions KnownRun(const Args& a, std::uint64_t seed) {
  PoseRunOptions o;
  o.poses = a.poses;
  o.angle_error_deg = a.install_angle_error_deg;
  o.seed = seed;
  return o;
}
PoseRunOptions FreeRun(const Args& a, std::uint64_t seed) {
  PoseRunOptions o;
  o.attitudes_known = false;
  o.poses = a.free_samples;
  o.samples_per_pose = 1;
  o.sphere_fraction = a.free_fraction;
  o.seed = seed;
  return o;
}

InstallationOutcome Install(const Unit& unit, PoseRunOptions o) {
  InstallationInput in;
  in.factory = unit.factory;
  in.table = magcal::sim::SimulatePoses(unit.installed, o);
  in.reference = o.true_field;
  // The gate's default 5 000 nT judges |h| and ‖S − I‖₂·F each (model.md §17.5): the issue's
  // family (|h| ≤ 5 000 nT, S within 5 % of I) passes it.
  return magcal::FitInstallation(in);
}

// z = (estimate − truth)/std of every S entry and h component.
void AddZ(const InstallationOutcome& out, const Eigen::Matrix3d& s, const Eigen::Vector3d& h,
          std::vector<double>& z) {
  const auto& e = *out.estimate;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      if (out.attitudes_known || j >= i)
        z.push_back((e.soft_iron(i, j) - s(i, j)) / e.soft_iron_std(i, j));
    }
    z.push_back((e.hard_iron_nT(i) - h(i)) / e.hard_iron_std_nT(i));
  }
}

double FieldRms(const magcal::SampleTable& t, const SensorModel& set, double f_nT) {
  const magcal::Compensator comp(set);
  double sum = 0.0;
  for (const auto& row : t.rows) {
    const double e = comp.Apply(row.v).norm() - f_nT;
    sum += e * e;
  }
  return std::sqrt(sum / static_cast<double>(t.rows.size()));
}

struct ZStats {
  double rms = 0.0;
  double beyond3 = 0.0;  // fraction with |z| > 3
};
ZStats Stats(const std::vector<double>& z) {
  ZStats s;
  for (double v : z) {
    s.rms += v * v;
    if (std::abs(v) > 3.0) s.beyond3 += 1.0;
  }
  s.rms = std::sqrt(s.rms / static_cast<double>(z.size()));
  s.beyond3 /= static_cast<double>(z.size());
  return s;
}

bool Claim(bool ok, const std::string& what) {
  std::printf("  %s  %s\n", ok ? "ok  " : "FAIL", what.c_str());
  return ok;
}

bool KnownAttitudes(const Args& a) {
  std::vector<double> z, ratios;
  int rejected = 0;
  for (int u = 0; u < a.units; ++u) {
    const Unit unit = MakeUnit(u, {});
    PoseRunOptions o = KnownRun(a, static_cast<std::uint64_t>(u + 1) * 7919);
    const InstallationOutcome out = Install(unit, o);
    if (!out.quality.passed || !out.estimate) {
      ++rejected;
      continue;
    }
    AddZ(out, unit.host.soft_iron, unit.host.hard_iron_nT, z);
    o.seed += 1;  // a fresh repetition: new poses, new noise
    const magcal::SampleTable fresh = magcal::sim::SimulatePoses(unit.installed, o);
    const double f = o.true_field.total_nT();
    ratios.push_back(FieldRms(fresh, out.estimate->effective, f) /
                     FieldRms(fresh, unit.installed, f));
  }
  const ZStats zs = Stats(z);
  const double worst = ratios.empty() ? 0.0 : *std::max_element(ratios.begin(), ratios.end());
  std::printf("known attitudes: %d units, %d poses x 10 samples each\n", a.units, a.poses);
  std::printf("  rejected %d; fresh-repetition |B|-F rms / noise floor: median %.4f max %.4f\n",
              rejected, magcal::testing::Median(ratios), worst);
  std::printf("  S and h against their reported std: rms z %.3f, |z| > 3 in %.2f %% of %zu\n",
              zs.rms, 100.0 * zs.beyond3, z.size());
  bool ok = Claim(rejected == 0, "every good installation is accepted");
  ok &= Claim(worst <= 1.1, "fresh-repetition field rms <= 1.1 x the noise floor");
  ok &=
      Claim(zs.rms > 0.8 && zs.rms < 1.25 && zs.beyond3 <= 0.01,
            "S and h within 3 sigma of their reported std (rms z in (0.8, 1.25), <= 1 % beyond 3)");
  return ok;
}

bool AttitudeFree(const Args& a) {
  std::vector<double> z, conditioning;
  int rejected = 0;
  double rotation_caught = 0.0;
  for (int u = 0; u < a.units; ++u) {
    const Unit unit = MakeUnit(u, {});
    const PoseRunOptions o = FreeRun(a, static_cast<std::uint64_t>(u + 1) * 104729);
    const InstallationOutcome out = Install(unit, o);
    if (!out.quality.passed || !out.estimate) {
      ++rejected;
      continue;
    }
    AddZ(out, magcal::LeftPolarFactor(unit.host.soft_iron), unit.host.hard_iron_nT, z);
    for (const auto& g : out.quality.gates) {
      if (g.name == "conditioning") conditioning.push_back(g.value);
    }
    bool said = false;
    for (const auto& g : out.quality.gates) {
      said |= g.name == "rotation" && !g.judged && g.reason.rfind("Not observable", 0) == 0;
    }
    rotation_caught += said ? 1.0 : 0.0;
  }
  const ZStats zs = Stats(z);
  std::printf("attitude-free: %d units, %d samples over %.0f %% of the sphere\n", a.units,
              a.free_samples, 100.0 * a.free_fraction);
  std::printf("  rejected %d; symmetric S and h: rms z %.3f, |z| > 3 in %.2f %% of %zu\n", rejected,
              zs.rms, 100.0 * zs.beyond3, z.size());
  std::printf("  conditioning (scaled information): median %.3g min %.3g\n",
              magcal::testing::Median(conditioning),
              *std::min_element(conditioning.begin(), conditioning.end()));
  bool ok = Claim(rejected == 0, "every good attitude-free installation is accepted");
  ok &= Claim(zs.rms > 0.8 && zs.rms < 1.25 && zs.beyond3 <= 0.01,
              "(S Sᵀ)^½ and h within 3 sigma of their reported std");
  ok &= Claim(rotation_caught == a.units - rejected,
              "every one says a rotation is not observable without attitudes");
  return ok;
}

// The site as the unit really sees it: the declared site drawn with its declared σ
// (std::normal_distribution: these rate figures are libstdc++'s, not bit-portable).
magcal::ReferenceField DrawSite(const magcal::ReferenceField& site, std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return magcal::ReferenceField::FromFid(
      site.total_nT() + kFixture.total_std_nT * n(rng),
      site.inclination_deg() + kFixture.inclination_std_deg * n(rng),
      site.declination_deg() + kFixture.declination_std_deg * n(rng));
}

struct SetUnderTest {
  SensorModel set;
  magcal::Matrix12 covariance;
  double noise = 0.0;
};

bool Passes(const SetUnderTest& s, const SensorModel& truth, const Args& a, std::uint64_t seed,
            std::mt19937_64& rng) {
  PoseRunOptions o;
  o.poses = a.check_poses;
  o.samples_per_pose = 10;
  o.angle_error_deg = kFixture.angle_std_deg;
  o.seed = seed;
  const magcal::ReferenceField declared = magcal::sim::ChengduIgrf2020();
  o.true_field = DrawSite(declared, rng);
  CheckInput in;
  in.set = s.set;
  in.covariance = s.covariance;
  in.noise = s.noise;
  in.poses = magcal::PosesFromTable(magcal::sim::SimulatePoses(truth, o));
  in.site = declared;
  in.fixture = kFixture;
  return magcal::RunAcceptanceCheck(in).passed;
}

Eigen::Vector3d RandomDirection(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
}

bool AcceptanceRates(const Args& a) {
  std::mt19937_64 rng(20261224);
  std::vector<Unit> units;
  std::vector<SetUnderTest> sets;
  for (int u = 0; u < a.units; ++u) {
    units.push_back(MakeUnit(u, {}));
    const InstallationOutcome out =
        Install(units.back(), KnownRun(a, static_cast<std::uint64_t>(u + 1) * 7919));
    if (!out.estimate) return Claim(false, "unit " + std::to_string(u) + " could be fitted");
    sets.push_back(
        {out.estimate->effective, out.estimate->effective_covariance, *units.back().factory.noise});
  }
  int false_reject = 0, wrong = 0, magnetised = 0, added = 0, turned = 0;
  for (int u = 0; u < a.units; ++u) {
    const auto seed = static_cast<std::uint64_t>(u + 1) * 15485863;
    const SensorModel& truth = units[static_cast<std::size_t>(u)].installed;
    const SetUnderTest& own = sets[static_cast<std::size_t>(u)];
    false_reject += Passes(own, truth, a, seed, rng) ? 0 : 1;
    const SetUnderTest& other = sets[static_cast<std::size_t>((u + 1) % a.units)];
    wrong += Passes(other, truth, a, seed + 1, rng) ? 0 : 1;
    SensorModel stepped = truth;  // magnetised after its factory calibration: 300 nT offset
    stepped.offset +=
        units[static_cast<std::size_t>(u)].profile.Truth().matrix * (300.0 * RandomDirection(rng));
    magnetised += Passes(own, stepped, a, seed + 2, rng) ? 0 : 1;
    const Host extra = magcal::sim::DrawHost({300.0, 5000.0, 0.05, 0.0}, seed + 3);
    added += Passes(own, extra.Installed(truth), a, seed + 4, rng) ? 0 : 1;
    // A host that turns the sensor 2°, installed attitude-free: the fit cannot see the
    // turn (it says so), and the check must.
    Unit rotated = MakeUnit(u, {0.0, 5000.0, 0.05, 2.0});
    const InstallationOutcome free = Install(rotated, FreeRun(a, seed + 5));
    if (!free.estimate)
      return Claim(false, "turned unit " + std::to_string(u) + " could be fitted");
    const SetUnderTest s{free.estimate->effective, free.estimate->effective_covariance,
                         *rotated.factory.noise};
    turned += Passes(s, rotated.installed, a, seed + 6, rng) ? 0 : 1;
  }
  const double n = a.units;
  std::printf(
      "acceptance check: %d units, %d poses x 10 samples, fixture sigma %.2f deg, "
      "site F %.0f nT, I and D %.2f deg\n",
      a.units, a.check_poses, kFixture.angle_std_deg, kFixture.total_std_nT,
      kFixture.inclination_std_deg);
  std::printf(
      "  false reject of good units %.2f %%; caught: another serial's set %.1f %%, "
      "300 nT offset step %.1f %%, host added after installation %.1f %%, "
      "2 deg turn installed attitude-free %.1f %%\n",
      100.0 * false_reject / n, 100.0 * wrong / n, 100.0 * magnetised / n, 100.0 * added / n,
      100.0 * turned / n);
  bool ok = Claim(false_reject <= 0.01 * n, "false reject <= 1 % of good units");
  ok &= Claim(wrong >= 0.99 * n, "another serial's parameters caught in >= 99 %");
  ok &= Claim(magnetised >= 0.99 * n, "a 300 nT offset step caught in >= 99 %");
  ok &= Claim(added >= 0.99 * n, "a host added after installation (300-5000 nT) caught in >= 99 %");
  ok &=
      Claim(turned >= 0.99 * n, "a 2 deg turn the attitude-free fit cannot see caught in >= 99 %");
  return ok;
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  CLI::App app{"Installation calibration and acceptance-check figures (docs/estimators.md)"};
  app.add_option("--units", a.units, "Simulated units per family")->check(CLI::Range(2, 100000));
  app.add_option("--poses", a.poses, "Installation poses (10 samples each)")
      ->check(CLI::Range(4, 100000));
  app.add_option("--free-samples", a.free_samples, "Attitude-free orientations")
      ->check(CLI::Range(9, 1000000));
  app.add_option("--free-fraction", a.free_fraction, "Attitude-free sphere fraction")
      ->check(CLI::Range(0.05, 1.0));
  app.add_option("--check-poses", a.check_poses, "Acceptance-check poses")
      ->check(CLI::Range(6, 24));
  app.add_option("--install-angle-error", a.install_angle_error_deg,
                 "Installation fixture's per-pose angle sigma, degrees")
      ->check(CLI::Range(0.0, 5.0));
  repro::AddCheck(app, a.check, "every figure of docs/estimators.md holds");
  if (const int rc = repro::Parse(app, argc, argv); rc >= 0) return rc;
  bool ok = KnownAttitudes(a);
  ok &= AttitudeFree(a);
  ok &= AcceptanceRates(a);
  return a.check && !ok ? 1 : 0;
}
