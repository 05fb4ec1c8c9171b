// The figures of docs/estimators.md: every estimator on scenarios A and B
// (MODEL.md §11, §14), medians over seeds of the held-out max |ΔF| and max
// roll error (the 288 static samples of repetition 2); the accuracy cost of
// the sweep summaries (robust on every sample vs on the summaries); and the
// scenario-B roll floor under the two readings of where the turntable's
// angle errors apply (sim::AngleErrorScope).
//
//   magcal_estimator_comparison [--seeds N] [--samples-per-turn N] [--turns N]
//                               [--section methods|summaries|scope|precision|all]
//
// Defaults: 10 seeds, the full protocol (360 samples per turn, 5 turns).

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>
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
};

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

void Methods(const Args& a, char scenario) {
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
      c.f.push_back(e.field_nT.max_abs);
      c.roll.push_back(e.roll_deg.max_abs);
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
}

void Summaries(const Args& a) {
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
        f_sum.push_back(es.field_nT.max_abs);
        r_sum.push_back(es.roll_deg.max_abs);
        f_all.push_back(ea.field_nT.max_abs);
        r_all.push_back(ea.roll_deg.max_abs);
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
    }
  }
}

void Scope(const Args& a) {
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
      truth.push_back(Evaluate(s.table, s.truth, s.true_field).roll_deg.max_abs);
      robust.push_back(Evaluate(s.table, rob.model, rob.field).roll_deg.max_abs);
      diff.push_back(robust.back() - truth.back());
    }
    std::printf("| %s | %.3f (%.3f..%.3f) | %.3f (%.3f..%.3f) | %+.3f |\n",
                scope == AngleErrorScope::kBothRepetitions ? "both repetitions"
                                                           : "calibration repetition only",
                Median(truth), *std::min_element(truth.begin(), truth.end()),
                *std::max_element(truth.begin(), truth.end()), Median(robust),
                *std::min_element(robust.begin(), robust.end()),
                *std::max_element(robust.begin(), robust.end()), Median(diff));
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

void PrecisionTable(const Args& a) {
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
    const auto t0 = std::chrono::steady_clock::now();
    if (a.section == "methods" || a.section == "all") {
      Methods(a, 'A');
      Methods(a, 'B');
    }
    if (a.section == "summaries" || a.section == "all") Summaries(a);
    if (a.section == "scope" || a.section == "all") Scope(a);
    if (a.section == "precision" || a.section == "all") PrecisionTable(a);
    std::printf("\n(total %.1f s)\n", Seconds(t0));
  } catch (const std::exception& e) {
    std::cerr << "magcal_estimator_comparison: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
