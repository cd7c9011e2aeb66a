// Readers of mss's own options inside a PetscOptionsBegin/PetscOptionsEnd block, so that every
// option is registered with PETSc (listed by -help with its default, marked as used) and a bad
// value gets one error naming the option. Each component reads its options in one function with
// these (io/scene.cpp for the scene, solvers/cell_multigrid.cpp for the cell multigrid).
#pragma once

#include "common/petsc_compat.hpp"

#include <Eigen/Dense>

#include <string>
#include <vector>
#include <type_traits>

namespace mss {

/// A number as a message shows it (%.6g: 0, -1, inf, 1e+300).
std::string ValueText(double value);

/// A true/false option (also yes/no, 1/0, or a bare flag for true); another value is one error
/// naming the option. Left as it is when absent.
PetscErrorCode ReadSwitchOption(PetscOptionItems *PetscOptionsObject, const char *name, const char *help,
                                bool &value);

/// Three comma-separated finite reals x,y,z.
PetscErrorCode ReadVectorOption(PetscOptionItems *PetscOptionsObject, const char *name, const char *help,
                                Eigen::Vector3d &vector);

PetscErrorCode ReadEnumOption(PetscOptionItems *PetscOptionsObject, const char *name, const char *help,
                              const char *const *values, PetscEnum &value);

/// An enum option into an enum class value; values as PetscOptionsEnum wants them.
template <typename Kind>
PetscErrorCode ReadEnumOption(PetscOptionItems *PetscOptionsObject, const char *name, const char *help,
                              const char *const *values, Kind &kind) {
  static_assert(std::is_enum_v<Kind>);
  PetscEnum value = (PetscEnum)kind;
  PetscFunctionBeginUser;
  PetscCall(ReadEnumOption(PetscOptionsObject, name, help, values, value));
  kind = (Kind)value;
  PetscFunctionReturn(PETSC_SUCCESS);
}

/// A list option of names `-list NAME,NAME` (at most 15; lower-case letters, digits and '_', no
/// name twice): `item` names one in the messages ("tool"). Empty when the option is not given.
PetscErrorCode ReadNameListOption(PetscOptionItems *PetscOptionsObject, MPI_Comm comm, const char *list,
                                  const char *help, const char *item, std::vector<std::string> &names);

/// The text of PetscOptionsGetAll with every value of several words (a tool path "t x y z; ...")
/// in double quotes, so that PetscOptionsInsertString reads it back as one value.
std::string QuoteOptionValues(const std::string &options);

} // namespace mss
