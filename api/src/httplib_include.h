#pragma once
// Include cpp-httplib through this header only. httplib.h pulls in <resolv.h>, whose
// `_res` macro renames a parameter of Eigen's product kernels ("no declaration matches"
// errors), so Eigen must be parsed first.
#include <Eigen/Core>
// (keep this order)
#include <httplib.h>
