#include "magcal/store/records.h"

#include "magcal/store/product_records.h"

namespace magcal::store {

std::string_view WireName(CalibrationStatus status) {
  switch (status) {
    case CalibrationStatus::kAccepted:
      return "accepted";
    case CalibrationStatus::kRejected:
      return "rejected";
  }
  return "rejected";
}

std::optional<CalibrationStatus> CalibrationStatusFromWireName(std::string_view name) {
  if (name == "accepted") return CalibrationStatus::kAccepted;
  if (name == "rejected") return CalibrationStatus::kRejected;
  return std::nullopt;
}

std::string_view WireName(Role role) {
  switch (role) {
    case Role::kStation:
      return "station";
    case Role::kReader:
      return "reader";
    case Role::kAdmin:
      return "admin";
  }
  return "reader";
}

std::optional<Role> RoleFromWireName(std::string_view name) {
  if (name == "station") return Role::kStation;
  if (name == "reader") return Role::kReader;
  if (name == "admin") return Role::kAdmin;
  return std::nullopt;
}

std::string_view WireName(StationRunKind kind) {
  return kind == StationRunKind::kCheckStandard ? "check_standard" : "production";
}

std::string_view WireName(StationEventKind kind) {
  switch (kind) {
    case StationEventKind::kAction:
      return "action";
    case StationEventKind::kRebaseline:
      return "rebaseline";
    case StationEventKind::kStatus:
      return "status";
  }
  return "action";
}

std::string_view WireName(CheckSubject subject) {
  return subject == CheckSubject::kProduct ? "product" : "sensor";
}

}  // namespace magcal::store
