// The lattice's own lowest natural frequencies: the stiffness K assembled at rest and the lumped
// mass M of a box of cells clamped at x = 0 (every particle of the x = 0 face fixed), and the
// smallest eigenvalues of M^-1/2 K M^-1/2 by a dense symmetric solve. One rank, small boxes.
// Prints "frequency_hz f" for the lowest -count modes (the cantilever frequency check compares
// the first with the tip oscillation of a dynamic run).
//   lattice_eigenfrequency -cells 20,4,4 -spacing 0.005 -E 400e3 -nu 0.4999 -density 1000 [-count 3]
#include "simulation/force_model.hpp"

#include <Eigen/Eigenvalues>

#include <cmath>
#include <vector>

using namespace mss;

static PetscErrorCode Run() {
  PetscInt cells[3] = {20, 4, 4}, count = 3, given = 3;
  PetscReal spacing = 0.005;
  Material material;
  PetscFunctionBeginUser;
  PetscCall(PetscOptionsGetIntArray(nullptr, nullptr, "-cells", cells, &given, nullptr));
  PetscCall(PetscOptionsGetInt(nullptr, nullptr, "-count", &count, nullptr));
  PetscCall(PetscOptionsGetReal(nullptr, nullptr, "-spacing", &spacing, nullptr));
  PetscCall(PetscOptionsGetReal(nullptr, nullptr, "-E", &material.young_modulus, nullptr));
  PetscCall(PetscOptionsGetReal(nullptr, nullptr, "-nu", &material.poisson_ratio, nullptr));
  PetscCall(PetscOptionsGetReal(nullptr, nullptr, "-density", &material.density, nullptr));
  PetscMPIInt size;
  PetscCallMPI(MPI_Comm_size(PETSC_COMM_WORLD, &size));
  PetscCheck(size == 1, PETSC_COMM_WORLD, PETSC_ERR_SUP, "lattice_eigenfrequency runs on one rank");

  DistributedLattice lattice;
  PetscCall(lattice.Setup(PETSC_COMM_WORLD, Lattice::Box({cells[0], cells[1], cells[2]}, spacing), 100000));
  ForceModel model;
  PetscCall(model.Setup(lattice, material, Eigen::Vector3d::Zero()));
  Mat stiffness;
  PetscCall(model.CreateStiffnessMatrix(&stiffness));
  PetscCall(model.AssembleStiffness(model.ReferencePositions(), stiffness));

  // Free coordinates: particles off the x = 0 face (one rank: local order = PETSc order).
  const PetscInt n = 3 * lattice.OwnedCount();
  std::vector<PetscInt> free;
  for (PetscInt p = 0; p < lattice.OwnedCount(); ++p)
    if (lattice.GetLattice().ParticleIndex(lattice.ParticleIds()[p])[0] != 0)
      for (int d = 0; d < 3; ++d)
        free.push_back(3 * p + d);
  std::vector<PetscInt> position(n, -1);
  for (size_t q = 0; q < free.size(); ++q)
    position[free[q]] = (PetscInt)q;
  const PetscScalar *mass;
  PetscCall(VecGetArrayRead(model.LumpedMass(), &mass));
  const Eigen::Index m = (Eigen::Index)free.size();
  Eigen::MatrixXd scaled = Eigen::MatrixXd::Zero(m, m);
  for (PetscInt row = 0; row < n; ++row) {
    if (position[row] < 0) continue;
    PetscInt entries;
    const PetscInt *columns;
    const PetscScalar *values;
    PetscCall(MatGetRow(stiffness, row, &entries, &columns, &values));
    for (PetscInt e = 0; e < entries; ++e)
      if (position[columns[e]] >= 0)
        scaled(position[row], position[columns[e]]) = values[e] / std::sqrt(mass[row] * mass[columns[e]]);
    PetscCall(MatRestoreRow(stiffness, row, &entries, &columns, &values));
  }
  PetscCall(VecRestoreArrayRead(model.LumpedMass(), &mass));
  PetscCall(MatDestroy(&stiffness));
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(0.5 * (scaled + scaled.transpose()),
                                                        Eigen::EigenvaluesOnly);
  for (PetscInt k = 0; k < count && k < m; ++k)
    PetscCall(PetscPrintf(PETSC_COMM_WORLD, "frequency_hz %.12g\n",
                          std::sqrt(std::max(0.0, solver.eigenvalues()[k])) / (2 * M_PI)));
  PetscFunctionReturn(PETSC_SUCCESS);
}

int main(int argc, char **argv) {
  PetscCall(PetscInitialize(&argc, &argv, nullptr, "lattice eigenfrequencies"));
  PetscCall(Run());
  PetscCall(PetscFinalize());
  return 0;
}
