#pragma once
#include "magcal/common/error.h"
#include "magcal/wire/validation.h"

namespace magcal::api::detail {

[[noreturn]] void ThrowAsParameterError(const Error& e);

template <typename F>
auto WithQueryErrors(F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const wire::ValidationError&) {
    throw;
  } catch (const Error& e) {
    ThrowAsParameterError(e);
  }
}

}  // namespace magcal::api::detail
