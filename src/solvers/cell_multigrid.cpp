// The cell multigrid: trilinear interpolation from the lattice with twice the spacing, cell-patch
// smoother, exact Galerkin coarse solve (cell_multigrid.hpp).
#include "solvers/cell_multigrid.hpp"

#include "simulation/linear_solver.hpp"
#include "solvers/cell_patch_smoother.hpp"

#include <algorithm>
#include <array>
#include <cstring>
#include <limits>

namespace mss {

namespace {

constexpr const char *smoother_name = "mss cell-patch additive Schwarz";

/// Coarse particles: the lattice particles with even coordinates, on a box of (cells / 2 + 1)^3.
struct CoarseGrid {
  std::array<GlobalId, 3> size;
  explicit CoarseGrid(const Lattice &lattice) {
    for (int d = 0; d < 3; ++d)
      size[d] = lattice.Cells()[d] / 2 + 1;
  }
  GlobalId Count() const { return size[0] * size[1] * size[2]; }
  /// Index of coarse particle (i, j, k), or -1 outside the box.
  GlobalId Index(GlobalId i, GlobalId j, GlobalId k) const {
    if (i < 0 || j < 0 || k < 0 || i >= size[0] || j >= size[1] || k >= size[2]) return -1;
    return i + size[0] * (j + size[1] * k);
  }
};

bool ParticleExists(const Lattice &lattice, GlobalId i, GlobalId j, GlobalId k) {
  return lattice.LowestAdjacentCell(i, j, k) >= 0;
}

/// Numbering of the coarse particles (global PETSc block index, -1 where none exists; a coarse
/// particle belongs to the rank owning the fine particle at its place) and, per coarse particle, a
/// bit mask of its constrained coordinates. Collective; arrays over the whole coarse box.
PetscErrorCode NumberCoarseParticles(const Lattice &lattice, const DistributedLattice &distributed,
                                     const std::vector<char> &constrained, std::vector<PetscInt> &number,
                                     std::vector<PetscInt> &constrained_mask, PetscInt *owned) {
  const CoarseGrid grid(lattice);
  std::vector<PetscInt> local_number((std::size_t)grid.Count(), -1), local_mask((std::size_t)grid.Count(), 0);
  PetscFunctionBeginUser;
  *owned = 0;
  for (PetscInt p = 0; p < distributed.OwnedCount(); ++p) {
    const std::array<GlobalId, 3> index = lattice.ParticleIndex(distributed.ParticleIds()[p]);
    if (index[0] % 2 || index[1] % 2 || index[2] % 2) continue;
    const std::size_t c = (std::size_t)grid.Index(index[0] / 2, index[1] / 2, index[2] / 2);
    local_number[c] = (*owned)++;
    for (int d = 0; d < 3; ++d)
      if (constrained[3 * p + d]) local_mask[c] |= 1 << d;
  }
  PetscInt offset = 0;
  PetscCallMPI(MPI_Exscan(owned, &offset, 1, MPIU_INT, MPI_SUM, distributed.Comm()));
  PetscMPIInt rank;
  PetscCallMPI(MPI_Comm_rank(distributed.Comm(), &rank));
  if (rank == 0) offset = 0;
  for (PetscInt &c : local_number)
    if (c >= 0) c += offset;
  number.resize(local_number.size());
  constrained_mask.resize(local_mask.size());
  PetscCheck(grid.Count() <= std::numeric_limits<PetscMPIInt>::max(), distributed.Comm(), PETSC_ERR_SUP,
             "the cell multigrid's coarse lattice is too large");
  PetscCallMPI(MPI_Allreduce(local_number.data(), number.data(), (PetscMPIInt)grid.Count(), MPIU_INT, MPI_MAX,
                             distributed.Comm()));
  PetscCallMPI(MPI_Allreduce(local_mask.data(), constrained_mask.data(), (PetscMPIInt)grid.Count(), MPIU_INT,
                             MPI_BOR, distributed.Comm()));
  PetscFunctionReturn(PETSC_SUCCESS);
}

/// P: fine coordinates x coarse coordinates, trilinear. A free fine coordinate takes the weights of
/// the existing coarse particles around it, divided by their sum, and none from constrained coarse
/// coordinates; a constrained fine coordinate takes only the coarse one at its place (weight 1).
PetscErrorCode AssembleInterpolation(const Lattice &lattice, const DistributedLattice &distributed,
                                     const std::vector<char> &constrained, Mat *interpolation) {
  std::vector<PetscInt> number, mask;
  PetscInt owned;
  const CoarseGrid grid(lattice);
  PetscFunctionBeginUser;
  PetscCall(NumberCoarseParticles(lattice, distributed, constrained, number, mask, &owned));
  PetscCall(MatCreateAIJ(distributed.Comm(), 3 * distributed.OwnedCount(), 3 * owned, PETSC_DETERMINE,
                         PETSC_DETERMINE, 8, nullptr, 8, nullptr, interpolation));
  for (PetscInt p = 0; p < distributed.OwnedCount(); ++p) {
    const std::array<GlobalId, 3> index = lattice.ParticleIndex(distributed.ParticleIds()[p]);
    struct Candidate {
      GlobalId coarse;
      double weight;
    };
    std::array<Candidate, 8> candidates;
    int count = 0;
    double total = 0;
    for (int a = 0; a < 8; ++a) {
      GlobalId c[3];
      double weight = 1;
      bool valid = true;
      for (int d = 0; d < 3; ++d) {
        const bool even = index[d] % 2 == 0, up = (a >> d) & 1;
        if (even && up) valid = false;
        c[d] = (index[d] + (up ? 1 : 0)) / 2;
        weight *= even ? 1.0 : 0.5;
      }
      if (!valid) continue;
      const GlobalId coarse = grid.Index(c[0], c[1], c[2]);
      if (coarse < 0 || number[(std::size_t)coarse] < 0) continue;
      candidates[count++] = {coarse, weight};
      total += weight;
    }
    const bool at_coarse = index[0] % 2 == 0 && index[1] % 2 == 0 && index[2] % 2 == 0;
    for (int d = 0; d < 3; ++d) {
      const PetscInt row = 3 * (distributed.OwnedOffset() + p) + d;
      if (constrained[3 * p + d]) {
        if (at_coarse && count > 0) {
          const PetscInt column = 3 * number[(std::size_t)candidates[0].coarse] + d;
          PetscCall(MatSetValue(*interpolation, row, column, 1.0, INSERT_VALUES));
        }
        continue;
      }
      for (int b = 0; b < count; ++b) {
        if (mask[(std::size_t)candidates[b].coarse] & (1 << d)) continue;
        const PetscInt column = 3 * number[(std::size_t)candidates[b].coarse] + d;
        PetscCall(MatSetValue(*interpolation, row, column, candidates[b].weight / total, INSERT_VALUES));
      }
    }
  }
  PetscCall(MatAssemblyBegin(*interpolation, MAT_FINAL_ASSEMBLY));
  PetscCall(MatAssemblyEnd(*interpolation, MAT_FINAL_ASSEMBLY));
  PetscFunctionReturn(PETSC_SUCCESS);
}

/// The smoother's state. Its patches are numbered in `coordinates`: this rank's owned and ghost
/// coordinates, global indices increasing, so that every cell's patch is whole on the rank that owns
/// the cell (ghost corners included) and the smoother is the same at every rank count.
struct Smoother {
  CellPatchSmoother patches;
  IS coordinates = nullptr;
  VecScatter scatter = nullptr; ///< global vector -> coordinates
  Vec in = nullptr, out = nullptr;
  Mat *block = nullptr; ///< the operator on coordinates x coordinates (one sequential matrix)
  KSP coarse = nullptr; ///< the coarse solver, whose factorization is kept as long as the patches
  bool rebuild = true;  ///< factor patches and coarse matrix at the next set-up
  bool reuse = true;    ///< keep them until RefreshCellMultigrid (else rebuild at every set-up)
};

/// The patches: the free corner coordinates of each local cell, and a patch of its own for each
/// owned coordinate in no cell's patch on any rank (constrained ones included).
PetscErrorCode BuildSmoother(const DistributedLattice &distributed, const std::vector<char> &constrained,
                             Smoother &smoother) {
  const PetscInt owned = 3 * distributed.OwnedCount(), local = 3 * distributed.LocalCount();
  const std::vector<PetscInt> blocks = distributed.LocalToGlobalBlocks();
  Vec flags, local_flags;
  PetscScalar *flag;
  PetscFunctionBeginUser;
  // constrained flags of the ghosts
  PetscCall(distributed.CreateParticleVector(&flags));
  PetscCall(VecGetArray(flags, &flag));
  for (PetscInt q = 0; q < owned; ++q)
    flag[q] = constrained[(std::size_t)q];
  PetscCall(VecRestoreArray(flags, &flag));
  PetscCall(VecGhostUpdateBegin(flags, INSERT_VALUES, SCATTER_FORWARD));
  PetscCall(VecGhostUpdateEnd(flags, INSERT_VALUES, SCATTER_FORWARD));
  std::vector<char> local_constrained((std::size_t)local);
  PetscCall(VecGhostGetLocalForm(flags, &local_flags));
  PetscCall(VecGetArray(local_flags, &flag));
  for (PetscInt q = 0; q < local; ++q)
    local_constrained[(std::size_t)q] = flag[q] != 0;
  // global index and place in the increasing order of every local coordinate
  std::vector<PetscInt> global((std::size_t)local), order((std::size_t)local), place((std::size_t)local);
  for (PetscInt p = 0; p < distributed.LocalCount(); ++p)
    for (int d = 0; d < 3; ++d)
      global[(std::size_t)(3 * p + d)] = 3 * blocks[(std::size_t)p] + d;
  for (PetscInt q = 0; q < local; ++q)
    order[(std::size_t)q] = q;
  std::sort(order.begin(), order.end(), [&](PetscInt a, PetscInt b) { return global[a] < global[b]; });
  std::vector<PetscInt> sorted((std::size_t)local);
  for (PetscInt r = 0; r < local; ++r)
    place[(std::size_t)order[(std::size_t)r]] = r,
    sorted[(std::size_t)r] = global[(std::size_t)order[(std::size_t)r]];
  // cell patches; how often each coordinate is in one, summed over the ranks
  std::vector<PetscInt> offsets{0}, indices;
  for (PetscInt q = 0; q < local; ++q)
    flag[q] = 0;
  const std::vector<PetscInt> &corners = distributed.Corners();
  for (PetscInt c = 0; c < distributed.LocalCellCount(); ++c) {
    const std::size_t start = indices.size();
    for (int a = 0; a < 8; ++a)
      for (int d = 0; d < 3; ++d) {
        const PetscInt q = 3 * corners[(std::size_t)(8 * c + a)] + d;
        if (local_constrained[(std::size_t)q]) continue;
        indices.push_back(place[(std::size_t)q]);
        flag[q] += 1;
      }
    if (indices.size() == start) continue;
    std::sort(indices.begin() + (std::ptrdiff_t)start, indices.end());
    offsets.push_back((PetscInt)indices.size());
  }
  PetscCall(VecRestoreArray(local_flags, &flag));
  PetscCall(VecGhostRestoreLocalForm(flags, &local_flags));
  PetscCall(VecGhostUpdateBegin(flags, ADD_VALUES, SCATTER_REVERSE));
  PetscCall(VecGhostUpdateEnd(flags, ADD_VALUES, SCATTER_REVERSE));
  const PetscScalar *count;
  PetscCall(VecGetArrayRead(flags, &count));
  for (PetscInt q = 0; q < owned; ++q)
    if (count[q] == 0) indices.push_back(place[(std::size_t)q]), offsets.push_back((PetscInt)indices.size());
  PetscCall(VecRestoreArrayRead(flags, &count));
  smoother.patches.SetPatches(std::move(offsets), std::move(indices));
  PetscCall(ISCreateGeneral(PETSC_COMM_SELF, local, sorted.data(), PETSC_COPY_VALUES, &smoother.coordinates));
  PetscCall(VecCreateSeq(PETSC_COMM_SELF, local, &smoother.in));
  PetscCall(VecDuplicate(smoother.in, &smoother.out));
  PetscCall(VecScatterCreate(flags, smoother.coordinates, smoother.in, nullptr, &smoother.scatter));
  PetscCall(VecDestroy(&flags));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode SmootherSetUp(PC pc) {
  Smoother *smoother;
  Mat operator_matrix;
  PetscBool done;
  PetscInt rows;
  const PetscInt *row_start, *columns;
  const PetscScalar *values;
  PetscFunctionBeginUser;
  PetscCall(PCShellGetContext(pc, &smoother));
  // PCMG sets up the fine smoother before the coarse solver: this decides for both
  const bool keep = smoother->reuse && !smoother->rebuild;
  PetscCall(KSPSetReusePreconditioner(smoother->coarse, keep ? PETSC_TRUE : PETSC_FALSE));
  if (keep) PetscFunctionReturn(PETSC_SUCCESS);
  smoother->rebuild = false;
  PetscCall(PCGetOperators(pc, nullptr, &operator_matrix));
  PetscCall(MatCreateSubMatrices(operator_matrix, 1, &smoother->coordinates, &smoother->coordinates,
                                 smoother->block ? MAT_REUSE_MATRIX : MAT_INITIAL_MATRIX, &smoother->block));
  const Mat block = smoother->block[0];
  PetscCall(MatGetRowIJ(block, 0, PETSC_FALSE, PETSC_FALSE, &rows, &row_start, &columns, &done));
  PetscCheck(done, PETSC_COMM_SELF, PETSC_ERR_SUP, "MatGetRowIJ failed on the cell multigrid's matrix");
  PetscCall(MatSeqAIJGetArrayRead(block, &values));
  const PetscInt singular = smoother->patches.Factor(rows, row_start, columns, values);
  PetscCall(MatSeqAIJRestoreArrayRead(block, &values));
  PetscCall(MatRestoreRowIJ(block, 0, PETSC_FALSE, PETSC_FALSE, &rows, &row_start, &columns, &done));
  PetscCheck(singular < 0, PETSC_COMM_SELF, PETSC_ERR_MAT_LU_ZRPVT,
             "the cell multigrid's smoother met a singular cell block (patch %d): choose -linear_solver gamg",
             (int)singular);
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode SmootherApply(PC pc, Vec residual, Vec result) {
  Smoother *smoother;
  const PetscScalar *r;
  PetscScalar *z;
  PetscFunctionBeginUser;
  PetscCall(PCShellGetContext(pc, &smoother));
  PetscCall(VecScatterBegin(smoother->scatter, residual, smoother->in, INSERT_VALUES, SCATTER_FORWARD));
  PetscCall(VecScatterEnd(smoother->scatter, residual, smoother->in, INSERT_VALUES, SCATTER_FORWARD));
  PetscCall(VecSet(smoother->out, 0.0));
  PetscCall(VecGetArrayRead(smoother->in, &r));
  PetscCall(VecGetArray(smoother->out, &z));
  smoother->patches.Apply(r, z);
  PetscCall(VecRestoreArray(smoother->out, &z));
  PetscCall(VecRestoreArrayRead(smoother->in, &r));
  PetscCall(VecSet(result, 0.0));
  PetscCall(VecScatterBegin(smoother->scatter, smoother->out, result, ADD_VALUES, SCATTER_REVERSE));
  PetscCall(VecScatterEnd(smoother->scatter, smoother->out, result, ADD_VALUES, SCATTER_REVERSE));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode SmootherDestroy(PC pc) {
  Smoother *smoother;
  PetscFunctionBeginUser;
  PetscCall(PCShellGetContext(pc, &smoother));
  if (smoother->block) PetscCall(MatDestroySubMatrices(1, &smoother->block));
  PetscCall(ISDestroy(&smoother->coordinates));
  PetscCall(VecScatterDestroy(&smoother->scatter));
  PetscCall(VecDestroy(&smoother->in));
  PetscCall(VecDestroy(&smoother->out));
  delete smoother;
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace

GlobalId CellMultigridCoarseCount(const Lattice &lattice) {
  const CoarseGrid grid(lattice);
  GlobalId count = 0;
  for (GlobalId k = 0; k < grid.size[2]; ++k)
    for (GlobalId j = 0; j < grid.size[1]; ++j)
      for (GlobalId i = 0; i < grid.size[0]; ++i)
        count += ParticleExists(lattice, 2 * i, 2 * j, 2 * k);
  return count;
}

PetscErrorCode SetCellMultigrid(KSP ksp, const Lattice &lattice, const DistributedLattice &distributed,
                                const std::vector<PetscInt> &constrained_rows) {
  std::vector<char> constrained(3 * (std::size_t)distributed.OwnedCount(), 0);
  PC pc, smoother_pc;
  KSP smoother, coarse;
  Mat interpolation;
  PetscFunctionBeginUser;
  char matrix_type[64];
  PetscBool type_given;
  PetscCall(PetscOptionsGetString(nullptr, "stiffness_", "-mat_type", matrix_type, sizeof(matrix_type),
                                  &type_given));
  const bool aij = !std::strcmp(matrix_type, MATAIJ) || !std::strcmp(matrix_type, MATSEQAIJ) ||
                   !std::strcmp(matrix_type, MATMPIAIJ);
  PetscCheck(
      !type_given || aij, distributed.Comm(), PETSC_ERR_USER_INPUT,
      "stiffness_mat_type %s: the cell multigrid needs an AIJ matrix; drop stiffness_mat_type or choose "
      "linear_solver direct",
      matrix_type);
  for (const PetscInt row : constrained_rows)
    constrained[(std::size_t)(row - 3 * distributed.OwnedOffset())] = 1;
  PetscCall(KSPSetType(ksp, KSPCG));
  PetscCall(KSPSetTolerances(ksp, 1e-8, PETSC_DEFAULT, PETSC_DEFAULT, 2000));
  PetscCall(KSPGetPC(ksp, &pc));
  PetscCall(PCSetType(pc, PCMG));
  PetscCall(PCMGSetLevels(pc, 2, nullptr));
  PetscCall(PCMGSetType(pc, PC_MG_MULTIPLICATIVE));
  PetscCall(PCMGSetGalerkin(pc, PC_MG_GALERKIN_BOTH));
  PetscCall(AssembleInterpolation(lattice, distributed, constrained, &interpolation));
  PetscCall(PCMGSetInterpolation(pc, 1, interpolation));
  PetscCall(MatDestroy(&interpolation));

  PetscCall(PCMGGetSmoother(pc, 1, &smoother));
  PetscCall(KSPSetType(smoother, KSPCHEBYSHEV));
  PetscCall(KSPChebyshevEstEigSet(smoother, 0, 0.1, 0, 1.1));
  PetscCall(KSPSetTolerances(smoother, PETSC_DEFAULT, PETSC_DEFAULT, PETSC_DEFAULT, 2));
  PetscCall(KSPGetPC(smoother, &smoother_pc));
  PetscCall(PCSetType(smoother_pc, PCSHELL));
  auto *state = new Smoother;
  PetscCall(BuildSmoother(distributed, constrained, *state));
  PetscCall(PCShellSetContext(smoother_pc, state));
  PetscCall(PCShellSetSetUp(smoother_pc, SmootherSetUp));
  PetscCall(PCShellSetApply(smoother_pc, SmootherApply));
  PetscCall(PCShellSetDestroy(smoother_pc, SmootherDestroy));
  PetscCall(PCShellSetName(smoother_pc, smoother_name));

  PetscCall(PCMGGetCoarseSolve(pc, &coarse));
  PetscCall(SetDirectSolver(coarse, true));
  state->coarse = coarse;
  PetscBool reuse = PETSC_TRUE;
  PetscCall(PetscOptionsGetBool(nullptr, nullptr, "-cell_multigrid_reuse", &reuse, nullptr));
  state->reuse = reuse;
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode RefreshCellMultigrid(KSP ksp) {
  PC pc, smoother_pc;
  KSP smoother;
  PetscBool multigrid, shell;
  PetscInt levels;
  const char *name;
  PetscFunctionBeginUser;
  PetscCall(KSPGetPC(ksp, &pc));
  PetscCall(PetscObjectTypeCompare((PetscObject)pc, PCMG, &multigrid));
  if (!multigrid) PetscFunctionReturn(PETSC_SUCCESS);
  PetscCall(PCMGGetLevels(pc, &levels));
  if (levels != 2) PetscFunctionReturn(PETSC_SUCCESS);
  PetscCall(PCMGGetSmoother(pc, 1, &smoother));
  PetscCall(KSPGetPC(smoother, &smoother_pc));
  PetscCall(PetscObjectTypeCompare((PetscObject)smoother_pc, PCSHELL, &shell));
  if (!shell) PetscFunctionReturn(PETSC_SUCCESS);
  PetscCall(PCShellGetName(smoother_pc, &name));
  if (!name || std::strcmp(name, smoother_name)) PetscFunctionReturn(PETSC_SUCCESS);
  Smoother *state;
  PetscCall(PCShellGetContext(smoother_pc, &state));
  state->rebuild = true;
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
