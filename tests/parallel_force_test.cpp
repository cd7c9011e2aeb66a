// The global force vector, energy and stiffness action for one randomly perturbed state,
// computed on the METIS-partitioned lattice at any rank count, equal a serial loop over all
// cells (relative difference below 1e-12). Run under mpirun at 1, 2, 3 and 4 ranks. With -labels,
// the cells carry three materials (different E, nu on both sides of 1/4, density) in slabs and a
// block, so that every cell class (interior, boundary, interface) and every row kind is exercised
// against the serial loop of each cell with its own material.
#include "model/gravity_element.hpp"
#include "model/spring_element.hpp"
#include "model/volume_element.hpp"
#include "simulation/force_model.hpp"

#include "common/petsc_compat.hpp"

#include <algorithm>
#include <array>
#include <cstring>

using namespace mss;

// Deterministic perturbation in [-1, 1] from the natural particle id (splitmix64).
static double Hash(GlobalId id, int component, std::uint64_t salt) {
  std::uint64_t z = (std::uint64_t)id * 3 + component + salt * 0x9E3779B97F4A7C15ull;
  z += 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return 2.0 * (double)(z >> 11) / 9007199254740992.0 - 1.0;
}

static PetscErrorCode FillFromIds(const DistributedLattice &lattice, Vec reference, Vec result,
                                  double amplitude, std::uint64_t salt) {
  PetscFunctionBeginUser;
  const PetscScalar *x0;
  PetscScalar *x;
  PetscCall(VecGetArrayRead(reference, &x0));
  PetscCall(VecGetArray(result, &x));
  for (PetscInt p = 0; p < lattice.OwnedCount(); ++p)
    for (int d = 0; d < 3; ++d)
      x[3 * p + d] = x0[3 * p + d] + amplitude * Hash(lattice.ParticleIds()[p], d, salt);
  PetscCall(VecRestoreArray(result, &x));
  PetscCall(VecRestoreArrayRead(reference, &x0));
  PetscFunctionReturn(PETSC_SUCCESS);
}

