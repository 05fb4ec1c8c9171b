// magcal-geomag-convert: writes GeographicLib MagneticModel files (NAME.wmm,
// NAME.wmm.cof) from a published IGRF table or WMM .COF file. Run by the
// build (core/src/geomag/CMakeLists.txt); usable by hand too:
//
//   magcal-geomag-convert --format igrf|wmm --input FILE --name NAME
//                         --output-dir DIR [--conversion-date YYYY-MM-DD]
//
// --name must equal the name the table itself implies (igrf14, wmm2025, ...),
// so that a file swapped by mistake fails the build instead of shipping.

#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>

#include "coefficient_tables.h"
#include "magcal/common/error.h"

namespace {

constexpr const char* kUsage =
    "usage: magcal-geomag-convert --format igrf|wmm --input FILE --name NAME --output-dir DIR "
    "[--conversion-date YYYY-MM-DD]\n";

std::string ReadFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw magcal::Error(magcal::ErrorKind::kUnavailable, "cannot read " + path.string());
  }
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Writes through a temporary file and a rename, so an interrupted build never
// leaves a truncated model behind.
void WriteFile(const std::filesystem::path& path, const std::string& bytes) {
  const std::filesystem::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!out) throw magcal::Error(magcal::ErrorKind::kUnavailable, "cannot write " + tmp.string());
  }
  std::filesystem::rename(tmp, path);
}

int Run(int argc, char** argv) {
  std::map<std::string, std::string> args;
  for (int i = 1; i < argc; ++i) {
    const std::string key = argv[i];
    if (!key.starts_with("--") || i + 1 >= argc) {
      std::cerr << kUsage;
      return 2;
    }
    args[key.substr(2)] = argv[++i];
  }
  for (const char* required : {"format", "input", "name", "output-dir"}) {
    if (!args.contains(required)) {
      std::cerr << "magcal-geomag-convert: --" << required << " is required\n" << kUsage;
      return 2;
    }
  }
  const std::filesystem::path input = args["input"];
  const std::string text = ReadFile(input);
  const std::string file_name = input.filename().string();
  magcal::geomag::ConvertedModel model;
  if (args["format"] == "igrf") {
    model = magcal::geomag::ParseIgrfTable(text, file_name);
  } else if (args["format"] == "wmm") {
    model = magcal::geomag::ParseWmmCof(text, file_name);
  } else {
    std::cerr << "magcal-geomag-convert: --format must be igrf or wmm\n" << kUsage;
    return 2;
  }
  if (model.metadata.name != args["name"]) {
    std::cerr << "magcal-geomag-convert: " << file_name << " holds " << model.metadata.name
              << ", not " << args["name"] << "\n";
    return 1;
  }
  const std::string date = args.contains("conversion-date") ? args["conversion-date"] : "unknown";
  const std::filesystem::path dir = args["output-dir"];
  std::filesystem::create_directories(dir);
  const std::filesystem::path wmm = dir / (model.metadata.name + ".wmm");
  WriteFile(wmm.string() + ".cof", magcal::geomag::EncodeCof(model));
  WriteFile(wmm, magcal::geomag::FormatMetadata(model.metadata, date));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return Run(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "magcal-geomag-convert: " << e.what() << "\n";
    return 1;
  }
}
