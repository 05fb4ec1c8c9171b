// Every error path of the `magcal` tool that needs no server: one clear line
// on stderr ("magcal: error: ...") and the documented exit code.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "magcal/testing/http.h"
#include "magcal/testing/magcal_cli.h"
#include "magcal/testing/temp_dir.h"
#include "magcal/wire/resources.h"

namespace magcal::testing {
namespace {

TEST(MagcalCli, HelpOnEveryCommandListsTheExitCodes) {
  for (const std::string command : {"", "field", "simulate", "submit", "params", "apply", "sync"}) {
    std::vector<std::string> args;
    if (!command.empty()) args.push_back(command);
    args.push_back("--help");
    const RunResult r = Magcal(args);
    EXPECT_EQ(r.exit_code, 0) << command;
    EXPECT_NE(r.out.find("Exit codes:"), std::string::npos) << command;
    EXPECT_NE(r.out.find("3  calibration rejected"), std::string::npos) << command;
    EXPECT_NE(r.out.find("4  server unreachable"), std::string::npos) << command;
  }
}

TEST(MagcalCli, UnknownCommandAndMissingArgumentsAreBadInput) {
  RunResult r = Magcal({"frobnicate"});
  EXPECT_EQ(r.exit_code, 2);
  ExpectOneErrorLine(r, "frobnicate");
  r = Magcal({});
  EXPECT_EQ(r.exit_code, 2);
  ExpectOneErrorLine(r, "subcommand");
  r = Magcal({"submit", "SN-1"});
  EXPECT_EQ(r.exit_code, 2);
  ExpectOneErrorLine(r, "FILE");
  r = Magcal({"params", "SN-1", "--format", "xml"});
  EXPECT_EQ(r.exit_code, 2);
  ExpectOneErrorLine(r, "xml");
}

TEST(MagcalCli, SubmitOfAMissingFileIsBadInput) {
  const RunResult r = Magcal({"submit", "SN-1", "/nonexistent/run.json"});
  EXPECT_EQ(r.exit_code, 2);
  ExpectOneErrorLine(r, "/nonexistent/run.json");
}

TEST(MagcalCli, SubmitOfAnInvalidBodyNamesThePlaceBeforeAnythingIsSent) {
  const TempDir dir;
  // Row 1 has a text where vx belongs; the server is never asked (none runs).
  WriteFile(dir / "bad.json", R"({"site": {"latitude_deg": 30.67, "longitude_deg": 104.06,
    "date": "2020-01-01"}, "segments": [{"id": 0, "kind": "static"}],
    "samples": {"columns": ["segment","yaw_deg","pitch_deg","roll_deg","vx","vy","vz"],
    "rows": [[0,0,0,0,1,2,3],[0,0,0,0,"x",2,3]]}})");
  const RunResult r = Magcal({"submit", "SN-1", dir / "bad.json", "--server",
                              "http://127.0.0.1:" + std::to_string(FreeLoopbackPort())});
  EXPECT_EQ(r.exit_code, 2);
  ExpectOneErrorLine(r, "/samples/rows/1/4");
}

TEST(MagcalCli, CsvSubmitWithoutTheSiteIsBadInput) {
  const TempDir dir;
  WriteFile(dir / "run.csv", "segment,kind,vx,vy,vz\n0,static,1,2,3\n");
  const RunResult r = Magcal({"submit", "SN-1", dir / "run.csv"});
  EXPECT_EQ(r.exit_code, 2);
  ExpectOneErrorLine(r, "--latitude");
}

TEST(MagcalCli, AnInvalidSerialIsBadInput) {
  const RunResult r = Magcal({"params", "bad serial!"});
  EXPECT_EQ(r.exit_code, 2);
  ExpectOneErrorLine(r, "A-Z a-z 0-9 . _ -");
}

TEST(MagcalCli, AServerThatIsNotListeningIsUnreachable) {
  const TempDir dir;
  const std::string url = "http://127.0.0.1:" + std::to_string(FreeLoopbackPort());
  RunResult r = Magcal({"field", "--latitude", "30.67", "--longitude", "104.06", "--date",
                        "2020-01-01", "--attempts", "1"},
                       {{"MAGCAL_SERVER", url}});
  EXPECT_EQ(r.exit_code, 4);
  ExpectOneErrorLine(r, "unreachable");
  // No cached copy to fall back on: still unreachable, and it says where it looked.
  r = Magcal({"params", "SN-1", "--server", url, "--attempts", "2", "--cache-dir", dir / "cache"});
  EXPECT_EQ(r.exit_code, 4);
  ExpectOneErrorLine(r, "no cached parameter set of SN-1");
}

