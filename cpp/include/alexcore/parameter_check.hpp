// A parameter vector checked before a computation uses it: a NaN or an infinity
// would otherwise surface as an unrelated failure (singular mass matrix, no trim).
#pragma once

#include "alexcore/system.hpp"

namespace alexcore {

// Throws ModelError naming the first parameter that is not finite.
void check_parameter_values(const System& sys, const VectorX& p);

}  // namespace alexcore
