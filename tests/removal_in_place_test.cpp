// Removals applied in place (the local cells' arrays closed up, particles without a cell dropped,
// batches edited where a removal reaches) against the same lattice set up afresh: after each
// removal of a sequence (a block through both material slabs across the ranks' boundaries, cells
// beside an earlier removal, cells near a slit), the forces, energies and lumped masses of the
// model edited in place agree within round-off with those of a model set up on the changed
// lattice, and the particles are the same. A separation after the removals is applied in place on
// the edited model as well, and so is a removal that changes the particles of a split lattice
// point (it makes particles: they take spare slots, or their point's, each from its parent).
// Compared in the natural particle order, at positions perturbed from rest by a function of each
// particle's id. Run under mpirun at 1, 2, 3 and 4 ranks.
#include "simulation/force_model.hpp"

#include "common/petsc_compat.hpp"
#include "topology_test_support.hpp"

#include <memory>

using namespace mss;

namespace {

/// The cells (i, j, k) with lo <= (i, j, k) < hi.
std::vector<GlobalId> CellBlock(const Lattice &lattice, std::array<GlobalId, 3> lo,
                                std::array<GlobalId, 3> hi) {
  std::vector<GlobalId> cells;
  for (GlobalId k = lo[2]; k < hi[2]; ++k)
    for (GlobalId j = lo[1]; j < hi[1]; ++j)
      for (GlobalId i = lo[0]; i < hi[0]; ++i)
        cells.push_back(lattice.CellId(i, j, k));
  return cells;
}

struct Change {
  const char *name;
  std::vector<GlobalId> cells, faces; ///< removed, separated
  bool makes_particles = false;       ///< a removal expected to make particles
};

// One change applied in place where it can (else the model set up anew on the same partition),
// then compared with a set-up on the changed lattice; true when they agree.
PetscErrorCode ApplyAndCompare(const Change &change, Lattice &lattice,
                               std::unique_ptr<DistributedLattice> &distributed,
                               std::unique_ptr<ForceModel> &model, bool &ok) {
  const std::vector<Material> materials = TwoSlabMaterials();
  const Eigen::Vector3d gravity(0, 0, -9.81);
  const double h = lattice.Spacing();
  PetscFunctionBeginUser;
  bool applied = true;
  size_t dropped = 0, made = 0;
  if (!change.cells.empty()) {
    Lattice::Removal removal;
    DistributedLattice::RemovalUpdate update;
    lattice.RemoveCells(change.cells);
    PetscCall(distributed->ApplyRemoval(change.cells, applied, removal, update));
    if (applied) PetscCall(model->ApplyRemoval(update));
    dropped = removal.dropped.size(), made = removal.made.size();
  } else {
    Lattice::Separation separation;
    DistributedLattice::SeparationUpdate update;
    lattice.SeparateFaces(change.faces);
    PetscCall(distributed->ApplySeparation(change.faces, applied, separation, update));
    if (applied) PetscCall(model->ApplySeparation(update));
  }
  if (!applied) {
    auto next = std::make_unique<DistributedLattice>();
    next->ReserveSpareSlots(true);
    PetscCall(next->Setup(PETSC_COMM_WORLD, lattice, 100000, &distributed->Partition()));
    distributed = std::move(next);
    model = std::make_unique<ForceModel>();
    PetscCall(model->Setup(*distributed, materials, gravity));
  }
  DistributedLattice fresh_lattice;
  fresh_lattice.ReserveSpareSlots(true);
  PetscCall(fresh_lattice.Setup(PETSC_COMM_WORLD, lattice, 100000, &distributed->Partition()));
  ForceModel fresh;
  PetscCall(fresh.Setup(fresh_lattice, materials, gravity));
  Evaluation edited, rebuilt;
  PetscCall(Evaluate(*distributed, *model, h, edited));
  PetscCall(Evaluate(fresh_lattice, fresh, h, rebuilt));
  PetscInt edited_size, rebuilt_size;
  PetscCall(VecGetSize(edited.forces, &edited_size));
  PetscCall(VecGetSize(rebuilt.forces, &rebuilt_size));
  double force = 1, mass = 1;
  if (edited_size == rebuilt_size) {
    PetscCall(Difference(rebuilt.forces, edited.forces, force));
    PetscCall(Difference(rebuilt.mass, edited.mass, mass));
  }
  const double energy =
      std::abs(edited.energy.spring + edited.energy.volume - rebuilt.energy.spring - rebuilt.energy.volume) /
      (rebuilt.energy.spring + rebuilt.energy.volume);
  const bool same_particles = distributed->GlobalParticleCount() == fresh_lattice.GlobalParticleCount() &&
                              distributed->GlobalCellCount() == fresh_lattice.GlobalCellCount() &&
                              edited_size == rebuilt_size;
  ok = same_particles && force < 1e-12 && mass < 1e-14 && energy < 1e-12 && applied &&
       (made > 0) == change.makes_particles;
  PetscCall(PetscPrintf(
      PETSC_COMM_WORLD,
      "%s: %lld cells, %lld particles (%zu dropped, %zu made), %s; against a set-up: forces "
      "%.2g, masses %.2g, energy %.2g: %s\n",
      change.name, (long long)distributed->GlobalCellCount(), (long long)distributed->GlobalParticleCount(),
      dropped, made, applied ? "in place" : "set up anew", force, mass, energy, ok ? "ok" : "FAILED"));
  Destroy(edited);
  Destroy(rebuilt);
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode RunTest(int &failures) {
  PetscFunctionBeginUser;
  const std::array<GlobalId, 3> n = {20, 10, 8};
  Lattice lattice = TwoSlabLattice(n, 0.005);
  auto distributed = std::make_unique<DistributedLattice>();
  distributed->ReserveSpareSlots(true);
  PetscCall(distributed->Setup(PETSC_COMM_WORLD, lattice, 100000));
  auto model = std::make_unique<ForceModel>();
  PetscCall(model->Setup(*distributed, TwoSlabMaterials(), Eigen::Vector3d(0, 0, -9.81)));
  const std::vector<Change> changes = {
      {"block through both slabs", CellBlock(lattice, {8, 3, 2}, {12, 7, 6}), {}},
      {"cells beside it", CellBlock(lattice, {12, 4, 3}, {13, 6, 5}), {}},
      {"a corner of the box", CellBlock(lattice, {0, 0, 0}, {2, 2, 8}), {}},
      {"slit y = 8 (z 2 to 8, x 1 to 7) after the removals", {}, Slit(lattice, 1, 8, {2, 18}, {1, 7})},
      {"cells on the slit's plane beyond its end", CellBlock(lattice, {15, 7, 1}, {17, 9, 3}), {}},
      {"cells across the slit (its particles change)", CellBlock(lattice, {3, 7, 2}, {5, 9, 4}), {}, true},
      {"the top row", CellBlock(lattice, {0, 0, 7}, {20, 10, 8}), {}},
  };
  failures = 0;
  for (const Change &change : changes) {
    bool ok = false;
    PetscCall(ApplyAndCompare(change, lattice, distributed, model, ok));
    failures += !ok;
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace

int main(int argc, char **argv) {
  int failures = 1;
  PetscCall(PetscInitialize(&argc, &argv, nullptr, "removals applied in place"));
  PetscCall(RunTest(failures));
  PetscCall(PetscFinalize());
  return failures ? 1 : 0;
}
