// After each topology change of a sequence (a slit of separated faces, a removed block that cuts
// into it, a second slit across the first, a resection at the box's face), the force model set up
// on the same partition with the classification of the cells out of the change's reach taken from
// the model before the change gives the same forces and energies, bit for bit, as a model set up
// afresh; and its row batches are the same. The lattice has two materials in slabs, so that the
// interior, boundary and interface classes all change. Run under mpirun at 1, 2, 3 and 4 ranks.
#include "simulation/force_model.hpp"

#include "common/petsc_compat.hpp"
#include "topology_test_support.hpp"

#include <cstdint>
#include <memory>

using namespace mss;

namespace {

struct Change {
  const char *name;
  std::vector<GlobalId> removed_cells, separated_faces;
};

std::vector<GlobalId> Block(const Lattice &lattice, std::array<GlobalId, 3> first,
                            std::array<GlobalId, 3> last) {
  std::vector<GlobalId> cells;
  for (GlobalId k = first[2]; k < last[2]; ++k)
    for (GlobalId j = first[1]; j < last[1]; ++j)
      for (GlobalId i = first[0]; i < last[0]; ++i)
        cells.push_back(lattice.CellId(i, j, k));
  return cells;
}

// Forces and energies of `model` at reference positions perturbed by a tenth of h.
PetscErrorCode Evaluate(const DistributedLattice &lattice, const ForceModel &model, double h, Vec *forces,
                        ModelEnergy &energy) {
  PetscFunctionBeginUser;
  Vec positions;
  PetscCall(lattice.CreateParticleVector(&positions));
  PetscCall(lattice.CreateParticleVector(forces));
  const PetscScalar *x0;
  PetscScalar *x;
  PetscCall(VecGetArrayRead(model.ReferencePositions(), &x0));
  PetscCall(VecGetArray(positions, &x));
  for (PetscInt p = 0; p < lattice.OwnedCount(); ++p)
    for (int d = 0; d < 3; ++d)
      x[3 * p + d] = x0[3 * p + d] + 0.1 * h * IdHash(lattice.ParticleIds()[p], d);
  PetscCall(VecRestoreArray(positions, &x));
  PetscCall(VecRestoreArrayRead(model.ReferencePositions(), &x0));
  PetscCall(model.ComputeForces(positions, *forces, &energy));
  PetscCall(VecDestroy(&positions));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode RunTest(int &failures) {
  PetscFunctionBeginUser;
  const std::array<GlobalId, 3> n = {16, 10, 8};
  const double h = 0.005;
  Lattice lattice = TwoSlabLattice(n, h);
  const std::vector<Material> materials = TwoSlabMaterials();
  const Eigen::Vector3d gravity(0, 0, -9.81);

  auto distributed = std::make_unique<DistributedLattice>();
  PetscCall(distributed->Setup(PETSC_COMM_WORLD, lattice, 100000));
  auto model = std::make_unique<ForceModel>();
  model->KeepClassification(true);
  PetscCall(model->Setup(*distributed, materials, gravity));

  const std::vector<Change> changes = {
      {"slit x = 8 through the upper slab", {}, Slit(lattice, 0, 8, {2, 8}, {3, 8})},
      {"block removed into the slit", Block(lattice, {7, 4, 5}, {10, 7, 8}), {}},
      {"slit y = 5 across the first", {}, Slit(lattice, 1, 5, {3, 14}, {1, 6})},
      {"resection at the x = 0 face", Block(lattice, {0, 0, 0}, {3, 4, 3}),
       Slit(lattice, 2, 4, {2, 12}, {6, 9})},
  };
  failures = 0;
  for (const Change &change : changes) {
    const Lattice before = lattice;
    lattice.RemoveCells(change.removed_cells);
    lattice.SeparateFaces(change.separated_faces);
    auto next = std::make_unique<DistributedLattice>();
    PetscCall(next->Setup(PETSC_COMM_WORLD, lattice, 100000, &distributed->Partition()));
    const std::vector<bool> changed = before.CellsNearChange(change.removed_cells, change.separated_faces);
    auto reused = std::make_unique<ForceModel>();
    reused->KeepClassification(true);
    PetscCall(reused->Setup(*next, materials, gravity, ClassificationReuse{model.get(), &changed}));
    ForceModel fresh;
    PetscCall(fresh.Setup(*next, materials, gravity));

    Vec reused_forces, fresh_forces;
    ModelEnergy reused_energy, fresh_energy;
    PetscCall(Evaluate(*next, *reused, h, &reused_forces, reused_energy));
    PetscCall(Evaluate(*next, fresh, h, &fresh_forces, fresh_energy));
    PetscCall(VecAXPY(reused_forces, -1.0, fresh_forces));
    PetscReal difference, size;
    PetscCall(VecNorm(reused_forces, NORM_INFINITY, &difference));
    PetscCall(VecNorm(fresh_forces, NORM_INFINITY, &size));
    const bool same_energy =
        reused_energy.spring == fresh_energy.spring && reused_energy.volume == fresh_energy.volume;
    int same_rows = reused->RowBatchCounts() == fresh.RowBatchCounts();
    PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &same_rows, 1, MPI_INT, MPI_MIN, PETSC_COMM_WORLD));
    unsigned long reached = 0;
    for (bool near : changed)
      reached += near;
    const bool ok = difference == 0 && same_energy && same_rows && size > 0;
    PetscCall(PetscPrintf(PETSC_COMM_WORLD,
                          "%s: %lu of %lld cells reached, %lld particles; largest force difference %g "
                          "(largest force %g), energies %s, row batches %s: %s\n",
                          change.name, reached, (long long)lattice.CellCount(),
                          (long long)next->GlobalParticleCount(), (double)difference, (double)size,
                          same_energy ? "equal" : "differ", same_rows ? "equal" : "differ",
                          ok ? "ok" : "FAILED"));
    failures += !ok;
    PetscCall(VecDestroy(&reused_forces));
    PetscCall(VecDestroy(&fresh_forces));
    model = std::move(reused); // the next change reuses this one's classification
    distributed = std::move(next);
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace

int main(int argc, char **argv) {
  int failures = 1;
  PetscCall(PetscInitialize(&argc, &argv, nullptr, "classification reuse after topology changes"));
  PetscCall(RunTest(failures));
  PetscCall(PetscFinalize());
  return failures ? 1 : 0;
}
