#pragma once
// The checks and small helpers of the HTTP front door that run before a request reaches
// its route (the pre-routing and 100-continue hooks of http_server.cc), and the JSON
// string quoting of its log lines. Definitions and the reasons behind each rule:
// request_guard.cc.

#include <string>
#include <string_view>

#include "magcal/api/http_server.h"
#include "magcal/http/httplib.h"

namespace magcal::api::detail::guard {

/// The client's X-Request-Id if it is a sane token (1..128 of [A-Za-z0-9._:-]), else a new one.
std::string RequestIdFor(const httplib::Request& req);

/// `s` in ASCII lower case.
std::string Lower(std::string_view s);
/// `s` without its leading and trailing blanks.
std::string Trim(std::string_view s);

/// Ends the connection after this answer (rewrites the request's Connection header, which
/// cpp-httplib 0.11.4 decides its own from).
void CloseAfterResponse(const httplib::Request& req);

/// Replaces cpp-httplib's percent-decoded header fields by the fields exactly as sent.
void AdoptRawHeaders(const httplib::Request& req);

/// The hardening checks made on the headers, before any body byte is read; throws
/// magcal::Error with the status's kind (411, 413, 415, 400) and a sentence.
void GuardRequestHeaders(const httplib::Request& req, const ServerOptions& options);

/// `s` as a JSON string literal (invalid UTF-8 replaced), for log lines.
std::string JsonString(std::string_view s);

}  // namespace magcal::api::detail::guard
