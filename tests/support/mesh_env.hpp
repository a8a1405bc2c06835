// One isolated DDS domain per test process: a run tag unique to the process keeps concurrent
// test runs (ctest -j, two developers) from ever discovering each other.
#pragma once

#include <string>

#include "cairn/mesh/participant.hpp"

namespace cairn::testing {

/// The process-wide test domain (loopback profile, unique tag).
mesh::Domain& TestDomain();
/// The run tag of TestDomain(), for child processes that must join it (CAIRN_RUN_TAG).
const std::string& TestRunTag();
/// A topic/instance-safe name unique to the running test: "<prefix>_<test, cut>_<hash>",
/// lowercase, short enough for a service name.
std::string UniqueName(const std::string& prefix);

}  // namespace cairn::testing
