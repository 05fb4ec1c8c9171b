// Reproduces the figures of docs/spec/model.md §14.3–§14.4 (and so the paper's Fig. 7
// regime) with the simulator and the staged method, and prints the tables of
// docs/paper-reproduction.md.
//
//   magcal_paper_repro [--seed N] [--samples-per-turn N] [--check]
//                      [--csv FILE [--scenario A|B] [--kind-role]]
//
// With --csv the program only writes the simulated sample table of the chosen
// scenario (docs/spec/api.md columns) to FILE and the truth summary to stdout. --check
// exits 1 unless the held-out static figures keep the claims of
// docs/paper-reproduction.md (Check below; the CTest run).

#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>
#include <utility>

#include "magcal/calib/metrics.h"
#include "magcal/calib/staged.h"
#include "magcal/common/error.h"
#include "magcal/sim/sample_csv.h"
#include "magcal/sim/simulator.h"
#include "repro_cli.h"

namespace {

using magcal::SensorModel;
using magcal::StagedParameters;
using magcal::calib::Evaluate;
using magcal::calib::Evaluation;
using magcal::calib::EvaluationSelection;

struct Args {
  std::uint64_t seed = 1;
  int samples_per_turn = 360;
  std::string csv;
  std::string scenario = "A";
  bool kind_role = false;
  bool check = false;
};

/// The rows of one table that --check judges.
struct Rows {
  Evaluation nominal, sine, maxmin, truth;
};

void AddOptions(CLI::App& app, Args& a) {
  app.add_option("--seed", a.seed, "Seed of the simulated runs")->capture_default_str();
  repro::AddSamplesPerTurn(app, a.samples_per_turn, 3);
  auto* csv =
      app.add_option("--csv", a.csv,
                     "Only write the simulated sample table (docs/spec/api.md columns) to FILE and "
                     "the truth summary to stdout");
  app.add_option("--scenario", a.scenario, "The scenario --csv writes")
      ->check(CLI::IsMember({"A", "B"}))
      ->needs(csv)
      ->capture_default_str();
  app.add_flag("--kind-role", a.kind_role, "Add the kind and role columns to --csv")->needs(csv);
  repro::AddCheck(app, a.check, "the figures keep the claims of docs/paper-reproduction.md");
}

magcal::sim::SimulationOptions Options(char scenario, const Args& a) {
  auto o = scenario == 'A' ? magcal::sim::SimulationOptions::ScenarioA()
                           : magcal::sim::SimulationOptions::ScenarioB();
  o.seed = a.seed;
  o.samples_per_turn = a.samples_per_turn;
  return o;
}

void Row(const char* name, const Evaluation& e) {
  std::printf("| %-38s | %8.0f | %7.0f | %7.2f | %6.2f |\n", name, e.field_nT.max, e.field_nT.rms,
              e.roll_deg.max, e.roll_deg.rms);
}

Rows Table(const char* title, const magcal::sim::Simulation& s,
           const magcal::calib::StagedResult& sine, const magcal::calib::StagedResult& maxmin,
           const magcal::calib::GeneralisedSweepResult& gen, const EvaluationSelection& sel) {
  const auto& ref = s.reference_field;
  const auto& table = s.table;
  std::printf("\n%s\n\n", title);
  std::printf("| %-38s | max|dF| | rms dF  | max roll | rms roll |\n", "model");
  std::printf("|%s|---------:|--------:|--------:|-------:|\n", std::string(40, '-').c_str());
  Rows rows;
  rows.nominal =
      Evaluate(table, magcal::calib::NominalConversion(s.profile.NominalGain_V_per_nT()), ref, sel);
  rows.sine = Evaluate(table, sine.model, ref, sel);
  rows.maxmin = Evaluate(table, maxmin.model, ref, sel);
  rows.truth = Evaluate(table, s.truth, ref, sel);
  Row("before, nominal (V-2.5 V)/L_datasheet", rows.nominal);
  Row("before, per-axis (V-c)/L (staged c, L)",
      Evaluate(table, magcal::calib::PerAxisConversion(sine.model), ref, sel));
  Row("after, staged, sinusoid extremes", rows.sine);
  Row("after, staged, max/min extremes (paper)", rows.maxmin);
  Row("after, generalised sweeps (sinusoid)", Evaluate(table, gen.model, ref, sel));
  Row("after, true model (noise floor)", rows.truth);
  return rows;
}

double RelErr(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return (a - b).norm() / b.norm();
}

/// Prints one scenario; returns the rows of its held-out static table.
Rows Scenario(char scenario, const Args& a) {
  const auto s = magcal::sim::SimulateProtocol(magcal::sim::ErrorProfile{}, Options(scenario, a));
  std::printf("\n## Scenario %c%s (seed %llu, %d samples/turn, %zu samples)\n\n", scenario,
              scenario == 'A' ? ": IGRF 2020.0 field, 1 mV noise"
                              : ": paper-like (local field deviation, 0.1 deg angle errors, "
                                "1 % outliers of 50 mV)",
              static_cast<unsigned long long>(a.seed), a.samples_per_turn, s.table.rows.size());
  magcal::sim::WriteTruthSummary(std::cout, s);

  magcal::calib::StagedOptions paper;
  paper.extremes.method = magcal::calib::ExtremesMethod::kMaxMin;
  const auto sine = magcal::calib::SolveStaged(s.table, s.reference_field);
  const auto maxmin = magcal::calib::SolveStaged(s.table, s.reference_field, paper);
  const auto gen = magcal::calib::SolveGeneralisedSweeps(s.table, s.reference_field);

  const StagedParameters truth = StagedParameters::FromModel(s.truth);
  std::printf("\nParameter recovery (relative error of M; L_est/L_true - 1 per axis):\n\n");
  for (const auto& [name, model] :
       {std::pair{"staged, sinusoid", &sine.model}, std::pair{"staged, max/min", &maxmin.model},
        std::pair{"generalised sweeps", &gen.model}}) {
    const StagedParameters p = StagedParameters::FromModel(*model);
    const Eigen::Vector3d bias = p.gain.cwiseQuotient(truth.gain) - Eigen::Vector3d::Ones();
    std::printf("- %-20s  |dM|/|M| = %.2e   L bias x,y,z = %+.3f %%, %+.3f %%, %+.3f %%\n", name,
                RelErr(model->matrix, s.truth.matrix), 100 * bias(0), 100 * bias(1), 100 * bias(2));
  }
  const Eigen::Vector3d ce = sine.ellipsoid_centre_V - s.truth.offset;
  const Eigen::Vector3d ie = sine.intercept_offset_V - s.truth.offset;
  std::printf(
      "- ellipsoid centre error (mV): %+.4f %+.4f %+.4f; sweep-intercept error (mV): "
      "%+.4f %+.4f %+.4f\n",
      1e3 * ce(0), 1e3 * ce(1), 1e3 * ce(2), 1e3 * ie(0), 1e3 * ie(1), 1e3 * ie(2));
  std::printf("- D-fit intercept diagnostic q0 (mV): y %+.4f, z %+.4f\n",
              1e3 * sine.difference_intercept_V(0), 1e3 * sine.difference_intercept_V(1));

  const Rows statics = Table(
      "Held-out static points (repetition 2, steps 3-4, 288 samples) — the set of "
      "docs/spec/model.md §14:",
      s, sine, maxmin, gen, {magcal::SegmentRole::kValidate, magcal::SegmentKind::kStatic});
  Table("All held-out samples (repetition 2, every kind):", s, sine, maxmin, gen,
        {magcal::SegmentRole::kValidate, std::nullopt});
  return statics;
}

bool Within(double value, double lo, double hi) { return value >= lo && value <= hi; }

/// --check: the claims of docs/paper-reproduction.md on the held-out statics
/// (max |ΔF| nT, max roll error °). The CTest run (seed 1, 24 samples per turn)
/// measured A: nominal 5574 / 15.03, staged 93 / 0.13 = the true model's;
/// B: nominal 5844 / 13.30, staged 471 / 2.93, true model 397 / 2.64. Each
/// bound comes from the document and leaves that run a margin; a staged
/// method that lost its accuracy, or a simulator whose error chain changed,
/// breaks at least one.
int Check(const Rows& a, const Rows& b) {
  auto staged_near_truth = [&a](const Evaluation& e) {  // "reaches the noise floor" (A)
    return e.field_nT.max <= 1.1 * a.truth.field_nT.max &&
           e.roll_deg.max <= 1.1 * a.truth.roll_deg.max;
  };
  const std::pair<const char*, bool> claims[] = {
      // §14.3's check gives 5627 nT / 14.9° before; ours 5610 nT / 14.86° at full size.
      {"A, before (nominal): max |dF| 5000-6300 nT, max roll 13-17 deg",
       Within(a.nominal.field_nT.max, 5000, 6300) && Within(a.nominal.roll_deg.max, 13, 17)},
      {"A, after: both staged variants within 10 % of the true model (the noise floor)",
       staged_near_truth(a.sine) && staged_near_truth(a.maxmin)},
      // Full size: 5610 / 79 = 71x and 14.86 / 0.16 = 93x.
      {"A, staged improves max |dF| and max roll at least 30x over nominal",
       a.nominal.field_nT.max >= 30 * a.sine.field_nT.max &&
           a.nominal.roll_deg.max >= 30 * a.sine.roll_deg.max},
      // "our tests check the regime (300-1000 nT, 1.5-4.5°), not the digits".
      {"B, after (staged, both variants): max |dF| 300-1000 nT, max roll 1.5-4.5 deg",
       Within(b.sine.field_nT.max, 300, 1000) && Within(b.sine.roll_deg.max, 1.5, 4.5) &&
           Within(b.maxmin.field_nT.max, 300, 1000) && Within(b.maxmin.roll_deg.max, 1.5, 4.5)},
      // The paper: "4-5x better" in |dF|, roll ±6° before and ±2° after (3x).
      {"B, staged improves max |dF| at least 4x and max roll at least 3x over nominal",
       b.nominal.field_nT.max >= 4 * b.sine.field_nT.max &&
           b.nominal.roll_deg.max >= 3 * b.sine.roll_deg.max},
      // "even the true sensor model shows 395 nT (F_IGRF - F_loc = 319 nT plus noise) and 2.9°".
      {"B, the true model itself shows >= 300 nT and >= 2 deg (the reference field's fault)",
       b.truth.field_nT.max >= 300 && b.truth.roll_deg.max >= 2.0},
  };
  int failed = 0;
  for (const auto& [claim, ok] : claims) {
    std::printf("check %s: %s\n", ok ? "ok" : "FAILED", claim);
    failed += ok ? 0 : 1;
  }
  return failed == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  CLI::App app{
      "Reproduces the figures of docs/paper-reproduction.md (docs/spec/model.md §14.3, §14.4)",
      "magcal_paper_repro"};
  AddOptions(app, a);
  if (const int code = repro::Parse(app, argc, argv); code >= 0) return code;
  try {
    if (!a.csv.empty()) {
      const auto s =
          magcal::sim::SimulateProtocol(magcal::sim::ErrorProfile{}, Options(a.scenario[0], a));
      std::ofstream out(a.csv);
      if (!out) {
        std::cerr << "cannot write " << a.csv << "\n";
        return 1;
      }
      magcal::sim::WriteSampleCsv(out, s.table, {.kind_and_role_columns = a.kind_role});
      magcal::sim::WriteTruthSummary(std::cout, s);
      return out.good() ? 0 : 1;
    }
    std::printf("# magcal paper reproduction (docs/spec/model.md §14.3, §14.4)\n");
    const Rows rows_a = Scenario('A', a);
    const Rows rows_b = Scenario('B', a);
    if (a.check) return Check(rows_a, rows_b);
  } catch (const magcal::Error& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