TEST(MagcalCli, AMalformedServerUrlIsBadInput) {
  const RunResult r = Magcal({"params", "SN-1", "--server", "ftp://example"});
  EXPECT_EQ(r.exit_code, 2);
  ExpectOneErrorLine(r, "http://host:port");
}

TEST(MagcalCli, ApplyRefusesAParameterFileWhoseDigestDoesNotMatch) {
  const TempDir dir;
  // A digest that belongs to other numbers: the file was edited.
  WriteFile(dir / "p.json", R"({"serial":"SN-1","version":1,"calibration_id":"c1",
    "created_at":"2026-12-13T08:00:00Z","unit":"V",
    "matrix":[[4e-5,0,0],[0,4e-5,0],[0,0,4e-5]],"offset":[2.5,2.5,2.5],
    "compensation_matrix":[[25000,0,0],[0,25000,0],[0,0,25000]],
    "digest":"sha256:0000000000000000000000000000000000000000000000000000000000000000"})");
  WriteFile(dir / "in.csv", "vx,vy,vz\n2.5,2.5,2.5\n");
  const RunResult r = Magcal({"apply", "--params", dir / "p.json"}, {}, dir / "in.csv");
  EXPECT_EQ(r.exit_code, 2);
  ExpectOneErrorLine(r, "fails its digest");
}

TEST(MagcalCli, ApplyNeedsTheVoltageColumnsAndTheSiteForRoll) {
  const TempDir dir;
  const wire::ParameterSet set =
      wire::MakeParameterSet("SN-1", 1, "c1", "2026-12-13T08:00:00Z", "V",
                             Eigen::Matrix3d::Identity() * 4e-5, Eigen::Vector3d::Constant(2.5));
  WriteFile(dir / "p.json", wire::Dump(wire::ToJson(set)));
  RunResult r;
  WriteFile(dir / "novx.csv", "vy,vz\n2.5,2.5\n");
  r = Magcal({"apply", "--params", dir / "p.json"}, {}, dir / "novx.csv");
  EXPECT_EQ(r.exit_code, 2);
  ExpectOneErrorLine(r, "lacks vx");

  WriteFile(dir / "att.csv", "vx,vy,vz,yaw_deg,pitch_deg\n2.5,2.5,2.5,0,0\n");
  r = Magcal({"apply", "--params", dir / "p.json"}, {}, dir / "att.csv");
  EXPECT_EQ(r.exit_code, 2);
  ExpectOneErrorLine(r, "--field-ned");

  WriteFile(dir / "nan.csv", "vx,vy,vz\n2.5,nan,2.5\n");
  r = Magcal({"apply", "--params", dir / "p.json"}, {}, dir / "nan.csv");
  EXPECT_EQ(r.exit_code, 2);
  ExpectOneErrorLine(r, "line 2: vy");

  // And the good case: V = M B + c with M = 4e-5 I, c = 2.5: B = (V - 2.5) / 4e-5.
  WriteFile(dir / "ok.csv", "id,vx,vy,vz\n7,2.9,2.5,2.1\n");
  r = Magcal({"apply", "--params", dir / "p.json"}, {}, dir / "ok.csv");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string expected_prefix = "id,vx,vy,vz,bx_nT,by_nT,bz_nT\n7,2.9,2.5,2.1,";
  ASSERT_TRUE(r.out.starts_with(expected_prefix)) << r.out;
  double bx = 0, by = 0, bz = 0;
  ASSERT_EQ(std::sscanf(r.out.c_str() + expected_prefix.size(), "%lf,%lf,%lf", &bx, &by, &bz), 3);
  EXPECT_NEAR(bx, 10000.0, 1e-6);
  EXPECT_NEAR(by, 0.0, 1e-6);
  EXPECT_NEAR(bz, -10000.0, 1e-6);
}

TEST(MagcalCli, SyncRefusesASinceThatIsNotATime) {
  const TempDir dir;
  const RunResult r = Magcal({"sync", "--since", "yesterday", dir / "out"});
  EXPECT_EQ(r.exit_code, 2);
  ExpectOneErrorLine(r, "yesterday");
}

}  // namespace
}  // namespace magcal::testing
