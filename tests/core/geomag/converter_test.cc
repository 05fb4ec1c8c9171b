// The build-time converter (core/src/geomag/coefficient_tables.cc): the files
// it generated for this build equal the reference conversions byte for byte,
// their metadata mirror the reference .wmm files, and malformed tables are
// refused with the line that is wrong.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <functional>
#include <map>
#include <string>
#include <vector>

#include "coefficient_tables.h"
#include "magcal/common/error.h"
#include "test_support.h"

namespace magcal::geomag {
namespace {

using magcal::testing::GeneratedModelDir;
using magcal::testing::ReadBytes;
using magcal::testing::SourceDataDir;
using ::testing::HasSubstr;

std::map<std::string, std::string> ReadMetadata(const std::filesystem::path& path) {
  std::map<std::string, std::string> kv;
  std::istringstream in(ReadBytes(path));
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line == "WMMF-2") continue;
    const std::size_t space = line.find(' ');
    const std::size_t value = line.find_first_not_of(' ', space);
    kv[line.substr(0, space)] = value == std::string::npos ? "" : line.substr(value);
  }
  return kv;
}

TEST(GeomagConverter, GeneratedCofFilesEqualTheReferenceConversionsByteForByte) {
  for (const char* name : {"igrf14", "igrf13", "wmm2025"}) {
    SCOPED_TRACE(name);
    const std::string generated = ReadBytes(GeneratedModelDir() / (std::string(name) + ".wmm.cof"));
    const std::string reference =
        ReadBytes(SourceDataDir() / "reference" / (std::string(name) + ".wmm.cof"));
    ASSERT_FALSE(reference.empty());
    ASSERT_EQ(generated.size(), reference.size());
    EXPECT_TRUE(generated == reference);
  }
}

TEST(GeomagConverter, GeneratedMetadataMirrorsTheReferenceConversions) {
  // The reference .wmm files (GeographicLib format), every line except the
  // comments and ConversionDate.
  const std::map<std::string, std::string> common = {
      {"DataVersion", "1"},   {"Radius", "6371200"},        {"MinHeight", "-1000"},
      {"DeltaEpoch", "5"},    {"Normalization", "schmidt"}, {"Type", "linear"},
      {"ByteOrder", "little"}};
  const std::string igrf_url =
      "https://www.ncei.noaa.gov/products/international-geomagnetic-reference-field";
  const std::map<std::string, std::map<std::string, std::string>> expected = {
      {"igrf14",
       {{"Name", "igrf14"},
        {"Description", "International Geomagnetic Reference Field 14th Generation"},
        {"URL", igrf_url},
        {"Publisher", "IAGA Division V Working Group V-MOD"},
        {"Source", "igrf14coeffs.txt (SV column 2025-30)"},
        {"NumModels", "26"},
        {"Epoch", "1900"},
        {"MinTime", "1900"},
        {"MaxTime", "2030"},
        {"MaxHeight", "600000"},
        {"ID", "IGRF14-A"}}},
      {"igrf13",
       {{"Name", "igrf13"},
        {"Description", "International Geomagnetic Reference Field 13th Generation"},
        {"URL", igrf_url},
        {"Publisher", "IAGA Division V Working Group V-MOD"},
        {"Source", "igrf13coeffs.txt (SV column 2020-25)"},
        {"NumModels", "25"},
        {"Epoch", "1900"},
        {"MinTime", "1900"},
        {"MaxTime", "2025"},
        {"MaxHeight", "600000"},
        {"ID", "IGRF13-A"}}},
      {"wmm2025",
       {{"Name", "wmm2025"},
        {"Description", "World Magnetic Model 2025"},
        {"URL", "https://www.ncei.noaa.gov/products/world-magnetic-model"},
        {"Publisher", "NOAA NCEI and British Geological Survey"},
        {"ReleaseDate", "2024-11-13"},
        {"Source", "WMM2025.COF"},
        {"NumModels", "1"},
        {"Epoch", "2025"},
        {"MinTime", "2025"},
        {"MaxTime", "2030"},
        {"MaxHeight", "850000"},
        {"ID", "WMM2025A"}}}};
  for (const auto& [name, fields] : expected) {
    SCOPED_TRACE(name);
    std::map<std::string, std::string> got = ReadMetadata(GeneratedModelDir() / (name + ".wmm"));
    EXPECT_EQ(got.count("ConversionDate"), 1U);
    got.erase("ConversionDate");
    std::map<std::string, std::string> want = fields;
    want.insert(common.begin(), common.end());
    EXPECT_EQ(got, want);
  }
}

TEST(GeomagConverter, IgrfEpochsKeepTheirPublishedDegrees) {
  const ConvertedModel m =
      ParseIgrfTable(ReadBytes(SourceDataDir() / "igrf14coeffs.txt"), "igrf14coeffs.txt");
  ASSERT_EQ(m.sets.size(), 27U);  // 26 epochs + SV
  for (std::size_t k = 0; k < 20; ++k) EXPECT_EQ(m.sets[k].degree, 10) << "epoch " << 1900 + 5 * k;
  for (std::size_t k = 20; k < 26; ++k) EXPECT_EQ(m.sets[k].degree, 13) << "epoch " << 1900 + 5 * k;
  EXPECT_EQ(m.sets[26].degree, 8);
  // g(1,0) of 2025 and its SV, as printed.
  EXPECT_EQ(m.sets[25].g[m.sets[25].Index(1, 0)], -29350.0);
  EXPECT_EQ(m.sets[26].g[m.sets[26].Index(1, 0)], 12.6);
}

