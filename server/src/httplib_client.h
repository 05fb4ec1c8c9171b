#pragma once
// cpp-httplib for the healthcheck client. httplib.h pulls in <resolv.h>, whose `_res`
// macro breaks Eigen's headers, so Eigen is parsed first.
#include <Eigen/Core>
// (keep this order)
#include <httplib.h>
