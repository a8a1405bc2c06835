// Fills any reflected sample with seeded random contents, for codec round trips over every type.
#pragma once

#include <cstdint>
#include <random>

#include "cairn/wire/reflect.hpp"

namespace cairn::testing {

struct RandomFillOptions {
  std::uint32_t max_sequence = 4;  ///< unbounded sequences get [0, max_sequence] elements
  std::uint32_t max_string = 12;   ///< unbounded strings get [0, max_string] characters
};

/// `sample` must be zeroed; afterwards it owns its contents (FreeContents it).
void RandomFill(const wire::StructInfo& info, void* sample, std::mt19937_64& rng, const RandomFillOptions& options = {});

}  // namespace cairn::testing
