// The JSON fast path (api/wire/src/request_json_fast.h) against nlohmann's parser: for
// every body, the same request (bit for bit) or the same errors, message for message.
// Tricky bodies one by one, then the fuzz corpus, then random mutations of a valid body.

#include <gtest/gtest.h>

#include <bit>
#include <charconv>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "fast_number.h"
#include "magcal/common/error.h"
#include "magcal/testing/build_paths.h"
#include "magcal/wire/calibration_request.h"
#include "magcal/wire/validation.h"
#include "request_internal.h"
#include "test_bodies.h"

namespace magcal::wire {
namespace {

using internal::JsonParser;

/// Everything a parse tells the caller, comparable.
struct Result {
  bool ok = false;
  std::string rendered;             ///< RenderCalibrationJson of the request
  std::vector<std::uint64_t> bits;  ///< every row value's bits (-0.0 and NaN included)
  bool attitudes_known = false;
  std::string what;                ///< the error's message
  std::vector<FieldError> errors;  ///< a ValidationError's list
  std::size_t omitted = 0;
  bool malformed = false;
  friend bool operator==(const Result&, const Result&) = default;
};

Result Parse(std::string_view body, JsonParser parser, bool* fell_back = nullptr) {
  Result r;
  try {
    const CalibrationRequest request = internal::ParseCalibrationJson(body, parser, fell_back);
    r.ok = true;
    r.rendered = RenderCalibrationJson(request);
    r.attitudes_known = request.table.attitudes_known;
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
    r.malformed = e.malformed();
  } catch (const magcal::Error& e) {
    r.what = e.what();
  }
  return r;
}

/// The fast path agrees with nlohmann's; returns whether it fell back.
bool ExpectSame(const std::string& body) {
  bool fell_back = false;
  const Result fast = Parse(body, JsonParser::kAuto, &fell_back);
  const Result slow = Parse(body, JsonParser::kNlohmann);
  EXPECT_TRUE(fast == slow) << "body: " << body.substr(0, 300) << "\nfast: " << fast.what
                            << "\nnlohmann: " << slow.what;
  return fell_back;
}

/// ValidJson() with `rows` as samples.rows.
std::string WithRows(const std::string& rows) {
  std::string body = testing::ValidJson();
  const std::size_t start = body.find("\"rows\": [") + 9;
  return body.substr(0, start) + rows + "]}}";
}

std::string Replace(std::string body, const std::string& from, const std::string& to) {
  const std::size_t at = body.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return body.replace(at, from.size(), to);
}

std::string TwelveRows(const std::string& segment_cell) {
  std::string rows;
  for (int i = 0; i < 12; ++i) {
    rows += std::string(i > 0 ? "," : "") + "[" + (i == 3 ? segment_cell : "0") +
            ",0,10.5,1.25,2.5313,2.2241,2.695]";
  }
  return rows;
}

TEST(JsonFastPath, ParsesValidBodiesItself) {
  const std::string valid = testing::ValidJson();
  EXPECT_FALSE(ExpectSame(valid));
  EXPECT_TRUE(Parse(valid, JsonParser::kAuto).ok);
  // Escapes and UTF-8 in strings and member names are the fast path's own.
  EXPECT_FALSE(ExpectSame(Replace(valid, "\"station_id\"", "\"\\u0073tation_\\u0069d\"")));
  EXPECT_FALSE(ExpectSame(Replace(valid, "line2-table1", "l\\u00e9gne \\ud83d\\ude00 \\/")));
  EXPECT_FALSE(
      ExpectSame(Replace(valid, "line2-table1", "ligne \xC3\xA9 \xE2\x82\xAC \xF0\x9F\x98\x80")));
  EXPECT_FALSE(ExpectSame(Replace(valid, "line2-table1", "tab\\there \\\"quoted\\\" \\\\")));
  EXPECT_FALSE(ExpectSame("\xEF\xBB\xBF" + valid));  // nlohmann skips a byte order mark
  EXPECT_FALSE(ExpectSame(" \r\n\t" + valid + " \r\n\t"));
  // Numbers of every shape.
  EXPECT_FALSE(ExpectSame(WithRows(
      "[0,-0,0.0,-0.0,2.5313e0,2.2241E+0,2695e-3],[0,1e22,1e-22,9007199254740993,"
      "3.141592653589793238462643383279,0.000000000000000000000000000001,1.7976931348623157e308],"
      "[0,4.9e-324,2.2250738585072014e-308,123456789012345678,-9223372036854775808,"
      "18446744073709551615,1E5],[0,0,0,0,1,1,1],[0,0,0,0,1,1,1],[0,0,0,0,1,1,1],"
      "[0,0,0,0,1,1,1],[0,0,0,0,1,1,1],[1,0,0,0,1,1,1],[1,0,0,0,1,1,1],[1,0,0,0,1,1,1],"
      "[1,0,0,0,1,1,1]")));
  // Rows before columns: buffered, then replayed.
  const std::string rows_first =
      Replace(valid,
              "\"columns\": [\"segment\", \"yaw_deg\", \"pitch_deg\", \"roll_deg\", \"vx\", "
              "\"vy\", \"vz\"],",
              "");
  EXPECT_FALSE(ExpectSame(Replace(rows_first, "]]}}",
                                  "]], \"columns\": [\"segment\", "
                                  "\"yaw_deg\", \"pitch_deg\", \"roll_deg\", "
                                  "\"vx\", \"vy\", \"vz\"]}}")));
}

TEST(JsonFastPath, ReportsWhatTheHandlerFindsWithoutFallingBack) {
  const std::string valid = testing::ValidJson();
  // Duplicate members, unknown members, wrong types: the handler's and the checks' errors.
  EXPECT_FALSE(ExpectSame(
      Replace(valid, "\"method\": \"auto\"", "\"method\": \"auto\", \"method\": \"paper\"")));
  EXPECT_FALSE(ExpectSame(Replace(valid, "\"method\": \"auto\"", "\"a\\\"b\": 1")));
  EXPECT_FALSE(ExpectSame(Replace(valid, "\"method\": \"auto\"", "\"method\": [null, true]")));
  // Segment ids: 1.0 and 1e0 are fractions to nlohmann, -0 an integer.
  for (const char* id :
       {"1.0", "1e0", "-0", "-0.0", "-1", "2147483647", "2147483648", "18446744073709551615",
        "-9223372036854775808", "null", "\"1\"", "[1]", "{}", "{\"a\": [1]}"}) {
    EXPECT_FALSE(ExpectSame(WithRows(TwelveRows(id)))) << id;
    EXPECT_FALSE(ExpectSame(Replace(valid, "{\"id\": 1,", std::string("{\"id\": ") + id + ",")))
        << id;
  }
  // A second "samples" after rows that were buffered (no columns yet): nlohmann's path
  // stores nothing of the second one's rows (found by fuzz_json_fast_path).
  EXPECT_FALSE(ExpectSame(Replace(
      valid, "\"samples\": {", "\"samples\": {\"rows\": [[5,0,0,0,1,2,3],[0]]}, \"samples\": {")));
  // Rows of the wrong shape.
  EXPECT_FALSE(ExpectSame(WithRows("[0,1,2],5,\"x\",{\"a\":1},[[1]],[],null,true,false")));
  // Nesting to the cap and beyond, inside and outside samples.rows.
  for (std::size_t depth : {30u, 31u, 32u, 33u, 40u}) {
    const std::string deep = std::string(depth, '[') + std::string(depth, ']');
    EXPECT_FALSE(ExpectSame(WithRows(deep))) << depth;
    EXPECT_FALSE(ExpectSame(Replace(valid, "\"auto\"", deep))) << depth;
  }
  // The caps: rows per body byte, values outside rows, string bytes.
  std::string many_rows;
  for (int i = 0; i < 2000; ++i) many_rows += i > 0 ? ",[]" : "[]";
  EXPECT_FALSE(ExpectSame(WithRows(many_rows)));
  std::string many_values = "[0";
  for (int i = 0; i < 2000; ++i) many_values += ",0";
  EXPECT_FALSE(ExpectSame(Replace(valid, "\"auto\"", many_values + "]")));
  EXPECT_FALSE(ExpectSame(Replace(valid, "line2-table1", std::string(5000, 'x'))));
  EXPECT_FALSE(ExpectSame(Replace(valid, "\"method\"", "\"" + std::string(5000, 'k') + "\"")));
}

TEST(JsonFastPath, FallsBackToNlohmannForEverySyntaxError) {
  const std::string valid = testing::ValidJson();
  // Each of these is nlohmann's to word (or, for the last ones, to accept).
  const std::vector<std::string> bodies = {
      "",
      " ",
      "{",
      "}",
      "[",
      "nul",
      "tru",
      "truex",
      "01",
      "-",
      "1.",
      ".5",
      "+1",
      "1e",
      "1e+",
      "-01",
      "\"\\x\"",
      "\"\\u12\"",
      "\"\\ud800\"",
      "\"\\udc00\"",
      "\"\\ud800\\u0041\"",
      "\"a\x01\"",
      "\"\xC0\x80\"",
      "\"\xED\xA0\x80\"",
      "\"\xF4\x90\x80\x80\"",
      "\"\xE2\x82\"",
      "\xEF\xBB",
      "\xEF\xBB\xBF\xEF\xBB\xBF{}",
      "{\"a\" 1}",
      "{\"a\":1,}",
      "{,}",
      "[1,]",
      "[1 2]",
      "{\"a\":1}}",
      "{\"a\":1} x",
      "{\"a\":1},",
      "{1:2}",
      valid + "x",
      valid + "]",
      valid.substr(0, valid.size() - 1),
      valid.substr(0, 200),
      WithRows("[0,1e400,0,0,1,1,1]"),
      WithRows("[0,-1e400,0,0,1,1,1]"),
      Replace(valid, "30.67", "1e99999999999"),
      WithRows("[0,1e-400,0,0,1,1,1]"),
      WithRows(TwelveRows("18446744073709551616")),
      WithRows(TwelveRows("-9223372036854775809")),
      WithRows(TwelveRows("123456789012345678901234567890")),
      Replace(valid, "{\"id\": 1,", "{\"id\": 18446744073709551616,"),
      Replace(valid, "line2-table1",
              "a\xFF"
              "b"),
      Replace(valid, "line2-table1", "a\tb"),
      Replace(valid, "[1, 0.0", "[1, 0.0 0"),
      Replace(valid, "[1, 0.0", "[1, 0.0,,")};
  for (const std::string& body : bodies) EXPECT_TRUE(ExpectSame(body)) << body.substr(0, 80);
}

TEST(JsonFastPath, AgreesWithNlohmannOnTheFuzzCorpus) {
  std::size_t files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(
           std::filesystem::path(magcal::testing::build_paths::kSourceDir) /
           "tests/fuzz/corpus/json")) {
    std::ifstream in(entry.path(), std::ios::binary);
    std::ostringstream text;
    text << in.rdbuf();
    ExpectSame(text.str());
    ++files;
  }
  EXPECT_GT(files, 100u);
}

TEST(JsonFastPath, AgreesWithNlohmannOnMutatedBodies) {
  const std::string valid = testing::ValidJson();
  const std::string alphabet = "[]{},:\"\\-+.0123456789eEtfnul \x01\x7F\xC3\xA9\xFF";
  std::mt19937 rng(20240611);
  for (int i = 0; i < 3000; ++i) {
    std::string body = valid;
    const int edits = 1 + static_cast<int>(rng() % 3);
    for (int e = 0; e < edits; ++e) {
      const std::size_t at = rng() % body.size();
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

TEST(FastNumber, ReadsEveryDecimalAsFromCharsDoes) {
  // Digit runs of every length around the 8-byte steps and the 19-digit and 2^53 limits,
  // with and without a point and an exponent, at the end of the text and before a comma.
  std::mt19937_64 rng(7);
  for (int i = 0; i < 200000; ++i) {
    std::string text = rng() % 4 == 0 ? "-" : "";
    const int digits = 1 + static_cast<int>(rng() % 24);
    const int point = static_cast<int>(rng() % static_cast<std::uint64_t>(digits + 1));
    for (int d = 0; d < digits; ++d) {
      if (d == point && d > 0) text += '.';
      text += static_cast<char>('0' + rng() % (rng() % 3 == 0 ? 2 : 10));
    }
    if (rng() % 3 == 0) text += "e" + std::to_string(static_cast<int>(rng() % 60) - 30);
    for (const std::string& cell : {text, text + ","}) {
      const std::string_view number(cell.data(), text.size());
      double fast = 0.0;
      double reference = 0.0;
      const auto [end, ec] =
          std::from_chars(number.data(), number.data() + number.size(), reference);
      ASSERT_TRUE(ec == std::errc() && end == number.data() + number.size()) << text;
      if (internal::ParseExactDouble(number, fast)) {
        EXPECT_EQ(std::bit_cast<std::uint64_t>(fast), std::bit_cast<std::uint64_t>(reference))
            << text;
      }
      bool out_of_range = false;
      ASSERT_TRUE(internal::ParseDouble(number, fast, out_of_range)) << text;
      EXPECT_EQ(std::bit_cast<std::uint64_t>(fast), std::bit_cast<std::uint64_t>(reference))
          << text;
    }
  }
}

}  // namespace
}  // namespace magcal::wire
