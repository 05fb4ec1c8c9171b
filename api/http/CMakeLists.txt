# magcal_httplib: cpp-httplib through the one include shim magcal/http/httplib.h (Eigen
# first: httplib.h's <resolv.h> defines a `_res` macro that breaks Eigen's headers).
# Header only; never installed (the client library's users include httplib.h themselves,
# if at all: its public headers do not).
add_library(magcal_httplib INTERFACE)
add_library(magcal::httplib ALIAS magcal_httplib)
target_include_directories(magcal_httplib INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(magcal_httplib INTERFACE PkgConfig::HTTPLIB Eigen3::Eigen)
