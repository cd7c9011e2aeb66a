// Force-evaluation micro-benchmark: ForceModel::ComputeForces (springs and volume correction,
// ghost exchange included) on an n^3-cell box, repeated; prints the fastest, median and slowest
// of the repetitions in ns per particle. The fastest repetition is the figure to compare across
// builds on a shared machine (other tenants only ever slow a repetition down).
//   build-native/mss-force-benchmark -cells 39 -repetitions 200 [-nu 0.4999] [-labels one|inclusion|layers]
// -labels inclusion: a sphere of radius n/4 cells at the centre has a second material (10 E);
// layers: the upper half in z has it; one (default): every cell the same material.
#include "simulation/force_model.hpp"

#include <algorithm>
#include <array>
#include <string>
#include <vector>

using namespace mss;

static PetscErrorCode Run() {
  PetscInt cells = 39, repetitions = 200;
  PetscReal nu = 0.4999;
  PetscFunctionBeginUser;
  PetscCall(PetscOptionsGetInt(nullptr, nullptr, "-cells", &cells, nullptr));
  PetscCall(PetscOptionsGetInt(nullptr, nullptr, "-repetitions", &repetitions, nullptr));
  PetscCall(PetscOptionsGetReal(nullptr, nullptr, "-nu", &nu, nullptr));
  PetscCheck(cells >= 1 && repetitions >= 1, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
             "-cells and -repetitions must be at least 1");
  char labels_kind[32] = "one";
  PetscCall(PetscOptionsGetString(nullptr, nullptr, "-labels", labels_kind, sizeof(labels_kind), nullptr));
  const std::string kind = labels_kind;
  PetscCheck(kind == "one" || kind == "inclusion" || kind == "layers", PETSC_COMM_WORLD,
             PETSC_ERR_ARG_OUTOFRANGE, "-labels must be one, inclusion or layers");
  Lattice lattice = Lattice::Shape(LatticeShape::box, {cells, cells, cells}, 0.001);
  if (kind != "one") {
    std::vector<CellLabel> labels(lattice.BoxCellCount(), 1);
    for (GlobalId k = 0; k < cells; ++k)
      for (GlobalId j = 0; j < cells; ++j)
        for (GlobalId i = 0; i < cells; ++i) {
          const double x = i + 0.5 - 0.5 * cells, y = j + 0.5 - 0.5 * cells, z = k + 0.5 - 0.5 * cells;
          const bool second = kind == "layers" ? z > 0 : x * x + y * y + z * z <= cells * cells / 16.0;
          labels[lattice.CellId(i, j, k)] = second ? 2 : 1;
        }
    lattice = Lattice::Labeled({cells, cells, cells}, 0.001, std::move(labels));
  }
  DistributedLattice distributed;
  PetscCall(distributed.Setup(PETSC_COMM_WORLD, lattice, 100000));
  Material material;
  material.poisson_ratio = nu;
  std::vector<Material> materials(lattice.Labels().size(), material);
  if (materials.size() > 1) materials[1].young_modulus = 10 * material.young_modulus;
  ForceModel model;
  PetscCall(model.Setup(distributed, materials, Eigen::Vector3d::Zero()));
  Vec positions, forces;
  PetscCall(distributed.CreateParticleVector(&positions));
  PetscCall(distributed.CreateParticleVector(&forces));
  PetscCall(VecCopy(model.ReferencePositions(), positions));
  PetscCall(VecScale(positions, 1.001)); // a stretched state: every spring and volume term acts
  std::vector<double> seconds(repetitions);
  double fastest_local = 1e300; // this rank's own fastest evaluation, for the load balance
  for (PetscInt r = 0; r < repetitions; ++r) {
    PetscCallMPI(MPI_Barrier(PETSC_COMM_WORLD));
    const double start = MPI_Wtime();
    PetscCall(model.ComputeForces(positions, forces, nullptr));
    double elapsed = MPI_Wtime() - start;
    fastest_local = std::min(fastest_local, elapsed);
    PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &elapsed, 1, MPI_DOUBLE, MPI_MAX, PETSC_COMM_WORLD));
    seconds[r] = elapsed;
  }
  std::sort(seconds.begin(), seconds.end());
  const std::array<size_t, 3> rows = model.RowBatchCounts();
  unsigned long counts[5] = {rows[0], rows[1], rows[2], (unsigned long)distributed.LocalCellCount(),
                             (unsigned long)model.CellsInRowBatches()};
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, counts, 5, MPI_UNSIGNED_LONG, MPI_SUM, PETSC_COMM_WORLD));
  PetscCall(PetscPrintf(PETSC_COMM_WORLD,
                        "materials %s: cells in contiguous row batches: %.1f %% (interior %lu, boundary %lu, "
                        "interface %lu rows)\n",
                        labels_kind, 100.0 * counts[4] / counts[3], counts[0], counts[1], counts[2]));
  PetscCall(PetscSynchronizedPrintf(
      PETSC_COMM_WORLD,
      "  rank: %" PetscInt_FMT " cells, %" PetscInt_FMT " owned and %" PetscInt_FMT
      " ghost particles, rows %zu interior %zu boundary, fastest %.2f ms\n",
      distributed.LocalCellCount(), distributed.OwnedCount(),
      distributed.LocalCount() - distributed.OwnedCount(), rows[0], rows[1], fastest_local * 1e3));
  PetscCall(PetscSynchronizedFlush(PETSC_COMM_WORLD, PETSC_STDOUT));
  const double particles = (double)distributed.GlobalParticleCount();
  PetscMPIInt size;
  PetscCallMPI(MPI_Comm_size(PETSC_COMM_WORLD, &size));
  PetscCall(PetscPrintf(PETSC_COMM_WORLD,
                        "force evaluation, %" PetscInt_FMT "^3 cells, %.0f particles, %d rank(s), nu = %g: "
                        "fastest %.2f, median %.2f, slowest %.2f ns per particle (x ranks: %.2f)\n",
                        cells, particles, (int)size, (double)nu, seconds.front() / particles * 1e9,
                        seconds[repetitions / 2] / particles * 1e9, seconds.back() / particles * 1e9,
                        seconds.front() / particles * 1e9 * size));
  PetscCall(VecDestroy(&positions));
  PetscCall(VecDestroy(&forces));
  PetscFunctionReturn(PETSC_SUCCESS);
}

int main(int argc, char **argv) {
  PetscCall(PetscInitialize(&argc, &argv, nullptr, "force-evaluation benchmark"));
  PetscCall(Run());
  PetscCall(PetscFinalize());
  return 0;
}
