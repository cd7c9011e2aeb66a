// Separations applied in place (spare particle slots, batches edited where a separation reaches)
// against the same lattice set up afresh: after each separation of a sequence (slits through
// both material slabs, across the ranks' boundaries, one meeting another), the forces, energies
// and lumped masses of the model edited in place equal, bit for bit, those of a model set up on
// the separated lattice with spare slots (the layout a restart builds), and agree within
// round-off with a model without spare slots (the plain layout). Compared in the natural
// particle order, at positions perturbed from rest by a function of each particle's id. Run
// under mpirun at 1, 2, 3 and 4 ranks.
#include "simulation/force_model.hpp"

#include "common/petsc_compat.hpp"
#include "topology_test_support.hpp"

#include <cstdint>
#include <memory>

using namespace mss;

namespace {

PetscErrorCode RunTest(int &failures) {
  PetscFunctionBeginUser;
  const std::array<GlobalId, 3> n = {20, 10, 8}; // rows of 20 cells: the last batch of a row shifted back
  const double h = 0.005;
  Lattice lattice = TwoSlabLattice(n, h);
  const std::vector<Material> materials = TwoSlabMaterials();
  const Eigen::Vector3d gravity(0, 0, -9.81);

  auto distributed = std::make_unique<DistributedLattice>();
  distributed->ReserveSpareSlots(true);
  PetscCall(distributed->Setup(PETSC_COMM_WORLD, lattice, 100000));
  auto model = std::make_unique<ForceModel>();
  PetscCall(model->Setup(*distributed, materials, gravity));

  // the x = 14 slit reaches cells that the x = 11 slit moved out of their row batch already, and
  // whose row's last batch (shifted back over them) must then leave as well
  const std::vector<std::pair<const char *, std::vector<GlobalId>>> separations = {
      {"slit x = 11 through both slabs", Slit(lattice, 0, 11, {2, 8}, {1, 7})},
      {"slit x = 14 beside it", Slit(lattice, 0, 14, {3, 7}, {2, 6})},
      {"slit y = 5 meeting both", Slit(lattice, 1, 5, {3, 18}, {1, 6})},
      {"slit z = 4 between the slabs", Slit(lattice, 2, 4, {1, 19}, {2, 9})},
      {"slit x = 17 to the box's faces", Slit(lattice, 0, 17, {0, 10}, {0, 8})},
  };
  failures = 0;
  for (const auto &separation : separations) {
    Lattice::Separation found;
    DistributedLattice::SeparationUpdate update;
    bool applied;
    lattice.SeparateFaces(separation.second);
    PetscCall(distributed->ApplySeparation(separation.second, applied, found, update));
    if (applied)
      PetscCall(model->ApplySeparation(update));
    else { // a rank's spare slots are used up: set up anew (with room for twice its split particles)
      auto next = std::make_unique<DistributedLattice>();
      next->ReserveSpareSlots(true);
      PetscCall(next->Setup(PETSC_COMM_WORLD, lattice, 100000, &distributed->Partition()));
      distributed = std::move(next);
      model = std::make_unique<ForceModel>();
      PetscCall(model->Setup(*distributed, materials, gravity));
    }
    DistributedLattice fresh_lattice, plain_lattice;
    fresh_lattice.ReserveSpareSlots(true);
    PetscCall(fresh_lattice.Setup(PETSC_COMM_WORLD, lattice, 100000, &distributed->Partition()));
    PetscCall(plain_lattice.Setup(PETSC_COMM_WORLD, lattice, 100000, &distributed->Partition()));
    ForceModel fresh, plain;
    PetscCall(fresh.Setup(fresh_lattice, materials, gravity));
    PetscCall(plain.Setup(plain_lattice, materials, gravity));
    Evaluation edited, rebuilt, reference;
    PetscCall(Evaluate(*distributed, *model, h, edited));
    PetscCall(Evaluate(fresh_lattice, fresh, h, rebuilt));
    PetscCall(Evaluate(plain_lattice, plain, h, reference));
    double force_fresh = 1, mass_fresh = 1, force_plain = 1, mass_plain = 1;
    PetscCall(Difference(rebuilt.forces, edited.forces, force_fresh));
    PetscCall(Difference(rebuilt.mass, edited.mass, mass_fresh));
    PetscCall(Difference(reference.forces, edited.forces, force_plain));
    PetscCall(Difference(reference.mass, edited.mass, mass_plain));
    const bool same_energy =
        edited.energy.spring == rebuilt.energy.spring && edited.energy.volume == rebuilt.energy.volume;
    const double energy_plain = std::abs(edited.energy.spring + edited.energy.volume -
                                         reference.energy.spring - reference.energy.volume) /
                                (reference.energy.spring + reference.energy.volume);
    const bool ok = !found.particles.empty() && force_fresh == 0 && mass_fresh == 0 && same_energy &&
                    force_plain < 1e-12 && mass_plain < 1e-14 && energy_plain < 1e-12;
    PetscCall(PetscPrintf(
        PETSC_COMM_WORLD,
        "%s: %zu faces, %zu new particles, %lld in all, %s; against a set-up with spare slots: "
        "forces %g, masses %g, energies %s; without: forces %.2g, masses %.2g, energy %.2g: "
        "%s\n",
        separation.first, found.faces.size(), found.particles.size(),
        (long long)distributed->GlobalParticleCount(),
        applied ? "in place" : "no spare slot left: set up anew", force_fresh, mass_fresh,
        same_energy ? "equal" : "differ", force_plain, mass_plain, energy_plain, ok ? "ok" : "FAILED"));
    failures += !ok;
    for (Evaluation *e : {&edited, &rebuilt, &reference})
      Destroy(*e);
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace

int main(int argc, char **argv) {
  int failures = 1;
  PetscCall(PetscInitialize(&argc, &argv, nullptr, "separations applied in place"));
  PetscCall(RunTest(failures));
  PetscCall(PetscFinalize());
  return failures ? 1 : 0;
}
