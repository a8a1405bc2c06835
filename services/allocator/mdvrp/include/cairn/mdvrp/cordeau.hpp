// Cordeau's MDVRP benchmark files (Cordeau, Gendreau, Laporte 1997): "type m n t", t lines
// "D Q" (route duration limit, 0: none; capacity), n customers "i x y d q ...", t depots
// "i x y ...". Every depot has m vehicles; costs are Euclidean, routes closed.
#pragma once

#include <string>

#include "cairn/mdvrp/mdvrp.hpp"

namespace cairn::mdvrp {

Result<Problem> ReadCordeau(const std::string& path);

}  // namespace cairn::mdvrp
