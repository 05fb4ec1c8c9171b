// The one error mapping (api/src/problem.cc): every failure kind becomes docs/spec/api.md's status
// and an RFC 9457 problem that never shows the text of an internal failure.

#include "magcal/api/problem.h"

#include <gtest/gtest.h>

#include <exception>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "magcal/common/error.h"
#include "magcal/wire/gzip.h"
#include "magcal/wire/validation.h"

namespace magcal::api {
namespace {

int StatusOf(std::exception_ptr e) {
  std::string internal;
  return ProblemFromException(std::move(e), &internal).status();
}

TEST(ProblemFromException, MapsEveryErrorKindToItsStatus) {
  auto of = [](ErrorKind k) { return StatusOf(std::make_exception_ptr(Error(k, "x"))); };
  EXPECT_EQ(of(ErrorKind::kInvalidArgument), 400);
  EXPECT_EQ(of(ErrorKind::kUnprocessable), 422);
  EXPECT_EQ(of(ErrorKind::kNotFound), 404);
  EXPECT_EQ(of(ErrorKind::kConflict), 409);
  EXPECT_EQ(of(ErrorKind::kUnavailable), 503);
  EXPECT_EQ(of(ErrorKind::kInternal), 500);
  EXPECT_EQ(StatusOf(std::make_exception_ptr(HttpError(HttpFailure::kPayloadTooLarge, "x"))), 413);
  EXPECT_EQ(StatusOf(std::make_exception_ptr(HttpError(HttpFailure::kUnauthorized, "x"))), 401);
  EXPECT_EQ(StatusOf(std::make_exception_ptr(wire::GzipError("x", true))), 413);
  EXPECT_EQ(StatusOf(std::make_exception_ptr(wire::GzipError("x", false))), 400);
}

TEST(ProblemFromException, AnUnavailableStoreTellsTheClientWhenToRetry) {
  std::string internal;
  const Problem p = ProblemFromException(
      std::make_exception_ptr(Error(ErrorKind::kUnavailable, "connection refused on db:5432")),
      &internal);
  EXPECT_EQ(p.status(), 503);
  const std::vector<std::pair<std::string, std::string>> want = {{"Retry-After", "5"}};
  EXPECT_EQ(p.headers, want);
  EXPECT_EQ(RenderProblem(p, "/v1/x", "r").find("db:5432"), std::string::npos);
  EXPECT_EQ(internal, "connection refused on db:5432");
}

TEST(ProblemFromException, NeverShowsTheTextOfAnInternalFailure) {
  std::string internal;
  const Problem p = ProblemFromException(
      std::make_exception_ptr(std::runtime_error("secret /etc/path")), &internal);
  EXPECT_EQ(p.status(), 500);
  EXPECT_EQ(internal, "secret /etc/path");
  const std::string body = RenderProblem(p, "/v1/x", "rid-1");
  EXPECT_EQ(body.find("secret"), std::string::npos);
  EXPECT_NE(body.find("rid-1"), std::string::npos);
}

TEST(ProblemFromException, ListsEveryValidationErrorWithItsPointer) {
  wire::ValidationError e({{"/samples/rows/17/4", "must be a number", "", true},
                           {"/site/latitude_deg", "out of range", "", false}},
                          0);
  std::string internal;
  const Problem p = ProblemFromException(std::make_exception_ptr(e), &internal);
  EXPECT_EQ(p.status(), 400);
  const auto body = nlohmann::json::parse(RenderProblem(p, "/v1/sensors/A/calibrations", "r"));
  ASSERT_EQ(body["errors"].size(), 2u);
  EXPECT_EQ(body["errors"][0]["pointer"], "/samples/rows/17/4");
  EXPECT_EQ(body["instance"], "/v1/sensors/A/calibrations");
  EXPECT_EQ(body["status"], 400);
}

}  // namespace
}  // namespace magcal::api
