// Storage benchmarks (docs/benchmarks.md, section "Storage (SQLite)"):
//  - storing one calibration with ~390 000 raw samples (a ~25 MB CSV body, the size of a
//    station's full paper protocol), durable (WAL, synchronous=FULL) on a file;
//  - reading the current parameter set of a sensor (target >= 50 000 reads/s, one thread);
//  - the raw-sample codec alone: zlib level 1 (what the store wrote up to schema
//    version 2) against zstd at several levels, compressing and decompressing the paper
//    protocol's body, both repetitions, outputs rounded to 1 uV, as JSON and as CSV (made as
//    tests/benchmarks/http_make_body.cc makes it). Counters: MB_per_s (of the body as
//    received, 1 MB = 10^6 bytes) and ratio (received / stored).

#include <benchmark/benchmark.h>
#include <unistd.h>
#include <zlib.h>
#include <zstd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <random>
#include <string>

#include "magcal/common/digest.h"
#include "magcal/storage/sqlite_store.h"
#include "magcal/wire/calibration_request.h"
#include "paper_protocol_body.h"
#include "raw_codec.h"

namespace {

using magcal::storage::SqliteStore;
namespace store = magcal::store;

class TempDb {
 public:
  TempDb() {
    dir_ = std::filesystem::temp_directory_path() /
           ("magcal-storage-bench-" + std::to_string(::getpid()) + "-" + magcal::RandomHex(4));
    std::filesystem::create_directories(dir_);
  }
  ~TempDb() {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  TempDb(const TempDb&) = delete;
  TempDb& operator=(const TempDb&) = delete;
  [[nodiscard]] std::string path() const { return (dir_ / "bench.db").string(); }

 private:
  std::filesystem::path dir_;
};

// A CSV body like a station sends: segment, three encoder angles and three output voltages
// with the digits a 24-bit ADC and a 0.001 deg encoder give, noise in the last digits.
std::string ProtocolCsv(int rows) {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 2e-5);
  std::string csv = "segment,yaw_deg,pitch_deg,roll_deg,vx,vy,vz\n";
  csv.reserve(static_cast<std::size_t>(rows) * 66);
  char line[160];
  for (int i = 0; i < rows; ++i) {
    const int segment = i / 3250;
    const double angle = (i % 3250) * (360.0 / 3250.0);
    const double a = angle * 0.017453292519943295;
    std::snprintf(line, sizeof line, "%d,%.4f,%.4f,%.4f,%.9f,%.9f,%.9f\n", segment,
                  segment % 3 == 0 ? angle : 0.0, segment % 3 == 1 ? angle : 0.0,
                  segment % 3 == 2 ? angle : 0.0, 2.5 + 0.12 * std::cos(a) + noise(rng),
                  2.5 + 0.12 * std::sin(a) + noise(rng),
                  2.5 + 0.09 * std::cos(0.5 * a) + noise(rng));
    csv += line;
  }
  return csv;
}

store::NewCalibration Calibration(const std::string& serial, std::string body) {
  store::NewCalibration c;
  c.serial = serial;
  c.status = store::CalibrationStatus::kAccepted;
  c.station_id = "line2-table1";
  c.method = magcal::Method::kPaper;
  c.site = {30.67, 104.06, 500.0, "2020-01-01"};
  c.reference = {"igrf14", 33968.3, -1348.9, 37938.9, 50941.4, 48.138, -2.274};
  c.parameters.unit.assign(1, 'V');  // not = "V": GCC 12 -O3 false -Wrestrict (bug 105329)
  c.parameters.model.matrix << 4.9e-5, 1e-7, -2e-7, 3e-7, 5.1e-5, 1e-7, -1e-7, 2e-7, 5.0e-5;
  c.parameters.model.offset << 2.5, 2.49, 2.51;
  c.quality_passed = true;
  c.samples = {"text/csv", "", std::move(body)};
  return c;
}

store::RenderedCalibration Render(const store::NewCalibration& c, const store::Assigned& a) {
  // About the size of the API's calibration resource.
  std::string doc = "{\"id\":\"" + a.id + "\",\"serial\":\"" + c.serial +
                    "\",\"version\":" + std::to_string(a.version.value_or(0)) + ",\"quality\":{";
  doc.append(1500, ' ');
  doc += "}}";
  return {doc, "sha256:" + magcal::Sha256Hex(doc)};
}

void BM_StoreCalibrationWith390kSamples(benchmark::State& state) {
  const std::string csv = ProtocolCsv(390000);
  TempDb db;
  auto s = SqliteStore::Open({db.path(), 2, 10000});
  int n = 0;
  for (auto _ : state) {
    state.PauseTiming();
    auto c = Calibration("BENCH-" + std::to_string(n++ % 4), csv);  // the copy is not timed
    state.ResumeTiming();
    benchmark::DoNotOptimize(s->AddCalibration(c, Render, std::nullopt));
  }
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(csv.size()));
  state.counters["csv_MB"] = static_cast<double>(csv.size()) / 1e6;
  state.counters["rows"] = 390000;
}
BENCHMARK(BM_StoreCalibrationWith390kSamples)->Unit(benchmark::kMillisecond)->MinTime(3.0);

