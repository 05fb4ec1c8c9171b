// POST /v1/sensors/{serial}/calibrations, GET /v1/calibrations/{id},
// GET /v1/calibrations/{id}/samples, GET /v1/sensors/{serial}/calibrations.
// Adapters: parse (wire) -> RunCalibration (core/service) -> store -> render (wire).

#include <Eigen/LU>
#include <future>
#include <system_error>

#include "body.h"
#include "calibration_submit.h"
#include "call.h"
#include "magcal/api/problem.h"
#include "magcal/common/digest.h"
#include "magcal/common/error.h"
#include "magcal/service/calibration_workflow.h"
#include "magcal/store/store.h"
#include "magcal/wire/calibration_request.h"
#include "magcal/wire/resources.h"
#include "magcal/wire/validation.h"
#include "query.h"
#include "station_submit.h"

namespace magcal::api::detail {
namespace {

constexpr const char* kJson = "application/json";
constexpr const char* kCsv = "text/csv";

std::string ValidSerial(Call& call, std::size_t index) {
  std::string serial = call.PathParam(index);
  wire::ValidateSerial(serial);
  call.state.serial = serial;
  return serial;
}

/// Idempotency-Key: 1..255 visible ASCII characters.
std::optional<std::string> IdempotencyKey(const httplib::Request& req) {
  if (!req.has_header("Idempotency-Key")) return std::nullopt;
  std::string key = req.get_header_value("Idempotency-Key");
  bool ok = !key.empty() && key.size() <= 255;
  for (char c : key) ok = ok && c > 0x20 && c < 0x7f;
  if (!ok) {
    throw Error(ErrorKind::kInvalidArgument,
                "The Idempotency-Key header must be 1 to 255 visible ASCII characters.");
  }
  return key;
}

wire::QueryParams QueryOf(const httplib::Request& req) {
  wire::QueryParams q;
  for (const auto& [k, v] : req.params) q.emplace(k, v);
  return q;
}

/// What makes two submissions "the same body": media type, the CSV query (this head),
/// and the bytes.
std::string FingerprintHead(const std::string& media_type, const httplib::Request& req) {
  std::string head = media_type + "\n";
  if (media_type == kCsv) {
    for (const auto& [k, v] : req.params) head += k + "=" + v + "&";
  }
  return head + "\n";
}
std::string Fingerprint(std::string_view head, std::string_view body) {
  return "sha256:" + Sha256Hex({head, body});  // the body is hashed where it lies
}

service::CalibrationJob JobFrom(wire::CalibrationRequest request) {
  service::CalibrationJob job;
  job.table = std::move(request.table);
  job.site = request.site;
  if (request.reference.model) {
    job.reference.model = ParseGeomagModelName(*request.reference.model);
  } else {
    job.reference.model.reset();
  }
  job.reference.total_nT = request.reference.total_nT;
  job.reference.inclination_deg = request.reference.inclination_deg;
  job.reference.declination_deg = request.reference.declination_deg;
  job.yaw_zero = request.yaw_zero;
  job.method = request.method;
  job.angle_sigma_deg = request.angle_sigma_deg;
  job.right_handed_axes = request.right_handed_axes;
  job.limits = ApplyGateOverrides(GateLimits{}, request.gate_overrides);
  // Field units and counts read zero at zero field; a voltage output's zero
  // (2.5 V for a 0-5 V part, 0 V for a bipolar one) is the sensor's own.
  if (request.output_unit != "V") job.nominal_zero = Eigen::Vector3d::Zero();
  return job;
}

wire::ErrorFigures Figures(const ErrorStats& s) { return {s.rms, s.max, s.p95}; }

/// The calibration resource of docs/spec/api.md from the outcome and what the store assigned.
wire::CalibrationResource Resource(const store::NewCalibration& c, const store::Assigned& a,
                                   const service::CalibrationRun& run, const std::string& unit,
                                   const std::optional<wire::StationStatusDoc>& station) {
  const CalibrationOutcome& o = run.outcome;
  wire::CalibrationResource r;
  r.id = a.id;
  r.serial = c.serial;
  r.version = a.version;  // none (JSON null) for a rejected calibration: it issues no set
  r.status = std::string(store::WireName(c.status));
  r.created_at = store::FormatTimestamp(a.created_at);
  r.station_id = c.station_id;
  r.station_status = station;
  r.method = std::string(ToString(c.method));
  r.reference_field = run.reference;  // its ReferenceFieldUsed part
  r.parameters.unit = unit;
  r.parameters.matrix = o.model.matrix;
  r.parameters.offset = o.model.offset;
  wire::DeriveStagedTerms(r.parameters);
  if (o.inclination_deg && o.declination_deg) {
    r.parameters.estimated_field = wire::EstimatedField{*o.inclination_deg, *o.declination_deg};
  }
  wire::Quality& q = r.quality;
  q.passed = o.quality.passed;
  q.gates = o.quality.gates;
  q.reasons = o.quality.reasons;
  q.field_error_nT = {Figures(o.field_error_before_nT), Figures(o.field_error_after_nT)};
  if (o.roll_error_before_deg && o.roll_error_after_deg) {
    q.roll_error_deg =
        wire::BeforeAfter{Figures(*o.roll_error_before_deg), Figures(*o.roll_error_after_deg)};
  }
  q.evaluated_on = o.evaluated_on;
  q.evaluation_samples = static_cast<std::int64_t>(o.evaluation_samples);
  q.evaluation_outliers = static_cast<std::int64_t>(o.evaluation_outliers);
  if (o.solver) {
    q.solver = wire::SolverDoc{std::string(ToString(o.solver->termination)), o.solver->iterations,
                               o.solver->initial_cost, o.solver->final_cost, o.solver->converged()};
  }
  q.noise_model = wire::NoiseModelDoc{o.noise_estimate, o.angle_sigma_deg,
                                      o.angle_sigma_declared ? "declared" : "estimated",
                                      o.angle_sigma_estimated_deg};
  if (o.matrix_std && o.offset_std)
    q.parameter_std = wire::ParameterStd{*o.matrix_std, *o.offset_std};
  q.parameter_covariance = o.parameter_covariance;
  r.temperature = o.temperature;
  q.samples_used = static_cast<std::int64_t>(o.samples_used);
  q.outliers_rejected = static_cast<std::int64_t>(o.outliers_rejected);
  return r;
}

/// What storing a submission needs besides its body: the store's encoding of it and, with
/// an Idempotency-Key, its fingerprint. Both hash the whole body and the encoding
/// compresses it, about as costly as parsing it: for a large body they run on a thread of
/// their own while it is parsed and solved. A small body's are done after the parse, on
/// this thread (the encoding by AddCalibration), so that the compressor's working memory
/// does not add to the parse's peak, where it would show: 1 MiB of empty rows parses at
/// 8x its size. The body must outlive the future (a thread's future waits for it).
struct Prepared {
  std::optional<store::EncodedSamples> encoded;  ///< none: AddCalibration encodes
  std::string fingerprint;                       ///< of an idempotent submission
};

std::future<Prepared> PrepareAhead(const store::Store& store, std::string head,
                                   const std::string& body, bool idempotent,
                                   std::optional<std::string> sha256_hex) {
  const bool large = body.size() >= kLargeBodyBytes;
  auto work = [&store, head = std::move(head), bytes = std::string_view(body), idempotent, large,
               sha256_hex = std::move(sha256_hex)] {
    Prepared p;
    if (idempotent) p.fingerprint = Fingerprint(head, bytes);
    if (large) p.encoded = store.EncodeSamples(bytes, "", sha256_hex);
    return p;
  };
  if (large) {
    try {
      return std::async(std::launch::async, std::move(work));
    } catch (const std::system_error&) {
      // no thread to be had: done on this thread when asked for
    }
  }
  return std::async(std::launch::deferred, std::move(work));
}

/// The prepared parts; what failed on the thread is redone here (or by AddCalibration).
Prepared Joined(std::future<Prepared>& ahead, std::string_view head, std::string_view body,
                bool idempotent) {
  try {
    return ahead.get();
  } catch (const std::exception&) {
    Prepared p;
    if (idempotent) p.fingerprint = Fingerprint(head, body);
    return p;
  }
}

void SendStoredAnswer(Call& call, int status, const std::string& calibration_id, std::string body) {
  SendJson(call.res, status, std::move(body));
  call.res.set_header("Location", "/v1/calibrations/" + calibration_id);
}

/// A repeat of an idempotent request: the first answer if the body is the same, else 422.
void Replay(Call& call, const store::IdempotencyRecord& record, const std::string& fingerprint) {
  if (record.fingerprint != fingerprint) {
    throw Error(ErrorKind::kUnprocessable,
                "This Idempotency-Key was used for a different request body; use a new key for a "
                "new submission.");
  }
  SendStoredAnswer(call, record.answer_status, record.calibration_id, record.answer_body);
  call.res.set_header("Idempotent-Replayed", "true");
}

}  // namespace

SolvedSubmission SolveSubmission(Call& call, const std::string& serial,
                                 wire::CalibrationRequest request, bool from_query) {
  Services& s = call.services;
  SolvedSubmission out;
  const std::string station_id = BoundStation(call, request.station_id);
  out.unit = request.output_unit;
  const Site site = request.site;
  if (!from_query) {
    out.run = service::RunCalibration(*s.field_model, JobFrom(std::move(request)));
  } else {
    // CSV: site and reference come from query parameters; name them as such.
    out.run = WithQueryErrors([&] {
      return service::RunCalibration(*s.field_model, JobFrom(std::move(request)), "", "");
    });
  }
  call.state.Step("solve");
  s.metrics->ObserveSolve(std::string(ToString(out.run.outcome.method_used)),
                          out.run.solve_seconds);
  store::NewCalibration& c = out.calibration;
  c.serial = serial;
  c.status = out.run.outcome.quality.passed ? store::CalibrationStatus::kAccepted
                                            : store::CalibrationStatus::kRejected;
  c.station_id = station_id;
  c.method = out.run.outcome.method_used;
  c.site = site;
  c.reference = out.run.reference;  // its ReferenceFieldUsed part
  c.parameters = {out.unit, out.run.outcome.model};
  c.quality_passed = out.run.outcome.quality.passed;
  out.station = JudgeStation(call, out.run, c);
  return out;
}

store::CalibrationRenderer RendererOf(const SolvedSubmission& solved) {
  return [&solved](const store::NewCalibration& nc, const store::Assigned& a) {
    const service::CalibrationRun& run = solved.run;
    store::RenderedCalibration out;
    out.document = wire::Dump(wire::ToJson(Resource(nc, a, run, solved.unit, solved.station.doc)));
    if (a.version) {
      out.parameter_digest = wire::ParameterDigest(
          wire::MakeParameterSet(nc.serial, *a.version, a.id, store::FormatTimestamp(a.created_at),
                                 solved.unit, run.outcome.model.matrix, run.outcome.model.offset));
    }
    return out;
  };
}

void RecordStored(Call& call, SolvedSubmission& solved, const store::CalibrationRecord& stored) {
  const store::NewCalibration& c = solved.calibration;
  RecordStation(call, solved.station, c, stored);
  call.services.metrics->ObserveCalibration(std::string(ToString(c.method)),
                                            c.status == store::CalibrationStatus::kAccepted);
  WarmFigures(stored, std::move(solved.run.table));
}

void HandleSubmitCalibration(Call& call) {
  Services& s = call.services;
  const std::string serial = ValidSerial(call, 0);
  const std::string media = MediaType(call.req);
  if (media != kJson && media != kCsv) {
    throw HttpError(HttpFailure::kUnsupportedMediaType,
                    "Content-Type must be application/json or text/csv, got '" +
                        call.req.get_header_value("Content-Type") + "'.");
  }
  const std::optional<std::string> key = IdempotencyKey(call.req);
  std::string body = ReadBody(call);
  call.state.Step("receive");
  const std::string head = FingerprintHead(media, call.req);
  if (key) {
    auto earlier =
        TimedStore(s, "find_idempotency", [&] { return s.store->FindIdempotency(serial, *key); });
    if (earlier) return Replay(call, *earlier, Fingerprint(head, body));
  }
  std::future<Prepared> ahead =
      PrepareAhead(*s.store, head, body, key.has_value(), std::move(call.body_sha256));

  wire::CalibrationRequest request = media == kJson
                                         ? wire::ParseCalibrationJson(body)
                                         : wire::ParseCalibrationCsv(body, QueryOf(call.req));
  call.state.Step("parse");
  SolvedSubmission solved = SolveSubmission(call, serial, std::move(request), media == kCsv);
  store::NewCalibration& c = solved.calibration;
  Prepared prepared = Joined(ahead, head, body, key.has_value());  // before the body moves
  c.encoded = std::move(prepared.encoded);
  const std::string& fingerprint = prepared.fingerprint;
  c.samples = {media, "", std::move(body)};
  call.state.Step("prepare_wait");
  std::optional<store::NewIdempotency> idem;
  if (key) idem = store::NewIdempotency{serial, *key, fingerprint, 201};
  const store::CalibrationRenderer render = RendererOf(solved);
  const store::AddCalibrationResult result =
      TimedStore(s, "add_calibration", [&] { return s.store->AddCalibration(c, render, idem); });
  if (result.replayed && result.idempotency) {
    return Replay(call, *result.idempotency, fingerprint);  // a concurrent twin won the race
  }
  call.state.Step("store");
  RecordStored(call, solved, result.calibration);
  SendStoredAnswer(call, 201, result.calibration.id, result.calibration.document);
}

std::optional<store::CalibrationRecord> FindCalibrationOr404(Call& call, const std::string& id) {
  Services& s = call.services;
  auto record = TimedStore(s, "find_calibration", [&] { return s.store->FindCalibration(id); });
  if (!record) throw Error(ErrorKind::kNotFound, "There is no calibration with id '" + id + "'.");
  call.state.serial = record->serial;
  return record;
}

void HandleGetCalibration(Call& call) {
  const std::string id = call.PathParam(0);
  const std::optional<store::CalibrationRecord> record = FindCalibrationOr404(call, id);
  SendJson(call.res, 200, record->document);
  call.res.set_header("Cache-Control", "private, max-age=31536000, immutable");
}

namespace {

/// Which of JSON and CSV the client accepts, the stored one preferred on a tie.
wire::SamplesFormat Negotiate(const std::string& accept, wire::SamplesFormat stored) {
  if (accept.empty()) return stored;
  bool json = false;
  bool csv = false;
  bool any = false;
  std::size_t pos = 0;
  while (pos <= accept.size()) {
    std::size_t end = accept.find(',', pos);
    if (end == std::string::npos) end = accept.size();
    std::string item = accept.substr(pos, end - pos);
    const std::string params =
        item.find(';') == std::string::npos ? "" : item.substr(item.find(';'));
    item = item.substr(0, item.find(';'));
    std::string t;
    for (char c : item) {
      if (c != ' ' && c != '\t') t += static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
    }
    const bool refused = params.find("q=0") != std::string::npos &&
                         params.find_first_of("123456789", params.find("q=0")) == std::string::npos;
    if (!refused) {
      if (t == "application/json" || t == "application/*") json = true;
      if (t == "text/csv" || t == "text/*") csv = true;
      if (t == "*/*") any = true;
    }
    pos = end + 1;
  }
  if (any || (json && csv)) return stored;
  if (json) return wire::SamplesFormat::kJson;
  if (csv) return wire::SamplesFormat::kCsv;
  throw HttpError(
      HttpFailure::kNotAcceptable,
      "The samples are available as application/json or text/csv; Accept allows neither.");
}

}  // namespace

void HandleGetCalibrationSamples(Call& call) {
  Services& s = call.services;
  const std::string id = call.PathParam(0);
  auto raw = TimedStore(s, "find_raw_samples", [&] { return s.store->FindRawSamples(id); });
  if (!raw) throw Error(ErrorKind::kNotFound, "There is no calibration with id '" + id + "'.");
  const wire::SamplesFormat stored =
      raw->content_type == kCsv ? wire::SamplesFormat::kCsv : wire::SamplesFormat::kJson;
  const wire::SamplesFormat wanted = Negotiate(call.req.get_header_value("Accept"), stored);
  std::string body =
      wanted == stored ? std::move(raw->bytes) : wire::ConvertSamples(raw->bytes, stored, wanted);
  SendJson(call.res, 200, std::move(body), wanted == wire::SamplesFormat::kCsv ? kCsv : kJson);
  call.res.set_header("Vary", "Accept");
  call.res.set_header("Cache-Control", "private, max-age=31536000, immutable");
}

void HandleListCalibrations(Call& call) {
  Services& s = call.services;
  const std::string serial = ValidSerial(call, 0);
  const store::PageRequest page = PageRequestOf(call.req);
  auto sensor = TimedStore(s, "find_sensor", [&] { return s.store->FindSensor(serial); });
  if (!sensor)
    throw Error(ErrorKind::kNotFound, "No calibration of sensor '" + serial + "' is stored.");
  const store::Page<store::CalibrationRecord> result = WithQueryErrors([&] {
    try {
      return TimedStore(s, "list_calibrations",
                        [&] { return s.store->ListCalibrations(serial, page); });
    } catch (const Error& e) {
      if (e.kind() != ErrorKind::kInvalidArgument) throw;
      throw Error(ErrorKind::kInvalidArgument, e.what(), "/page_token");
    }
  });
  // The stored documents are already rendered: splice them instead of re-parsing.
  std::string body = "{\"items\":[";
  for (std::size_t i = 0; i < result.items.size(); ++i) {
    if (i > 0) body += ',';
    body += result.items[i].document;
  }
  body += "]";
  if (!result.next_page_token.empty()) {
    body += ",\"next_page_token\":" + nlohmann::json(result.next_page_token).dump();
  }
  body += "}";
  SendJson(call.res, 200, std::move(body));
  call.res.set_header("Cache-Control", "no-cache");
}

}  // namespace magcal::api::detail
