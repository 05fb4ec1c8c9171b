// The figures of docs/estimators.md: every estimator on scenarios A and B
// (docs/spec/model.md §11, §14), medians over seeds of the held-out max |ΔF| and max
// roll error (the 288 static samples of repetition 2); the accuracy cost of
// the sweep summaries (robust on every sample vs on the summaries); and the
// scenario-B roll floor under the two readings of where the turntable's
// angle errors apply (sim::AngleErrorScope).
//
//   magcal_estimator_comparison [--seeds N] [--samples-per-turn N] [--turns N]
//                               [--section methods|summaries|scope|precision|all] [--check]
//
// Defaults: 10 seeds, the full protocol (360 samples per turn, 5 turns).
// --check exits 1 unless every section run keeps the claims docs/estimators.md
// makes of its table (the CTest run: 2 seeds, 24 samples per turn, 1 turn).
// Each claim's comment gives the document's figure and that run's.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

#include "magcal/calib/metrics.h"
#include "magcal/calib/staged.h"
#include "magcal/common/samples.h"
#include "magcal/estimate/calibrate.h"
#include "magcal/estimate/ellipsoid.h"
#include "magcal/estimate/fit_data.h"
#include "magcal/estimate/linear.h"
#include "magcal/estimate/robust.h"
#include "magcal/sim/simulator.h"
#include "repro_cli.h"

