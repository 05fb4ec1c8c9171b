// A station program built against the *installed* magcal client library
// (libmagcal-client-dev), the way a user's project would: it knows only the
// installed headers and libraries. deploy/package-check.sh builds it with CMake
// (find_package) and with pkg-config and runs it against the installed server.
//
//   magcal-consumer SERVER_URL SERIAL SUBMISSION.json
//
// Asks for the site field, submits the calibration run, fetches the new parameter
// set and compensates a reading made with it. Exit 0 and "consumer: ok" on success.

#include <cmath>
#include <fstream>
#include <iostream>
#include <sstream>

#include "magcal/client/client.h"
#include "magcal/common/version.h"

namespace {

int Fail(const std::string& what) {
  std::cerr << "consumer: FAIL: " << what << '\n';
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) {
    std::cerr << "usage: magcal-consumer SERVER_URL SERIAL SUBMISSION.json\n";
    return 2;
  }
  std::ifstream in(argv[3], std::ios::binary);
  std::ostringstream body;
  body << in.rdbuf();
  if (!in || body.str().empty()) return Fail(std::string("cannot read ") + argv[3]);

  std::cout << "consumer: " << magcal::VersionLine("libmagcal-client") << '\n';
  magcal::client::ClientOptions options;
  options.server_url = argv[1];
  try {
    const magcal::client::Client client(options);

    magcal::client::FieldRequest site;
    site.latitude_deg = 30.67;
    site.longitude_deg = 104.06;
    site.altitude_m = 500.0;
    site.date = "2020-01-01";
    const magcal::wire::FieldAnswer field = client.Field(site);
    std::cout << "consumer: site field " << field.total_nT << " nT\n";
    if (!(field.total_nT > 20000.0 && field.total_nT < 70000.0)) return Fail("implausible field");

    const magcal::client::SubmitResult submitted =
        client.Submit(argv[2], magcal::client::Submission::Json(body.str()));
    std::cout << "consumer: submitted, HTTP " << submitted.http_status << ", "
              << submitted.calibration.status << '\n';
    if (!submitted.accepted) return Fail("the calibration was not accepted");

    const magcal::client::ParametersResult params = client.Parameters(argv[2]);
    if (params.source != magcal::client::ParameterSource::kServer) return Fail("not from server");
    const magcal::client::Compensator compensator(params.set);
    // A reading the calibrated sensor makes in a known field, compensated back.
    const Eigen::Vector3d b_true(21000.0, -3000.0, 43000.0);
    const Eigen::Vector3d v = params.set.matrix * b_true + params.set.offset;
    const Eigen::Vector3d b = compensator.FieldBody_nT(v);
    const double error_nT = (b - b_true).norm();
    std::cout << "consumer: parameter set version " << params.set.version << ", compensation error "
              << error_nT << " nT\n";
    if (!(error_nT < 1e-6)) return Fail("compensation does not invert the model");
  } catch (const magcal::client::ClientError& e) {
    return Fail(e.what());
  }
  std::cout << "consumer: ok\n";
  return 0;
}
