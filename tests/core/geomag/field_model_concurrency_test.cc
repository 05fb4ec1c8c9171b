// FieldModel's stated thread-safety: concurrent const Evaluate() calls on one
// shared instance give exactly the serial answers.

#include <gtest/gtest.h>

#include <atomic>
#include <thread>
#include <vector>

#include "magcal/geomag/field_model.h"
#include "test_support.h"

namespace magcal {
namespace {

using magcal::testing::SharedFieldModel;

struct Point {
  GeomagModelId model;
  double lat, lon, alt, year;
};

std::vector<Point> Grid() {
  std::vector<Point> points;
  for (int i = 0; i < 600; ++i) {
    const GeomagModelId model = kAllGeomagModels[static_cast<std::size_t>(i % 3)];
    const double year =
        model == GeomagModelId::kWmm2025 ? 2025.0 + (i % 50) * 0.1 : 1900.0 + (i % 125) * 1.0;
    points.push_back({model, -90.0 + (i * 37 % 181), -180.0 + (i * 53 % 540), (i % 7) * 1e4, year});
  }
  return points;
}

bool SameBits(const SiteField& a, const SiteField& b) {
  const FieldRates &ra = a.secular_variation, &rb = b.secular_variation;
  return a.north_nT == b.north_nT && a.east_nT == b.east_nT && a.down_nT == b.down_nT &&
         a.horizontal_nT == b.horizontal_nT && a.total_nT == b.total_nT &&
         a.inclination_deg == b.inclination_deg && a.declination_deg == b.declination_deg &&
         ra.north_nT_per_year == rb.north_nT_per_year &&
         ra.east_nT_per_year == rb.east_nT_per_year && ra.down_nT_per_year == rb.down_nT_per_year &&
         ra.total_nT_per_year == rb.total_nT_per_year &&
         ra.declination_deg_per_year == rb.declination_deg_per_year &&
         ra.inclination_deg_per_year == rb.inclination_deg_per_year;
}

TEST(FieldModelConcurrency, ConcurrentCallersGetExactlyTheSerialAnswers) {
  const FieldModel& model = SharedFieldModel();
  const std::vector<Point> points = Grid();
  std::vector<SiteField> serial;
  for (const Point& p : points)
    serial.push_back(model.Evaluate(p.model, p.lat, p.lon, p.alt, p.year));

  constexpr int kThreads = 4;
  std::atomic<int> mismatches{0};
  std::atomic<int> ready{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      ready.fetch_add(1);
      while (ready.load() < kThreads) std::this_thread::yield();  // start together
      // Each thread walks the grid from a different offset, so different
      // models and epochs are evaluated at the same moment.
      for (std::size_t k = 0; k < 3 * points.size(); ++k) {
        const std::size_t i = (k + static_cast<std::size_t>(t) * 151) % points.size();
        const Point& p = points[i];
        if (!SameBits(model.Evaluate(p.model, p.lat, p.lon, p.alt, p.year), serial[i])) {
          mismatches.fetch_add(1);
        }
      }
    });
  }
  for (std::thread& th : threads) th.join();
  EXPECT_EQ(mismatches.load(), 0);
}

}  // namespace
}  // namespace magcal
