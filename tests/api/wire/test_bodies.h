#pragma once
// Small request bodies for the wire tests.

#include <string>

namespace magcal::wire::testing {

/// A valid JSON body with 12 rows (segments 0 fit roll_sweep, 1 validate static).
inline std::string ValidJson() {
  std::string rows;
  for (int i = 0; i < 12; ++i) {
    if (i > 0) rows += ",";
    rows += std::string("[") + std::to_string(i < 8 ? 0 : 1) + ", 0.0, 10.5, " +
            std::to_string(i * 30) + ".25, 2.5313, 2.2241, 2.695]";
  }
  return R"({"station_id": "line2-table1",
  "site": {"latitude_deg": 30.67, "longitude_deg": 104.06, "altitude_m": 500, "date": "2020-01-01"},
  "reference": {"model": "igrf14"}, "turntable": {"yaw_zero": "magnetic_north"},
  "method": "auto", "output_unit": "V",
  "segments": [{"id": 0, "kind": "roll_sweep", "role": "fit"}, {"id": 1, "kind": "static", "role": "validate"}],
  "samples": {"columns": ["segment", "yaw_deg", "pitch_deg", "roll_deg", "vx", "vy", "vz"],
              "rows": [)" +
         rows + "]}}";
}

/// A valid CSV body with 12 rows and no kind column.
inline std::string ValidCsv() {
  std::string out = "segment,yaw_deg,pitch_deg,roll_deg,vx,vy,vz\n";
  for (int i = 0; i < 12; ++i) {
    out += std::to_string(i < 8 ? 0 : 1) + ",0,10.5," + std::to_string(i * 30) +
           ".25,2.5313,2.2241,2.695\r\n";
  }
  return out;
}

}  // namespace magcal::wire::testing
