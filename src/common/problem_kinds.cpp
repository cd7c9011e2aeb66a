// Option values of the problem and solver kinds.
#include "common/problem_kinds.hpp"

namespace mss {

const char *const problem_kind_values[] = {"dynamic", "static", "ProblemKind", "", nullptr};
const char *const jacobian_kind_values[] = {"auto", "exact", "positive", "JacobianKind", "", nullptr};
const char *const linear_solver_kind_values[] = {
    "auto", "direct", "gamg", "cell_multigrid", "LinearSolverKind", "", nullptr};

} // namespace mss