void BM_ReadCurrentParameters(benchmark::State& state) {
  TempDb db;
  auto s = SqliteStore::Open({db.path(), 2, 10000});
  constexpr int kSensors = 200;
  for (int i = 0; i < kSensors; ++i) {
    for (int v = 0; v < 3; ++v) {
      s->AddCalibration(Calibration("SN-" + std::to_string(i), "segment,vx\n0,2.5\n"), Render,
                        std::nullopt);
    }
  }
  std::vector<std::string> serials;
  for (int i = 0; i < kSensors; ++i) serials.push_back("SN-" + std::to_string(i));
  std::size_t i = 0;
  for (auto _ : state) {
    auto p = s->FindCurrentParameters(serials[i++ % serials.size()]);
    if (!p || p->version != 3) state.SkipWithError("wrong current parameter set");
    benchmark::DoNotOptimize(p);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ReadCurrentParameters);

// The same read when every sensor's current set is a thermal one (docs/spec/api.md §10): the
// thermal_sets row named by the sensor's current version instead of its calibration.
void BM_ReadCurrentThermalParameters(benchmark::State& state) {
  TempDb db;
  auto s = SqliteStore::Open({db.path(), 2, 10000});
  constexpr int kSensors = 200;
  std::vector<std::string> serials;
  for (int i = 0; i < kSensors; ++i) {
    serials.push_back("SN-" + std::to_string(i));
    store::NewThermalSet t;
    t.serial = serials.back();
    for (int v = 0; v < 3; ++v) {
      const auto added =
          s->AddCalibration(Calibration(t.serial, "segment,vx\n0,2.5\n"), Render, std::nullopt);
      t.plateau_ids.push_back(added.calibration.id);
      t.parameters = added.calibration.parameters;
    }
    t.request = "{}";
    s->AddThermalSet(t, [](const store::NewThermalSet&, const store::Assigned& a) {
      return store::RenderedThermalSet{"{}", "{\"t0_C\":20}", "sha256:" + a.id};
    });
  }
  std::size_t i = 0;
  for (auto _ : state) {
    auto p = s->FindCurrentParameters(serials[i++ % serials.size()]);
    if (!p || p->version != 4 || p->temperature.empty()) {
      state.SkipWithError("wrong current parameter set");
    }
    benchmark::DoNotOptimize(p);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ReadCurrentThermalParameters);

// ---------------------------------------------------------------- the raw-sample codec

// The body magcal-http-make-body writes with 2 repetitions (paper_protocol_body.h): kJson
// (~44 MB) or kCsv.
enum BodyFormat : std::int64_t { kJson = 0, kCsv = 1 };

const std::string& ProtocolBody(std::int64_t format) {
  static const std::array<std::string, 2> bodies = {
      magcal::bench::PaperProtocolBody(false, true, "auto"),
      magcal::bench::PaperProtocolBody(true, true, "auto")};
  return bodies[static_cast<std::size_t>(format)];
}

enum class Codec { kZlib, kZstd };

// Where the compressed bytes go, each call: kZeroed, a std::string of the bound's size (zero
// filled, so every page of ~1.1x the body is touched and faulted in: what EncodeRaw did up
// to schema version 2); kUninitialized, a buffer of the bound's size that only the codec
// writes, copied into a string of the stored size (EncodeRaw since); kReused, one buffer for
// every call (the codec's own speed, as `zstd -b` measures it).
enum Buffer : std::int64_t { kZeroed = 0, kUninitialized = 1, kReused = 2 };

std::size_t Bound(Codec codec, std::size_t size) {
  return codec == Codec::kZlib ? compressBound(static_cast<uLong>(size)) : ZSTD_compressBound(size);
}

// The compressed size, or 0 on failure.
std::size_t CompressInto(Codec codec, int level, std::string_view in, char* out, std::size_t cap) {
  if (codec == Codec::kZlib) {
    uLongf len = static_cast<uLongf>(cap);
    return compress2(reinterpret_cast<Bytef*>(out), &len, reinterpret_cast<const Bytef*>(in.data()),
                     static_cast<uLong>(in.size()), level) == Z_OK
               ? len
               : 0;
  }
  const std::size_t len = ZSTD_compress(out, cap, in.data(), in.size(), level);
  return ZSTD_isError(len) != 0 ? 0 : len;
}

std::string Compress(Codec codec, int level, std::string_view in) {
  std::string out(Bound(codec, in.size()), '\0');
  out.resize(CompressInto(codec, level, in, out.data(), out.size()));
  return out;
}

std::string Decompress(Codec codec, std::string_view in, std::size_t size) {
  std::string out(size, '\0');
  if (codec == Codec::kZlib) {
    uLongf len = static_cast<uLongf>(size);
    if (uncompress(reinterpret_cast<Bytef*>(out.data()), &len,
                   reinterpret_cast<const Bytef*>(in.data()),
                   static_cast<uLong>(in.size())) != Z_OK) {
      return {};
    }
    out.resize(len);
  } else {
    const std::size_t len = ZSTD_decompress(out.data(), out.size(), in.data(), in.size());
    if (ZSTD_isError(len) != 0) return {};
    out.resize(len);
  }
  return out;
}

void SetCodecCounters(benchmark::State& state, const std::string& body, std::size_t stored) {
  state.counters["MB_per_s"] = benchmark::Counter(static_cast<double>(body.size()) / 1e6,
                                                  benchmark::Counter::kIsIterationInvariantRate);
  state.counters["ratio"] = static_cast<double>(body.size()) / static_cast<double>(stored);
  state.counters["body_MB"] = static_cast<double>(body.size()) / 1e6;
}

// Args: body format, level, buffer.
void BM_RawCompress(benchmark::State& state, Codec codec) {
  const std::string& body = ProtocolBody(state.range(0));
  const int level = static_cast<int>(state.range(1));
  const auto buffer = static_cast<Buffer>(state.range(2));
  const std::size_t bound = Bound(codec, body.size());
  std::unique_ptr<char[]> reused;
  if (buffer == kReused) reused = std::make_unique<char[]>(bound);
  std::size_t stored = 0;
  for (auto _ : state) {
    if (buffer == kZeroed) {
      const std::string packed = Compress(codec, level, body);
      stored = packed.size();
      benchmark::DoNotOptimize(packed.data());
    } else if (buffer == kUninitialized) {
      const auto scratch = std::make_unique_for_overwrite<char[]>(bound);
      const std::string packed(scratch.get(),
                               CompressInto(codec, level, body, scratch.get(), bound));
      stored = packed.size();
      benchmark::DoNotOptimize(packed.data());
    } else {
      stored = CompressInto(codec, level, body, reused.get(), bound);
      benchmark::DoNotOptimize(reused.get());
    }
    if (stored == 0) state.SkipWithError("compression failed");
  }
  SetCodecCounters(state, body, stored);
}

// Args: body format, level. Into a new string of the body's size each call, as DecodeRaw does.
void BM_RawDecompress(benchmark::State& state, Codec codec) {
  const std::string& body = ProtocolBody(state.range(0));
  const std::string packed = Compress(codec, static_cast<int>(state.range(1)), body);
  if (Decompress(codec, packed, body.size()) != body) state.SkipWithError("round trip differs");
  for (auto _ : state) {
    const std::string back = Decompress(codec, packed, body.size());
    benchmark::DoNotOptimize(back.data());
  }
  SetCodecCounters(state, body, packed.size());
}

// What the store does before its write lock, SHA-256 included: EncodeRaw (zstd level 1,
// uninitialized buffer); compare BM_Sha256PlusZlib1Zeroed, what it did up to schema 2.
void BM_EncodeRaw(benchmark::State& state) {
  const std::string& body = ProtocolBody(state.range(0));
  std::size_t stored = 0;
  for (auto _ : state) {
    const magcal::storage::EncodedRaw raw = magcal::storage::EncodeRaw(body, "");
    stored = raw.deflated_bytes.size();
    benchmark::DoNotOptimize(raw.deflated_bytes.data());
  }
  SetCodecCounters(state, body, stored);
}

void BM_Sha256PlusZlib1Zeroed(benchmark::State& state) {
  const std::string& body = ProtocolBody(state.range(0));
  std::size_t stored = 0;
  for (auto _ : state) {
    const std::string digest = magcal::Sha256Hex(body);
    const std::string packed = Compress(Codec::kZlib, 1, body);
    stored = packed.size();
    benchmark::DoNotOptimize(packed.data());
    benchmark::DoNotOptimize(digest.data());
  }
  SetCodecCounters(state, body, stored);
}

// zlib: level 1 is what the store used (level 6 for scale). zstd: a fast negative level,
// 1 (its fastest positive level), 2 and 3 (its default).
BENCHMARK_CAPTURE(BM_RawCompress, zlib, Codec::kZlib)
    ->ArgsProduct({{kJson, kCsv}, {1}, {kZeroed, kUninitialized, kReused}})
    ->Args({kJson, 6, kZeroed})
    ->ArgNames({"csv", "level", "buffer"})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0);
BENCHMARK_CAPTURE(BM_RawCompress, zstd, Codec::kZstd)
    ->ArgsProduct({{kJson, kCsv}, {-1, 1, 2, 3}, {kZeroed, kUninitialized, kReused}})
    ->ArgNames({"csv", "level", "buffer"})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0);
BENCHMARK_CAPTURE(BM_RawDecompress, zlib, Codec::kZlib)
    ->ArgsProduct({{kJson, kCsv}, {1}})
    ->ArgNames({"csv", "level"})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0);
BENCHMARK_CAPTURE(BM_RawDecompress, zstd, Codec::kZstd)
    ->ArgsProduct({{kJson, kCsv}, {-1, 1, 3}})
    ->ArgNames({"csv", "level"})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0);
BENCHMARK(BM_EncodeRaw)
    ->Arg(kJson)
    ->Arg(kCsv)
    ->ArgName("csv")
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0);
BENCHMARK(BM_Sha256PlusZlib1Zeroed)
    ->Arg(kJson)
    ->Arg(kCsv)
    ->ArgName("csv")
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0);

}  // namespace

BENCHMARK_MAIN();