static PetscErrorCode RunTest(int &failures) {
  PetscFunctionBeginUser;
  char shape_name[64] = "box";
  PetscInt cells[3] = {6, 5, 4}, count = 3, max_blocks = 100000;
  PetscReal nu = 0.4999, spacing = 0.01;
  PetscCall(PetscOptionsGetString(nullptr, nullptr, "-shape", shape_name, sizeof(shape_name), nullptr));
  PetscCall(PetscOptionsGetIntArray(nullptr, nullptr, "-cells", cells, &count, nullptr));
  PetscCall(PetscOptionsGetInt(nullptr, nullptr, "-max_blocks", &max_blocks, nullptr));
  PetscCall(PetscOptionsGetReal(nullptr, nullptr, "-nu", &nu, nullptr));
  PetscBool with_labels = PETSC_FALSE;
  PetscCall(PetscOptionsGetBool(nullptr, nullptr, "-labels", &with_labels, nullptr));
  const LatticeShape shape = !std::strcmp(shape_name, "sphere") ? LatticeShape::sphere : LatticeShape::box;
  Lattice lattice = Lattice::Shape(shape, {cells[0], cells[1], cells[2]}, spacing);
  if (with_labels) { // slabs along z of labels 2 and 5, a block of label 9 inside
    std::vector<CellLabel> labels(lattice.BoxCellCount(), 0);
    for (GlobalId k = 0; k < cells[2]; ++k)
      for (GlobalId j = 0; j < cells[1]; ++j)
        for (GlobalId i = 0; i < cells[0]; ++i) {
          if (!lattice.CellExists(i, j, k)) continue;
          const bool block = i >= cells[0] / 3 && i < cells[0] / 3 + 3 && j >= 1 && j < 4 && k >= 1 && k < 3;
          labels[lattice.CellId(i, j, k)] = block ? 9 : (2 * k < cells[2] ? 2 : 5);
        }
    lattice = Lattice::Labeled({cells[0], cells[1], cells[2]}, spacing, std::move(labels));
  }

  DistributedLattice distributed;
  PetscCall(distributed.Setup(PETSC_COMM_WORLD, lattice, max_blocks));
  const PartitionQuality &quality = distributed.Quality();
  PetscCall(PetscPrintf(PETSC_COMM_WORLD,
                        "%s: %" PetscInt64_FMT " cells, %" PetscInt64_FMT
                        " particles, %d ranks, block %d, cells/rank max %" PetscInt64_FMT
                        " mean %.1f, ghosts/rank max %" PetscInt64_FMT " mean %.1f\n",
                        shape_name, (PetscInt64)distributed.GlobalCellCount(),
                        (PetscInt64)distributed.GlobalParticleCount(), (int)quality.ranks, quality.block_edge,
                        (PetscInt64)quality.cells_max, quality.cells_mean, (PetscInt64)quality.ghosts_max,
                        quality.ghosts_mean));

  Material material;
  material.poisson_ratio = nu;
  std::vector<Material> materials(lattice.Labels().size(), material);
  if (with_labels) {
    materials.at(1).young_modulus = 7 * material.young_modulus, materials.at(1).density = 3000;
    materials.at(2).poisson_ratio = 0.2, materials.at(2).young_modulus = 0.4 * material.young_modulus;
  }
  ForceModel model;
  const Eigen::Vector3d gravity(0.3, -1.0, -9.81);
  PetscCall(model.Setup(distributed, materials, gravity));
  // The contiguous row layout of the force kernel must be exercised where asked (-row_batches).
  PetscBool require_rows = PETSC_FALSE;
  PetscCall(PetscOptionsGetBool(nullptr, nullptr, "-row_batches", &require_rows, nullptr));
  const std::array<size_t, 3> local_rows = model.RowBatchCounts();
  unsigned long rows[3] = {local_rows[0], local_rows[1], local_rows[2]};
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, rows, 3, MPI_UNSIGNED_LONG, MPI_SUM, PETSC_COMM_WORLD));
  PetscCall(PetscPrintf(PETSC_COMM_WORLD, "row batches: %lu interior, %lu boundary, %lu interface\n", rows[0],
                        rows[1], rows[2]));
  const int missing_rows = require_rows && (rows[0] == 0 || rows[1] == 0 || (with_labels && rows[2] == 0));
  Vec positions, forces, direction, product, natural_forces, natural_product, natural_positions,
      natural_direction;
  PetscCall(distributed.CreateParticleVector(&positions));
  PetscCall(distributed.CreateParticleVector(&forces));
  PetscCall(distributed.CreateParticleVector(&direction));
  PetscCall(distributed.CreateParticleVector(&product));
  PetscCall(FillFromIds(distributed, model.ReferencePositions(), positions, 0.1 * spacing, 1));
  PetscCall(VecSet(direction, 0.0));
  Vec zero;
  PetscCall(VecDuplicate(direction, &zero));
  PetscCall(VecSet(zero, 0.0));
  PetscCall(FillFromIds(distributed, zero, direction, 1.0, 2));
  ModelEnergy energy;
  PetscCall(model.ComputeForces(positions, forces, &energy));
  Mat stiffness;
  PetscCall(model.CreateStiffnessMatrix(&stiffness));
  PetscCall(model.AssembleStiffness(positions, stiffness));
  PetscCall(MatMult(stiffness, direction, product));

  Vec *naturals[4] = {&natural_positions, &natural_forces, &natural_product, &natural_direction};
  Vec sources[4] = {positions, forces, product, direction};
  Vec gathered[4];
  for (int v = 0; v < 4; ++v) {
    PetscCall(distributed.CreateNaturalVector(naturals[v]));
    PetscCall(distributed.ToNatural(sources[v], *naturals[v]));
    VecScatter to_zero;
    PetscCall(VecScatterCreateToZero(*naturals[v], &to_zero, &gathered[v]));
    PetscCall(VecScatterBegin(to_zero, *naturals[v], gathered[v], INSERT_VALUES, SCATTER_FORWARD));
    PetscCall(VecScatterEnd(to_zero, *naturals[v], gathered[v], INSERT_VALUES, SCATTER_FORWARD));
    PetscCall(VecScatterDestroy(&to_zero));
  }

  PetscMPIInt rank;
  PetscCallMPI(MPI_Comm_rank(PETSC_COMM_WORLD, &rank));
  failures = 0;
  if (rank == 0) {
    // Serial reference: every existing particle in natural order, every cell in one loop.
    std::vector<GlobalId> ids;
    const auto &n = lattice.Cells();
    for (GlobalId k = 0; k <= n[2]; ++k)
      for (GlobalId j = 0; j <= n[1]; ++j)
        for (GlobalId i = 0; i <= n[0]; ++i)
          if (lattice.LowestAdjacentCell(i, j, k) >= 0) ids.push_back(lattice.ParticleId(i, j, k));
    PetscInt gathered_size;
    PetscCall(VecGetSize(gathered[0], &gathered_size));
    if ((GlobalId)ids.size() * 3 != gathered_size) {
      ++failures;
      PetscCall(PetscPrintf(PETSC_COMM_SELF, "FAIL particle count %zu vs %d\n", ids.size(),
                            (int)gathered_size / 3));
    } else {
      const PetscScalar *x, *f, *kv, *v;
      PetscCall(VecGetArrayRead(gathered[0], &x));
      PetscCall(VecGetArrayRead(gathered[1], &f));
      PetscCall(VecGetArrayRead(gathered[2], &kv));
      PetscCall(VecGetArrayRead(gathered[3], &v));
      std::vector<double> reference_force(ids.size() * 3, 0.0), reference_product(ids.size() * 3, 0.0);
      double reference_energy = 0;
      std::vector<ElementConstants> material_constants;
      for (const Material &m : materials)
        material_constants.push_back(ComputeElementConstants(m, spacing));
      for (GlobalId k = 0; k < n[2]; ++k)
        for (GlobalId j = 0; j < n[1]; ++j)
          for (GlobalId i = 0; i < n[0]; ++i) {
            if (!lattice.CellExists(i, j, k)) continue;
            const CellLabel label = lattice.Label(i, j, k);
            const ElementConstants &constants = material_constants.at(
                std::lower_bound(lattice.Labels().begin(), lattice.Labels().end(), label) -
                lattice.Labels().begin());
            size_t slot[8];
            ElementVectors element, element_forces = ElementVectors::Zero();
            Eigen::Matrix<double, 24, 1> element_direction;
            for (int a = 0; a < 8; ++a) {
              const GlobalId id = lattice.ParticleId(i + (a & 1), j + ((a >> 1) & 1), k + (a >> 2));
              slot[a] = std::lower_bound(ids.begin(), ids.end(), id) - ids.begin();
              for (int d = 0; d < 3; ++d) {
                element(d, a) = x[3 * slot[a] + d];
                element_direction(3 * a + d) = v[3 * slot[a] + d];
              }
            }
            reference_energy += AddSpringElementForces(constants, element, element_forces);
            reference_energy += AddVolumeElementForces(constants, element, element_forces);
            reference_energy += AddGravityElementForces(constants, gravity, element, element_forces);
            ElementHessian hessian = ElementHessian::Zero();
            AddSpringElementHessian(constants, element, hessian);
            AddVolumeElementHessian(constants, element, hessian);
            const Eigen::Matrix<double, 24, 1> element_product = hessian * element_direction;
            for (int a = 0; a < 8; ++a)
              for (int d = 0; d < 3; ++d) {
                reference_force[3 * slot[a] + d] += element_forces(d, a);
                reference_product[3 * slot[a] + d] += element_product(3 * a + d);
              }
          }
      double force_difference = 0, force_scale = 0, product_difference = 0, product_scale = 0;
      for (size_t q = 0; q < reference_force.size(); ++q) {
        force_difference = std::max(force_difference, std::abs(f[q] - reference_force[q]));
        force_scale = std::max(force_scale, std::abs(reference_force[q]));
        product_difference = std::max(product_difference, std::abs(kv[q] - reference_product[q]));
        product_scale = std::max(product_scale, std::abs(reference_product[q]));
      }
      const double energy_difference =
          std::abs(energy.Potential() - reference_energy) / std::abs(reference_energy);
      const double relative_force = force_difference / force_scale,
                   relative_product = product_difference / product_scale;
      PetscCall(PetscPrintf(
          PETSC_COMM_SELF,
          "relative difference to the serial loop: forces %.2e, stiffness action %.2e, energy %.2e\n",
          relative_force, relative_product, energy_difference));
      failures += !(relative_force < 1e-12) + !(relative_product < 1e-12) + !(energy_difference < 1e-12);
      PetscCall(VecRestoreArrayRead(gathered[0], &x));
      PetscCall(VecRestoreArrayRead(gathered[1], &f));
      PetscCall(VecRestoreArrayRead(gathered[2], &kv));
      PetscCall(VecRestoreArrayRead(gathered[3], &v));
    }
    PetscCall(PetscPrintf(PETSC_COMM_SELF, "%s\n", failures ? "FAILED" : "PASSED"));
  }
  PetscCallMPI(MPI_Bcast(&failures, 1, MPI_INT, 0, PETSC_COMM_WORLD));
  if (missing_rows) {
    ++failures;
    PetscCall(PetscPrintf(PETSC_COMM_WORLD, "FAIL: -row_batches given but a row batch kind is missing\n"));
  }
  for (int v = 0; v < 4; ++v) {
    PetscCall(VecDestroy(naturals[v]));
    PetscCall(VecDestroy(&gathered[v]));
  }
  PetscCall(MatDestroy(&stiffness));
  PetscCall(VecDestroy(&zero));
  PetscCall(VecDestroy(&positions));
  PetscCall(VecDestroy(&forces));
  PetscCall(VecDestroy(&direction));
  PetscCall(VecDestroy(&product));
  PetscFunctionReturn(PETSC_SUCCESS);
}

int main(int argc, char **argv) {
  int failures = 1;
  PetscCall(PetscInitialize(&argc, &argv, nullptr, "parallel force consistency test"));
  PetscCall(RunTest(failures));
  PetscCall(PetscFinalize());
  return failures ? 1 : 0;
}
