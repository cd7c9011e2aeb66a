// Helpers shared by the tests of topology changes on the force model (topology_reuse_test.cpp,
// separation_in_place_test.cpp, removal_in_place_test.cpp): a two-slab lattice, its materials,
// slits of faces, a deterministic perturbation by particle id, and a model's forces, energies and
// masses in the natural particle order.
#pragma once

#include "lattice/lattice.hpp"
#include "model/material.hpp"
#include "simulation/force_model.hpp"

#include <array>
#include <cstdint>
#include <vector>

namespace mss {

/// Deterministic perturbation in [-1, 1] from the particle id (splitmix64).
inline double IdHash(GlobalId id, int component) {
  std::uint64_t z = (std::uint64_t)id * 3 + component + 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return 2.0 * (double)(z >> 11) / 9007199254740992.0 - 1.0;
}

/// The faces normal to `axis` between cells axis-index `at` - 1 and `at`, over the given ranges of
/// the other two indices (first inclusive, last exclusive).
inline std::vector<GlobalId> Slit(const Lattice &lattice, int axis, GlobalId at, std::array<GlobalId, 2> u,
                                  std::array<GlobalId, 2> v) {
  std::vector<GlobalId> faces;
  const int a = (axis + 1) % 3, b = (axis + 2) % 3;
  for (GlobalId p = u[0]; p < u[1]; ++p)
    for (GlobalId q = v[0]; q < v[1]; ++q) {
      std::array<GlobalId, 3> low;
      low[axis] = at - 1, low[a] = p, low[b] = q;
      faces.push_back(Lattice::FaceId(lattice.CellId(low[0], low[1], low[2]), axis));
    }
  return faces;
}

/// A box of n cells of spacing h in two slabs along z: label 1 below, 2 above.
inline Lattice TwoSlabLattice(const std::array<GlobalId, 3> &n, double h) {
  std::vector<CellLabel> labels(n[0] * n[1] * n[2]);
  for (size_t c = 0; c < labels.size(); ++c)
    labels[c] = (CellLabel)(2 * (GlobalId)c / (n[0] * n[1]) < n[2] ? 1 : 2);
  return Lattice::Labeled(n, h, labels);
}

/// The slabs' materials: a soft nearly incompressible one below, a stiffer, denser one above.
inline std::vector<Material> TwoSlabMaterials() {
  Material soft, stiff;
  soft.poisson_ratio = 0.45;
  stiff.young_modulus = 5 * soft.young_modulus, stiff.poisson_ratio = 0.3, stiff.density = 2000;
  return {soft, stiff};
}

struct Evaluation {
  Vec forces = nullptr, mass = nullptr; ///< natural order
  ModelEnergy energy;
};

// Forces, energies and masses of `model` at rest positions perturbed by a tenth of h.
inline PetscErrorCode Evaluate(DistributedLattice &lattice, const ForceModel &model, double h,
                               Evaluation &result) {
  PetscFunctionBeginUser;
  PetscCall(lattice.UpdateNaturalOrder());
  Vec positions, forces;
  PetscCall(lattice.CreateParticleVector(&positions));
  PetscCall(lattice.CreateParticleVector(&forces));
  const PetscScalar *x0;
  PetscScalar *x;
  PetscCall(VecGetArrayRead(model.ReferencePositions(), &x0));
  PetscCall(VecGetArray(positions, &x));
  for (PetscInt p = 0; p < lattice.OwnedCount(); ++p)
    for (int d = 0; d < 3 && lattice.SlotUsed(p); ++d)
      x[3 * p + d] = x0[3 * p + d] + 0.1 * h * IdHash(lattice.ParticleIds()[p], d);
  PetscCall(VecRestoreArray(positions, &x));
  PetscCall(VecRestoreArrayRead(model.ReferencePositions(), &x0));
  PetscCall(model.ComputeForces(positions, forces, &result.energy));
  PetscCall(lattice.CreateNaturalVector(&result.forces));
  PetscCall(lattice.CreateNaturalVector(&result.mass));
  PetscCall(lattice.ToNatural(forces, result.forces));
  PetscCall(lattice.ToNatural(model.LumpedMass(), result.mass));
  PetscCall(VecDestroy(&positions));
  PetscCall(VecDestroy(&forces));
  PetscFunctionReturn(PETSC_SUCCESS);
}

// The largest difference of a's and b's entries, relative to a's largest.
inline PetscErrorCode Difference(Vec a, Vec b, double &relative) {
  PetscFunctionBeginUser;
  Vec difference;
  PetscReal size, largest;
  PetscCall(VecDuplicate(a, &difference));
  PetscCall(VecWAXPY(difference, -1.0, b, a));
  PetscCall(VecNorm(difference, NORM_INFINITY, &largest));
  PetscCall(VecNorm(a, NORM_INFINITY, &size));
  relative = size > 0 ? largest / size : (largest > 0 ? 1 : 0);
  PetscCall(VecDestroy(&difference));
  PetscFunctionReturn(PETSC_SUCCESS);
}

inline void Destroy(Evaluation &e) {
  VecDestroy(&e.forces);
  VecDestroy(&e.mass);
}

} // namespace mss