namespace {

using magcal::ReferenceField;
using magcal::SensorModel;
using magcal::calib::Evaluate;
using magcal::sim::AngleErrorScope;
using magcal::sim::SimulationOptions;

struct Args {
  int seeds = 10;
  int samples_per_turn = 360;
  int turns = 5;
  std::string section = "all";
  bool check = false;
};

/// The claims of docs/estimators.md the sections test as they print, for --check.
struct Claims {
  std::vector<std::pair<std::string, bool>> list;
  void Add(std::string claim, bool ok) { list.emplace_back(std::move(claim), ok); }
};

bool Near(double value, double reference, double relative) {
  return std::abs(value - reference) <= relative * std::abs(reference);
}

void AddOptions(CLI::App& app, Args& a) {
  app.add_option("--seeds", a.seeds, "Seeds 1..N; the tables give medians over them")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  repro::AddSamplesPerTurn(app, a.samples_per_turn, 3);
  app.add_option("--turns", a.turns, "Turns per sweep")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  app.add_option("--section", a.section, "The table(s) to print")
      ->check(CLI::IsMember({"methods", "summaries", "scope", "precision", "all"}))
      ->capture_default_str();
  repro::AddCheck(app, a.check, "the tables keep the claims of docs/estimators.md");
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

SimulationOptions Options(char scenario, const Args& a, std::uint64_t seed) {
  SimulationOptions o =
      scenario == 'A' ? SimulationOptions::ScenarioA() : SimulationOptions::ScenarioB();
  o.samples_per_turn = a.samples_per_turn;
  o.turns = a.turns;
  o.seed = seed;
  return o;
}

magcal::sim::Simulation Simulate(const SimulationOptions& o) {
  return magcal::sim::SimulateProtocol(magcal::sim::ErrorProfile{}, o);
}

struct Column {
  const char* name;
  std::vector<double> f, roll, seconds;
};

void Methods(const Args& a, char scenario, Claims& claims) {
  Column staged{"staged (paper)", {}, {}, {}}, linear{"linear", {}, {}, {}},
      robust{"robust", {}, {}, {}}, ellipsoid{"ellipsoid", {}, {}, {}},
      truth{"true model and field", {}, {}, {}};
  std::size_t samples = 0;
  for (int seed = 1; seed <= a.seeds; ++seed) {
    const auto s = Simulate(Options(scenario, a, static_cast<std::uint64_t>(seed)));
    samples = s.table.rows.size();
    const auto rows = magcal::RowsWithRole(s.table, magcal::SegmentRole::kFit);
    auto add = [&](Column& c, const SensorModel& m, const ReferenceField& field, double sec) {
      const auto e = Evaluate(s.table, m, field);
      c.f.push_back(e.field_nT.max);
      c.roll.push_back(e.roll_deg.max);
      c.seconds.push_back(sec);
    };
    auto t0 = std::chrono::steady_clock::now();
    const auto st = magcal::calib::SolveStaged(s.table, s.reference_field);
    add(staged, st.model, s.reference_field, Seconds(t0));
    t0 = std::chrono::steady_clock::now();
    const auto lin = magcal::FitLinear(s.table, rows, s.reference_field.nse_nT);
    const double lin_sec = Seconds(t0);
    add(linear, lin.model, s.reference_field, lin_sec);
    t0 = std::chrono::steady_clock::now();
    const auto rob = magcal::FitRobust(s.table, rows, s.reference_field, lin.model);
    add(robust, rob.model, rob.field, lin_sec + Seconds(t0));
    t0 = std::chrono::steady_clock::now();
    std::vector<Eigen::Vector3d> v;
    v.reserve(rows.size());
    for (const std::size_t i : rows) v.push_back(s.table.rows[i].v);
    const auto el = magcal::FitEllipsoidRefined(v, s.reference_field.total_nT());
    add(ellipsoid, el.model, s.reference_field, Seconds(t0));
    add(truth, s.truth, s.true_field, 0.0);
  }
  std::printf(
      "\nScenario %c: held-out statics of repetition 2, median over %d seeds (%d samples/turn, "
      "%d turn(s), %zu samples per run)\n",
      scenario, a.seeds, a.samples_per_turn, a.turns, samples);
  std::printf("| method | max |dF| (nT) | max roll (deg) | fit time (s, median) |\n");
  std::printf("|---|---|---|---|\n");
  for (const Column* c : {&staged, &linear, &robust, &ellipsoid, &truth}) {
    std::printf("| %s | %.1f | %.3f | %s |\n", c->name, Median(c->f), Median(c->roll),
                c == &truth ? "-" : std::to_string(Median(c->seconds)).substr(0, 6).c_str());
  }
  const double tf = Median(truth.f), tr = Median(truth.roll);
  if (scenario == 'A') {
    // Document: linear and robust 73.5 nT / 0.162° = the truth, staged 75.4 / 0.165; the CTest
    // run: 96.6 / 0.152 against 96.8 / 0.151, staged 97.1 / 0.147.
    claims.Add("A: linear and robust at the true model's max |dF| and max roll (within 3 %)",
               Near(Median(linear.f), tf, 0.03) && Near(Median(linear.roll), tr, 0.03) &&
                   Near(Median(robust.f), tf, 0.03) && Near(Median(robust.roll), tr, 0.03));
    claims.Add("A: staged within 10 % of the true model's max |dF| and max roll",
               Near(Median(staged.f), tf, 0.10) && Near(Median(staged.roll), tr, 0.10));
    return;
  }
  // Document: robust 80.7 nT / 0.482° against the truth's 80.9 / 0.506, staged 455.7 / 2.932,
  // linear 706.9 / 2.764; the CTest run: robust 88.3 / 0.451, truth 87.4 / 0.468, staged
  // 440.8 / 2.785, linear 673.7 / 2.596.
  claims.Add("B: robust lands on the true model's floor (max |dF| within 10 %, roll <= +0.05 deg)",
             Near(Median(robust.f), tf, 0.10) && Median(robust.roll) <= tr + 0.05);
  claims.Add(
      "B: robust <= staged / 3 in max |dF| and in max roll",
      3 * Median(robust.f) <= Median(staged.f) && 3 * Median(robust.roll) <= Median(staged.roll));
  claims.Add("B: staged and linear, given IGRF's direction, keep >= 300 nT and >= 1.5 deg",
             Median(staged.f) >= 300 && Median(staged.roll) >= 1.5 && Median(linear.f) >= 300 &&
                 Median(linear.roll) >= 1.5);
}

void Summaries(const Args& a, Claims& claims) {
  std::printf(
      "\nSweep summaries vs every sample (robust), scenario A and B, %d seeds, %d samples/turn, "
      "%d turn(s)\n",
      a.seeds, a.samples_per_turn, a.turns);
  std::printf(
      "| scenario | loss | fit | max |dF| (nT, median) | max roll (deg, median) | max over seeds "
      "of max_ij |dM_ij|/std_ij | max_i |dc_i|/std_i | fit time (s, median) |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  for (const char scenario : {'A', 'B'}) {
    for (const magcal::RobustLoss loss : {magcal::RobustLoss::kHuber, magcal::RobustLoss::kNone}) {
      std::vector<double> f_sum, r_sum, f_all, r_all, t_sum, t_all;
      double dm = 0.0, dc = 0.0;
      for (int seed = 1; seed <= a.seeds; ++seed) {
        const auto s = Simulate(Options(scenario, a, static_cast<std::uint64_t>(seed)));
        const auto rows = magcal::RowsWithRole(s.table, magcal::SegmentRole::kFit);
        const auto lin = magcal::FitLinear(s.table, rows, s.reference_field.nse_nT);
        magcal::RobustOptions ro;
        ro.loss = loss;
        auto t0 = std::chrono::steady_clock::now();
        const auto sum = magcal::FitRobust(s.table, rows, s.reference_field, lin.model, ro);
        t_sum.push_back(Seconds(t0));
        ro.use_sweep_summaries = false;
        ro.compute_covariance = false;  // the summary fit's std is the yardstick
        t0 = std::chrono::steady_clock::now();
        const auto all = magcal::FitRobust(s.table, rows, s.reference_field, lin.model, ro);
        t_all.push_back(Seconds(t0));
        const auto es = Evaluate(s.table, sum.model, sum.field);
        const auto ea = Evaluate(s.table, all.model, all.field);
        f_sum.push_back(es.field_nT.max);
        r_sum.push_back(es.roll_deg.max);
        f_all.push_back(ea.field_nT.max);
        r_all.push_back(ea.roll_deg.max);
        if (sum.matrix_std && sum.offset_std) {
          dm =
              std::max(dm, ((sum.model.matrix - all.model.matrix).array() / sum.matrix_std->array())
                               .abs()
                               .maxCoeff());
          dc =
              std::max(dc, ((sum.model.offset - all.model.offset).array() / sum.offset_std->array())
                               .abs()
                               .maxCoeff());
        }
      }
      const char* name = loss == magcal::RobustLoss::kHuber ? "Huber 3" : "none";
      std::printf("| %c | %s | sweep summaries | %.2f | %.4f | - | - | %.4f |\n", scenario, name,
                  Median(f_sum), Median(r_sum), Median(t_sum));
      std::printf("| %c | %s | every sample | %.2f | %.4f | %.3g | %.3g | %.4f |\n", scenario, name,
                  Median(f_all), Median(r_all), dm, dc, Median(t_all));
      // Document (full size): within 0.1 nT, 0.0004° and 0.154 std; the CTest run differs most
      // in B with Huber: 1.07 nT (1.2 %), 0.0033°, 0.372 std. A summary that lost information
      // would move the fit by many std.
      claims.Add(std::string(1, scenario) + ", " + name +
                     ": sweep summaries cost no accuracy (max |dF| within 2 %, roll within "
                     "0.01 deg, M and c within 1 reported std of the every-sample fit)",
                 Near(Median(f_sum), Median(f_all), 0.02) &&
                     std::abs(Median(r_sum) - Median(r_all)) <= 0.01 && dm <= 1.0 && dc <= 1.0);
    }
  }
}

void Scope(const Args& a, Claims& claims) {
  std::printf(
      "\nScenario B roll floor: median over %d seeds of the held-out max roll error (deg), %d "
      "samples/turn, %d turn(s)\n",
      a.seeds, a.samples_per_turn, a.turns);
  std::printf("| angle errors in | true model and field | robust | robust - true |\n");
  std::printf("|---|---|---|---|\n");
  for (const AngleErrorScope scope :
       {AngleErrorScope::kBothRepetitions, AngleErrorScope::kCalibrationOnly}) {
    std::vector<double> truth, robust, diff;
    for (int seed = 1; seed <= a.seeds; ++seed) {
      SimulationOptions o = Options('B', a, static_cast<std::uint64_t>(seed));
      o.angle_error_scope = scope;
      const auto s = Simulate(o);
      const auto rows = magcal::RowsWithRole(s.table, magcal::SegmentRole::kFit);
      const auto lin = magcal::FitLinear(s.table, rows, s.reference_field.nse_nT);
      const auto rob = magcal::FitRobust(s.table, rows, s.reference_field, lin.model);
      truth.push_back(Evaluate(s.table, s.truth, s.true_field).roll_deg.max);
      robust.push_back(Evaluate(s.table, rob.model, rob.field).roll_deg.max);
      diff.push_back(robust.back() - truth.back());
    }
    std::printf("| %s | %.3f (%.3f..%.3f) | %.3f (%.3f..%.3f) | %+.3f |\n",
                scope == AngleErrorScope::kBothRepetitions ? "both repetitions"
                                                           : "calibration repetition only",
                Median(truth), *std::min_element(truth.begin(), truth.end()),
                *std::max_element(truth.begin(), truth.end()), Median(robust),
                *std::min_element(robust.begin(), robust.end()),
                *std::max_element(robust.begin(), robust.end()), Median(diff));
    // docs/spec/model.md §14.4 and the Acceptance tests: robust reaches the true model's roll floor
    // (within 0.02° there); the CTest run: -0.017° and +0.023°.
    claims.Add(std::string("B roll floor, angle errors in ") +
                   (scope == AngleErrorScope::kBothRepetitions ? "both repetitions"
                                                               : "the calibration repetition") +
                   ": robust within 0.05 deg of the true model",
               std::abs(Median(diff)) <= 0.05);
  }
}

/// Reported precision of one calibration: the largest M std relative to the
/// mean row gain, and the largest c std as a field (nT).
struct Precision {
  bool solved = false;
  double m_rel = 0.0, c_nT = 0.0;
  std::string why;
};

Precision PrecisionOf(const magcal::sim::Simulation& s, magcal::Method method) {
  magcal::CalibrationInput in;
  in.table = s.table;
  in.reference = s.reference_field;
  in.method = method;
  Precision p;
  try {
    const magcal::CalibrationOutcome o = magcal::Calibrate(in);
    if (!o.matrix_std || !o.offset_std) {
      p.why = "no std";
      return p;
    }
    const double gain = o.model.matrix.rowwise().norm().mean();
    p.m_rel = o.matrix_std->maxCoeff() / gain;
    p.c_nT = o.offset_std->maxCoeff() / gain;
    p.solved = true;
  } catch (const std::exception& e) {
    p.why = e.what();
  }
  return p;
}

void PrecisionTable(const Args& a, Claims& claims) {
  std::printf(
      "\n## Reported precision by site (scenario A sensor and noise, %d seeds, %d samples per "
      "turn, %d turn(s); medians; paper std by its bootstrap)\n\n",
      a.seeds, a.samples_per_turn, a.turns);
  std::printf(
      "| F (µT) | I (°) | paper M std (rel.) | robust M std (rel.) | M ratio | paper c std "
      "(nT) | robust c std (nT) | c ratio |\n|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  const double fields[] = {22000.0, 50000.0, 66000.0};
  const double inclinations[] = {0.0, 10.0, 30.0, 48.0, 65.0, 75.0, 80.0, -65.0};
  for (const double f : fields) {
    for (const double inc : inclinations) {
      std::vector<double> pm, pc, rm, rc;
      std::string failed;
      for (int seed = 1; seed <= a.seeds; ++seed) {
        SimulationOptions o = Options('A', a, static_cast<std::uint64_t>(seed));
        o.true_field = o.reference_field = ReferenceField::FromFid(f, inc, 0.0);
        o.evaluation_repetition = false;
        const auto s = Simulate(o);
        const Precision p = PrecisionOf(s, magcal::Method::kPaper);
        const Precision r = PrecisionOf(s, magcal::Method::kRobust);
        if (p.solved) {
          pm.push_back(p.m_rel);
          pc.push_back(p.c_nT);
        } else if (failed.empty()) {
          failed = p.why;
        }
        if (r.solved) {
          rm.push_back(r.m_rel);
          rc.push_back(r.c_nT);
        }
      }
      // Document: staged cannot solve a flat field; elsewhere robust reports 6-300x smaller M
      // std and 13-140x smaller c std. The CTest run: at least 4.6x and 10.5x.
      if (inc == 0.0) {
        claims.Add("precision, F " + std::to_string(static_cast<int>(f / 1000)) +
                       " uT, I 0: staged refuses, robust solves",
                   pm.empty() && !rm.empty());
      } else if (!pm.empty() && !rm.empty()) {
        claims.Add("precision, F " + std::to_string(static_cast<int>(f / 1000)) + " uT, I " +
                       std::to_string(static_cast<int>(inc)) +
                       ": robust's M std >= 3x and c std >= 5x smaller than staged's",
                   Median(pm) >= 3 * Median(rm) && Median(pc) >= 5 * Median(rc));
      }
      if (pm.empty() || rm.empty()) {
        std::printf("| %.0f | %.0f | fails: %s | %s | | | | |\n", f / 1000.0, inc,
                    failed.substr(0, 90).c_str(), rm.empty() ? "fails" : "");
        continue;
      }
      std::printf("| %.0f | %.0f | %.2e | %.2e | %.1f | %.1f | %.1f | %.1f |\n", f / 1000.0, inc,
                  Median(pm), Median(rm), Median(pm) / Median(rm), Median(pc), Median(rc),
                  Median(pc) / Median(rc));
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  CLI::App app{"The estimator comparison of docs/estimators.md", "magcal_estimator_comparison"};
  AddOptions(app, a);
  if (const int code = repro::Parse(app, argc, argv); code >= 0) return code;
  try {
    Claims claims;
    const auto t0 = std::chrono::steady_clock::now();
    if (a.section == "methods" || a.section == "all") {
      Methods(a, 'A', claims);
      Methods(a, 'B', claims);
    }
    if (a.section == "summaries" || a.section == "all") Summaries(a, claims);
    if (a.section == "scope" || a.section == "all") Scope(a, claims);
    if (a.section == "precision" || a.section == "all") PrecisionTable(a, claims);
    std::printf("\n(total %.1f s)\n", Seconds(t0));
    if (a.check) {
      int failed = 0;
      for (const auto& [claim, ok] : claims.list) {
        std::printf("check %s: %s\n", ok ? "ok" : "FAILED", claim.c_str());
        failed += ok ? 0 : 1;
      }
      return failed == 0 ? 0 : 1;
    }
  } catch (const std::exception& e) {
    std::cerr << "magcal_estimator_comparison: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
