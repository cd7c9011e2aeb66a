// Compatibility with the PETSc of Debian 12 (3.18): names introduced in later releases.
#pragma once

#include <petscsys.h>

#if PETSC_VERSION_LT(3, 19, 0)
#define PETSC_SUCCESS ((PetscErrorCode)0)
#endif
