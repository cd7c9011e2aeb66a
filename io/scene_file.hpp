// Checks of a YAML scene file before PETSc reads it, each failure one input error naming the file
// and the line: not YAML (a tab, binary content, a broken structure), a key given twice in the same
// block (the later one would silently win), nesting or option counts beyond what PETSc's options
// database takes.
#pragma once

#include "common/petsc_compat.hpp"

#include <string>

namespace mss {

/// Empty when the file is a usable scene, else the reason (rank 0 reads it; no MPI).
std::string SceneFileProblem(const std::string &file);

} // namespace mss