TEST(GeomagConverter, WmmCofGivesOneEpochAndItsSecularVariation) {
  const ConvertedModel m = ParseWmmCof(ReadBytes(SourceDataDir() / "WMM2025.COF"), "WMM2025.COF");
  ASSERT_EQ(m.sets.size(), 2U);
  EXPECT_EQ(m.sets[0].degree, 12);
  EXPECT_EQ(m.sets[1].degree, 12);
  EXPECT_EQ(m.sets[0].h[m.sets[0].Index(1, 1)], 4545.4);
  EXPECT_EQ(m.sets[1].g[m.sets[1].Index(1, 0)], 12.0);
  EXPECT_EQ(EncodeCof(m).size(), 2728U);
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kInvalidArgument);
    return e.what();
  }
  ADD_FAILURE() << "no magcal::Error thrown";
  return {};
}

const char* kTinyIgrf =
    "# 99th Generation International Geomagnetic Reference Field\n"
    "c/s deg ord IGRF IGRF SV\n"
    "g/h n m 2000.0 2005.0 2005-10\n"
    "g 1 0 -29000 -29010 1.5\n"
    "g 1 1 -1700 -1690 2.5\n"
    "h 1 1 5000 4990 -3.5\n";

TEST(GeomagConverter, ParsesAMinimalIgrfTable) {
  const ConvertedModel m = ParseIgrfTable(kTinyIgrf, "tiny.txt");
  EXPECT_EQ(m.metadata.id, "IGRF99-A");
  EXPECT_EQ(m.metadata.max_time, 2010.0);
  ASSERT_EQ(m.sets.size(), 3U);
  EXPECT_EQ(m.sets[2].h[m.sets[2].Index(1, 1)], -3.5);
}

TEST(GeomagConverter, RefusesMalformedIgrfTablesNamingTheLine) {
  const std::string good = kTinyIgrf;
  auto replaced = [&good](const std::string& from, const std::string& to) {
    std::string s = good;
    s.replace(s.find(from), from.size(), to);
    return s;
  };
  EXPECT_THAT(ErrorOf([&] { (void)ParseIgrfTable(replaced("1.5\n", "\n"), "t.txt"); }),
              HasSubstr("t.txt line 4: expected 6 columns, found 5"));
  EXPECT_THAT(ErrorOf([&] { (void)ParseIgrfTable(replaced("-1690", "-16x0"), "t.txt"); }),
              HasSubstr("line 5: coefficient \"-16x0\" is not a number"));
  EXPECT_THAT(ErrorOf([&] { (void)ParseIgrfTable(replaced("g 1 1", "g 1 0"), "t.txt"); }),
              HasSubstr("line 5: duplicate coefficient g(1,0)"));
  EXPECT_THAT(ErrorOf([&] { (void)ParseIgrfTable(replaced("h 1 1 5000 4990 -3.5\n", ""), "t"); }),
              HasSubstr("missing coefficient h(1,1)"));
  const std::string uneven =
      "# 99th Generation International Geomagnetic Reference Field\n"
      "g/h n m 2000.0 2005.0 2015.0 2015-20\n"
      "g 1 0 -29000 -29010 -29020 1.5\n"
      "g 1 1 -1700 -1690 -1680 2.5\n"
      "h 1 1 5000 4990 4980 -3.5\n";
  EXPECT_THAT(ErrorOf([&] { (void)ParseIgrfTable(uneven, "t"); }),
              HasSubstr("epochs are not evenly spaced"));
  EXPECT_THAT(ErrorOf([&] { (void)ParseIgrfTable(replaced("h 1 1", "h 1 0"), "t"); }),
              HasSubstr("invalid degree/order"));
}

TEST(GeomagConverter, RefusesMalformedWmmFilesNamingTheLine) {
  const std::string good =
      "    2025.0            WMM-2025     11/13/2024\n"
      "  1  0  -29351.8       0.0       12.0        0.0\n"
      "  1  1   -1410.8    4545.4        9.7      -21.5\n"
      "999999999999999999999999999999999999999999999999\n";
  EXPECT_NO_THROW((void)ParseWmmCof(good, "w.COF"));
  EXPECT_THAT(ErrorOf([&] { (void)ParseWmmCof(good.substr(0, good.find("9999")), "w"); }),
              HasSubstr("closing line of 9s is missing"));
  std::string bad = good;
  bad.replace(bad.find("4545.4"), 6, "4545,4");
  EXPECT_THAT(ErrorOf([&] { (void)ParseWmmCof(bad, "w.COF"); }),
              HasSubstr("w.COF line 3: coefficient \"4545,4\" is not a number"));
  EXPECT_THAT(ErrorOf([&] { (void)ParseWmmCof("2025.0 2025 11/13/2024\n", "w.COF"); }),
              HasSubstr("line 1: expected the header"));
}

}  // namespace
}  // namespace magcal::geomag
