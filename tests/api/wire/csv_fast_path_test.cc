// The CSV row fast path (FastRow in api/wire/src/request_csv_table.cc) against the
// cell-by-cell path: a blank after every comma and before every line changes no value
// (cells are trimmed) but keeps every row off the fast path, so the two parses of a body
// and of its padded twin must agree on everything, error messages included.

#include <gtest/gtest.h>

#include <bit>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "magcal/common/error.h"
#include "magcal/wire/calibration_request.h"
#include "magcal/wire/validation.h"
#include "test_bodies.h"

namespace magcal::wire {
namespace {

struct Result {
  bool ok = false;
  std::string rendered;
  std::vector<std::uint64_t> bits;
  std::string what;
  std::vector<FieldError> errors;
  std::size_t omitted = 0;
  friend bool operator==(const Result&, const Result&) = default;
};

Result Parse(const std::string& body) {
  const QueryParams query = {{"latitude_deg", "30.67"},
                             {"longitude_deg", "104.06"},
                             {"date", "2020-01-01"},
                             {"segments", "0:roll_sweep,1:static:validate"}};
  Result r;
  try {
    const CalibrationRequest request =
        ParseCalibrationCsv(body, body.find("kind") != std::string::npos
                                      ? QueryParams(query.begin(), std::prev(query.end()))
                                      : query);
    r.ok = true;
    r.rendered = RenderCalibrationJson(request);
    for (const Sample& s : request.table.rows) {
      r.bits.push_back(static_cast<std::uint64_t>(s.segment));
      for (double v : {s.yaw_deg, s.pitch_deg, s.roll_deg, s.v.x(), s.v.y(), s.v.z()}) {
        r.bits.push_back(std::bit_cast<std::uint64_t>(v));
      }
    }
  } catch (const ValidationError& e) {
    r.what = e.what();
    r.errors = e.errors();
    r.omitted = e.omitted();
  } catch (const magcal::Error& e) {
    r.what = e.what();
  }
  return r;
}

/// A blank after every comma and at the start of every line but the first.
std::string Padded(const std::string& body) {
  std::string out;
  for (char c : body) {
    out += c;
    if (c == ',' || c == '\n') out += ' ';
  }
  return out;
}

void ExpectSame(const std::string& body) {
  const Result fast = Parse(body);
  const Result slow = Parse(Padded(body));
  EXPECT_TRUE(fast == slow) << "body: " << body.substr(0, 400) << "\nfast: " << fast.what
                            << "\ncell by cell: " << slow.what;
}

std::string WithKinds(const std::string& rows) {
  return "segment,kind,role,yaw_deg,pitch_deg,roll_deg,vx,vy,vz\n" + rows;
}

std::string Rows(const std::string& row, int count, const std::string& last = "") {
  std::string out;
  for (int i = 0; i < count; ++i) out += row + "\n";
  return out + last;
}

TEST(CsvFastPath, AgreesWithTheCellByCellPath) {
  const std::string valid = testing::ValidCsv();
  ExpectSame(valid);
  const std::string good = "0,roll_sweep,fit,0,0,48.195591844511746,3.858087,1.550059,3.603022";
  for (const std::string& last :
       {std::string(""),
        std::string("1,static,validate,1,2,3,4,5,6\n"),
        std::string("1,static,,1,2,3,4,5,6\n"),
        std::string("0,static,fit,1,2,3,4,5,6\n"),
        std::string("0,roll_sweep,validate,1,2,3,4,5,6\n"),
        std::string("0,spin,fit,1,2,3,4,5,6\n"),
        std::string("0,roll_sweep,judge,1,2,3,4,5,6\n"),
        std::string("-1,static,fit,1,2,3,4,5,6\n"),
        std::string("2147483648,static,fit,1,2,3,4,5,6\n"),
        std::string("1.0,static,fit,1,2,3,4,5,6\n"),
        std::string("+1,static,fit,1,2,3,4,5,6\n"),
        std::string("\"1\",\"static\",\"fit\",\"1\",2,3,4,5,6\n"),
        std::string("1,static,fit,1,2,3,4,5\n"),
        std::string("1,static,fit,1,2,3,4,5,6,7\n"),
        std::string("1,static,fit,1,2,3,4,5,\n"),
        std::string("1,static,fit,,2,3,4,5,6\n"),
        std::string("1,static,fit,1.,.5,+3,1e400,1e-400,nan\n"),
        std::string("1,static,fit,inf,-inf,0x10,1e,--1,1.5.5\n"),
        std::string("1,static,fit,1,2,3,4,5,6\r\n\r\n\n"),
        std::string("1,static,fit,1,2,3,4,5,6\r\r\n"),
        std::string("1,static,fit,1,2,3,4,5,6 x\n"),
        std::string("1,static,fit,-0,-0.0,1e22,1e23,123456789012345678901234567890,"
                    "0.30000000000000004\n"),
        std::string("1,static,fit,1,2,3,4,5,6") + std::string(40, ',') + "\n"}) {
    ExpectSame(WithKinds(Rows(good, 12, last)));
    ExpectSame(WithKinds(last + Rows(good, 12)));
  }
  ExpectSame("\xEF\xBB\xBF" + WithKinds(Rows(good, 12)));
  ExpectSame("segment,yaw_deg,pitch_deg,roll_deg,vx,vy,vz\n" + Rows("0,1,2,3,4,5,6", 8) +
             Rows("1,1,2,3,4,5,6", 4));
  ExpectSame("vz,vy,vx,segment\n" + Rows("1,2,3,0", 8) + Rows("1,2,3,1", 4));
}

TEST(CsvFastPath, AgreesWithTheCellByCellPathOnMutatedBodies) {
  const std::string valid =
      WithKinds(Rows("0,roll_sweep,fit,0,0,48.195591844511746,3.858087,1.550059,3.603022", 8) +
                Rows("1,static,validate,90,45,10.5,-2.5,1e-3,4", 4));
  const std::string alphabet = ",\n\r\"-+.0123456789eE \tx";
  std::mt19937 rng(16);
  for (int i = 0; i < 3000; ++i) {
    std::string body = valid;
    const int edits = 1 + static_cast<int>(rng() % 3);
    for (int e = 0; e < edits; ++e) {
      const std::size_t at = 60 + rng() % (body.size() - 60);  // the header stays
      const char c = alphabet[rng() % alphabet.size()];
      switch (rng() % 3) {
        case 0:
          body[at] = c;
          break;
        case 1:
          body.insert(body.begin() + static_cast<std::ptrdiff_t>(at), c);
          break;
        default:
          body.erase(at, 1);
          break;
      }
    }
    ExpectSame(body);
  }
}

}  // namespace
}  // namespace magcal::wire
