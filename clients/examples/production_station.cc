// Example: a production station that fetches the current parameter set of a
// sensor (verified, cached, working offline from the cache) and compensates
// raw readings from stdin ("vx vy vz" per line), printing the body field in nT.
//
//   production_station http://127.0.0.1:8080 SN-0042 < readings.txt

#include <cstdlib>
#include <iostream>

#include "magcal/client/client.h"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: production_station SERVER_URL SERIAL < readings\n";
    return 2;
  }
  magcal::client::ClientOptions options;
  options.server_url = argv[1];
  if (const char* key = std::getenv("MAGCAL_KEY")) options.api_key = key;
  options.cache_dir = magcal::client::DefaultCacheDirectory();
  try {
    const magcal::client::Client client(options);
    const magcal::client::ParametersResult params = client.Parameters(argv[2]);
    if (params.source == magcal::client::ParameterSource::kCache) {
      std::cerr << "offline (" << params.offline_reason << "): using the cached set of "
                << params.fetched_at << '\n';
    }
    const magcal::client::Compensator compensator(params.set);
    for (double vx, vy, vz; std::cin >> vx >> vy >> vz;) {
      const Eigen::Vector3d b = compensator.FieldBody_nT(Eigen::Vector3d(vx, vy, vz));
      std::cout << b(0) << ' ' << b(1) << ' ' << b(2) << '\n';
    }
    return 0;
  } catch (const magcal::client::ClientError& e) {
    std::cerr << "error: " << e.what() << '\n';
    return static_cast<int>(magcal::client::ExitCodeOf(e.kind()));
  }
}
