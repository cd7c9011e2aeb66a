// Why the linear iterations at nu = 0.4999 grow with the lattice, measured: the volume term of
// the hybrid model is one constraint per cell on the 8 corner particles, the structure of the
// Q1-P0 mixed element (per-cell pressure, trilinear displacement). Its Jacobian is
//   J = A + k B^T B,  A = spring Hessian + shift M,  B = dV_c / dx (one row per cell),
// exactly (printed). J u = r is equivalent to the saddle-point system [A B^T; B -I/k] [u; p] =
// [r; 0]; a block (Schur-complement) preconditioner for it is pressure-robust only when the
// Schur complement S = I/k + B A^-1 B^T is spectrally equivalent to a diagonal (pressure mass)
// matrix, which needs a uniform inf-sup constant; Q1-P0's decays like h. This program solves
// one generalized-alpha-like system (shift = 4 / dt^2; -dt 0.01 s by default, -dt 0 for the static
// stiffness alone; bonded plates at z = 0 and z = n) on an n^3 box with
//   1. CG + GAMG on J (what mss uses),
//   2. GMRES + the block preconditioner y = A^-1 r, p = S_p^-1 B y, z = A^-1 (r - B^T p) with
//      S_p = (1/k + V0/mu) I, A^-1 one GAMG V-cycle (-inner_pc_type lu for exact solves),
// and prints the iterations to a relative residual of 1e-8. Asserts nothing.
//   build-native/mss-pressure-schur-study -n 16 [-nu 0.4999] [-dt 0] [-inner_pc_type lu] [-macro_cells]
//                                         [-patch_smoother] [-saddle] [-two_level]
// -two_level (n even) makes solver 1 CG + the cell multigrid of mss (solvers/cell_multigrid.hpp:
// cell-patch Schwarz smoother, trilinear interpolation, exact coarse solve; its options with the
// prefix plain_, e.g. -plain_mg_levels_ksp_max_it 4); with -patch_smoother as well its smoother is
// replaced by the multiplicative PCASM one (GMRES outside).
// -dump_dense FILE (one rank, small n) writes, as raw doubles, J (column j = J e_j), the solver-1
// preconditioner applied to every unit vector, B^T (column j = B e_j) and per particle its global
// block and lattice indices, for runs/benchmarks/preconditioned_modes.py (the eigenmodes of the
// preconditioned operator: how the line patches and harmonic centres of the cell multigrid were
// found).
// -vanka (one rank, n even) also solves [A B^T; B -I/k] [u; p] = [r; 0] with a monolithic two-level
// method (Vanka smoother: each cell's corners and its pressure; interpolation diag(P, P_p); prefix
// vanka_), the standard robust approach for saddle points: measured 27 / 87 FGMRES iterations at
// n = 8 / 16 (dt = 0.01), not robust here.
// -macro_cells (n even) replaces the per-cell constraint rows by their sums over 2x2x2 macro-cells
// (B_m = P B, the volume of each macro-cell; J_m = A + k B_m^T B_m): the Q1 displacement with a
// pressure constant per macro-cell, the inf-sup-stable variant a change of the model would give.
// -patch_smoother puts multiplicative Schwarz over the free corner coordinates of each cell (exact
// patch solves) on GAMG's finest level in solver 1, with GMRES outside: the patches whose local
// kernels of B span ker B (runs/benchmarks/volume_constraint_kernel.py).
// -saddle also solves [A B^T; B -I/k] [u; p] = [r; 0] with FGMRES + PCFIELDSPLIT (prefix saddle_),
// and J u = r with FGMRES preconditioned by the displacement part of that PC (prefix condensed_);
// the least-squares commutator runs of docs/performance.md used
//   -saddle_pc_fieldsplit_type schur -saddle_pc_fieldsplit_schur_precondition self
//   -saddle_pc_fieldsplit_schur_fact_type upper (full for the condensed solve)
//   -saddle_fieldsplit_1_ksp_type preonly -saddle_fieldsplit_1_pc_type lsc
//   -saddle_fieldsplit_1_lsc_ksp_type cg -saddle_fieldsplit_1_lsc_ksp_rtol 1e-2
//   -saddle_fieldsplit_1_lsc_pc_type gamg -saddle_fieldsplit_0_ksp_type preonly
//   -saddle_fieldsplit_0_pc_type lu|gamg [-saddle_fieldsplit_0_mg_levels_ksp_max_it 4]
#include "model/volume_element.hpp"
#include "simulation/force_model.hpp"
#include "solvers/cell_multigrid.hpp"

#include <petscksp.h>

#include <algorithm>
#include <cstdio>
#include <vector>

using namespace mss;

namespace {

struct BlockPreconditioner {
  Mat volume_gradient = nullptr; ///< B
  Vec schur_inverse = nullptr;   ///< S_p^-1 (diagonal)
  KSP inner = nullptr;           ///< applies A^-1
  Vec first = nullptr, corrected = nullptr, pressure = nullptr;
};

PetscErrorCode ApplyBlockPreconditioner(PC pc, Vec residual, Vec result) {
  BlockPreconditioner *block;
  PetscFunctionBeginUser;
  PetscCall(PCShellGetContext(pc, &block));
  PetscCall(KSPSolve(block->inner, residual, block->first));
  PetscCall(MatMult(block->volume_gradient, block->first, block->pressure));
  PetscCall(VecPointwiseMult(block->pressure, block->pressure, block->schur_inverse));
  PetscCall(MatMultTranspose(block->volume_gradient, block->pressure, block->corrected));
  PetscCall(VecAYPX(block->corrected, -1.0, residual));
  PetscCall(KSPSolve(block->inner, block->corrected, result));
  PetscFunctionReturn(PETSC_SUCCESS);
}

/// The saddle-point preconditioner used for J: z = first block of P^-1 [r; 0].
struct CondensedPreconditioner {
  PC saddle = nullptr;
  IS displacement = nullptr; ///< the displacement rows of the saddle-point vectors
  Vec in = nullptr, out = nullptr;
};

PetscErrorCode ApplyCondensedPreconditioner(PC pc, Vec residual, Vec result) {
  CondensedPreconditioner *condensed;
  Vec part;
  PetscFunctionBeginUser;
  PetscCall(PCShellGetContext(pc, &condensed));
  PetscCall(VecSet(condensed->in, 0.0));
  PetscCall(VecGetSubVector(condensed->in, condensed->displacement, &part));
  PetscCall(VecCopy(residual, part));
  PetscCall(VecRestoreSubVector(condensed->in, condensed->displacement, &part));
  PetscCall(PCApply(condensed->saddle, condensed->in, condensed->out));
  PetscCall(VecGetSubVector(condensed->out, condensed->displacement, &part));
  PetscCall(VecCopy(part, result));
  PetscCall(VecRestoreSubVector(condensed->out, condensed->displacement, &part));
  PetscFunctionReturn(PETSC_SUCCESS);
}

// B: one row per local cell, dV_c/dx at the reference positions; constrained columns left out.
// With macro_cells, one row per 2x2x2 macro-cell of the box (the sum of its cells' rows).
PetscErrorCode AssembleVolumeGradient(const DistributedLattice &lattice, const Lattice &box, Vec reference,
                                      const std::vector<char> &constrained, bool macro_cells, Mat *gradient) {
  const PetscInt cells = lattice.LocalCellCount();
  PetscInt offset = 0;
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Exscan(&cells, &offset, 1, MPIU_INT, MPI_SUM, lattice.Comm()));
  PetscMPIInt rank;
  PetscCallMPI(MPI_Comm_rank(lattice.Comm(), &rank));
  if (rank == 0) offset = 0;
  const std::array<GlobalId, 3> size = box.Cells();
  if (macro_cells)
    PetscCall(MatCreateAIJ(lattice.Comm(), PETSC_DECIDE, 3 * lattice.OwnedCount(),
                           (PetscInt)(size[0] * size[1] * size[2] / 8), PETSC_DETERMINE, 81, nullptr, 81,
                           nullptr, gradient));
  else
    PetscCall(MatCreateAIJ(lattice.Comm(), cells, 3 * lattice.OwnedCount(), PETSC_DETERMINE, PETSC_DETERMINE,
                           24, nullptr, 24, nullptr, gradient));
  PetscCall(MatSetOption(*gradient, MAT_NEW_NONZERO_ALLOCATION_ERR, PETSC_FALSE));
  const std::vector<PetscInt> blocks = lattice.LocalToGlobalBlocks();
  Vec local;
  const PetscScalar *x;
  PetscCall(VecGhostGetLocalForm(reference, &local));
  PetscCall(VecGetArrayRead(local, &x));
  const std::vector<PetscInt> &corners = lattice.Corners();
  for (PetscInt c = 0; c < cells; ++c) {
    ElementVectors element;
    for (int a = 0; a < corner_count; ++a)
      for (int d = 0; d < 3; ++d)
        element(d, a) = x[3 * corners[8 * c + a] + d];
    const ElementVectors g = ElementVolumeGradient(AveragedEdgeVectors(element));
    PetscInt row = offset + c;
    if (macro_cells) {
      const std::array<GlobalId, 3> index = box.CellIndex(lattice.CellIds()[c]);
      row = (PetscInt)(index[0] / 2 + size[0] / 2 * (index[1] / 2 + size[1] / 2 * (index[2] / 2)));
    }
    for (int a = 0; a < corner_count; ++a) {
      const PetscInt p = corners[8 * c + a];
      if (constrained[p]) continue;
      for (int d = 0; d < 3; ++d) {
        const PetscInt column = 3 * blocks[p] + d;
        const PetscScalar value = g(d, a);
        PetscCall(MatSetValues(*gradient, 1, &row, 1, &column, &value, ADD_VALUES));
      }
    }
  }
  PetscCall(VecRestoreArrayRead(local, &x));
  PetscCall(VecGhostRestoreLocalForm(reference, &local));
  PetscCall(MatAssemblyBegin(*gradient, MAT_FINAL_ASSEMBLY));
  PetscCall(MatAssemblyEnd(*gradient, MAT_FINAL_ASSEMBLY));
  PetscFunctionReturn(PETSC_SUCCESS);
}

// stiffness of model at its reference positions + shift M, constrained rows and columns
// replaced by scale on the diagonal.
PetscErrorCode AssembleOperator(const ForceModel &model, double shift, const std::vector<PetscInt> &rows,
                                double scale, Mat *matrix) {
  Vec diagonal;
  PetscFunctionBeginUser;
  PetscCall(model.CreateStiffnessMatrix(matrix));
  PetscCall(model.AssembleStiffness(model.ReferencePositions(), *matrix));
  PetscCall(VecDuplicate(model.LumpedMass(), &diagonal));
  PetscCall(VecCopy(model.LumpedMass(), diagonal));
  PetscCall(VecScale(diagonal, shift));
  PetscCall(MatDiagonalSet(*matrix, diagonal, ADD_VALUES));
  PetscCall(VecDestroy(&diagonal));
  PetscCall(MatZeroRowsColumns(*matrix, (PetscInt)rows.size(), rows.data(), scale, nullptr, nullptr));
  PetscFunctionReturn(PETSC_SUCCESS);
}

// A KSP on matrix of the given type and PC type, options prefix prefix, rtol 1e-8 (except preonly).
PetscErrorCode CreateSolver(Mat matrix, KSPType type, PCType pc_type, const char *prefix, KSP *ksp) {
  PC pc;
  PetscFunctionBeginUser;
  PetscCall(KSPCreate(PETSC_COMM_WORLD, ksp));
  PetscCall(KSPSetOperators(*ksp, matrix, matrix));
  PetscCall(KSPSetType(*ksp, type));
  PetscCall(KSPGetPC(*ksp, &pc));
  PetscCall(PCSetType(pc, pc_type));
  PetscCall(KSPSetTolerances(*ksp, 1e-8, 1e-50, 1e10, 5000));
  PetscCall(KSPSetOptionsPrefix(*ksp, prefix));
  PetscFunctionReturn(PETSC_SUCCESS);
}

// A Krylov solver on matrix (restart 300) preconditioned by apply(context), options prefix prefix.
PetscErrorCode CreateShellSolver(Mat matrix, KSPType type, const char *prefix, void *context,
                                 PetscErrorCode (*apply)(PC, Vec, Vec), KSP *ksp) {
  PC pc;
  PetscFunctionBeginUser;
  PetscCall(CreateSolver(matrix, type, PCSHELL, prefix, ksp));
  PetscCall(KSPGMRESSetRestart(*ksp, 300));
  PetscCall(KSPGetPC(*ksp, &pc));
  PetscCall(PCShellSetContext(pc, context));
  PetscCall(PCShellSetApply(pc, apply));
  PetscCall(KSPSetFromOptions(*ksp));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Report(KSP ksp, const char *name, double seconds) {
  PetscInt iterations;
  KSPConvergedReason reason;
  PetscFunctionBeginUser;
  PetscCall(KSPGetIterationNumber(ksp, &iterations));
  PetscCall(KSPGetConvergedReason(ksp, &reason));
  PetscCall(PetscPrintf(PETSC_COMM_WORLD, "  %-44s %5d iterations (%s), %.2f s\n", name, (int)iterations,
                        KSPConvergedReasons[reason], seconds));
  PetscFunctionReturn(PETSC_SUCCESS);
}

// Makes smoother Richardson on multiplicative Schwarz (PCASM, basic) over the index lists (sorted
// here; PCASM keeps its own references to the index sets).
PetscErrorCode UseMultiplicativeSchwarz(KSP smoother, std::vector<std::vector<PetscInt>> &patches,
                                        PC *asm_pc) {
  std::vector<IS> sets;
  PetscFunctionBeginUser;
  PetscCall(KSPSetType(smoother, KSPRICHARDSON));
  PetscCall(KSPGetPC(smoother, asm_pc));
  PetscCall(PCSetType(*asm_pc, PCASM));
  PetscCall(PCASMSetType(*asm_pc, PC_ASM_BASIC));
  PetscCall(PCASMSetLocalType(*asm_pc, PC_COMPOSITE_MULTIPLICATIVE));
  for (std::vector<PetscInt> &indices : patches) {
    std::sort(indices.begin(), indices.end());
    IS set;
    PetscCall(
        ISCreateGeneral(PETSC_COMM_SELF, (PetscInt)indices.size(), indices.data(), PETSC_COPY_VALUES, &set));
    sets.push_back(set);
  }
  PetscCall(PCASMSetLocalSubdomains(*asm_pc, (PetscInt)sets.size(), sets.data(), nullptr));
  for (IS &set : sets)
    PetscCall(ISDestroy(&set));
  PetscFunctionReturn(PETSC_SUCCESS);
}

// Exact (LU) subdomain solves for a PCASM that is set up.
PetscErrorCode UseSubdomainLU(PC asm_pc) {
  PetscInt local_count;
  KSP *sub;
  PetscFunctionBeginUser;
  PetscCall(PCASMGetSubKSP(asm_pc, &local_count, nullptr, &sub));
  for (PetscInt b = 0; b < local_count; ++b) {
    PC sub_pc;
    PetscCall(KSPGetPC(sub[b], &sub_pc));
    PetscCall(PCSetType(sub_pc, PCLU));
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

// Solver 1 with -patch_smoother: GMRES, and on GAMG's finest level multiplicative Schwarz over the
// free owned coordinates of each cell's 8 corners, exact (LU) patch solves.
PetscErrorCode UseCellPatchSmoother(const DistributedLattice &lattice, const std::vector<char> &constrained,
                                    KSP solver) {
  const std::vector<PetscInt> blocks = lattice.LocalToGlobalBlocks();
  PetscFunctionBeginUser;
  PetscCall(KSPSetType(solver, KSPGMRES));
  PetscCall(KSPSetUp(solver));
  PC mg, smoother_pc;
  KSP smoother;
  PetscInt levels;
  PetscCall(KSPGetPC(solver, &mg));
  PetscCall(PCMGGetLevels(mg, &levels));
  PetscCall(PCMGGetSmoother(mg, levels - 1, &smoother));
  std::vector<std::vector<PetscInt>> patches;
  const std::vector<PetscInt> &corners = lattice.Corners();
  for (PetscInt c = 0; c < lattice.LocalCellCount(); ++c) {
    std::vector<PetscInt> indices;
    for (int a = 0; a < corner_count; ++a) {
      const PetscInt p = corners[8 * c + a];
      if (constrained[p] || p >= lattice.OwnedCount()) continue;
      for (int d = 0; d < 3; ++d)
        indices.push_back(3 * blocks[p] + d);
    }
    if (!indices.empty()) patches.push_back(indices);
  }
  PetscCall(UseMultiplicativeSchwarz(smoother, patches, &smoother_pc));
  PetscCall(KSPSetFromOptions(smoother));
  PetscCall(PCSetUp(smoother_pc));
  PetscCall(UseSubdomainLU(smoother_pc));
  PetscFunctionReturn(PETSC_SUCCESS);
}

// [A B^T; B -I/k] as a MATNEST, and the right side [r; 0] and a solution vector for it.
struct SaddleSystem {
  Mat transpose = nullptr, penalty = nullptr, nest = nullptr;
  Vec right = nullptr, solution = nullptr;
  IS fields[2] = {nullptr, nullptr}; ///< displacement, pressure (owned by nest)
};

PetscErrorCode CreateSaddleSystem(Mat springs_matrix, Mat gradient, double k, Vec right,
                                  SaddleSystem &saddle) {
  Mat blocks[4];
  Vec part;
  PetscInt local_cells;
  PetscFunctionBeginUser;
  PetscCall(MatTranspose(gradient, MAT_INITIAL_MATRIX, &saddle.transpose));
  PetscCall(MatGetLocalSize(gradient, &local_cells, nullptr));
  PetscCall(MatCreateAIJ(PETSC_COMM_WORLD, local_cells, local_cells, PETSC_DETERMINE, PETSC_DETERMINE, 1,
                         nullptr, 0, nullptr, &saddle.penalty));
  PetscCall(MatAssemblyBegin(saddle.penalty, MAT_FINAL_ASSEMBLY));
  PetscCall(MatAssemblyEnd(saddle.penalty, MAT_FINAL_ASSEMBLY));
  PetscCall(MatShift(saddle.penalty, -1.0 / k));
  blocks[0] = springs_matrix, blocks[1] = saddle.transpose, blocks[2] = gradient, blocks[3] = saddle.penalty;
  PetscCall(MatCreateNest(PETSC_COMM_WORLD, 2, nullptr, 2, nullptr, blocks, &saddle.nest));
  PetscCall(MatCreateVecs(saddle.nest, &saddle.solution, &saddle.right));
  PetscCall(MatNestGetISs(saddle.nest, saddle.fields, nullptr));
  PetscCall(VecSet(saddle.right, 0.0));
  PetscCall(VecGetSubVector(saddle.right, saddle.fields[0], &part));
  PetscCall(VecCopy(right, part));
  PetscCall(VecRestoreSubVector(saddle.right, saddle.fields[0], &part));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode DestroySaddleSystem(SaddleSystem &saddle) {
  PetscFunctionBeginUser;
  PetscCall(VecDestroy(&saddle.right));
  PetscCall(VecDestroy(&saddle.solution));
  PetscCall(MatDestroy(&saddle.nest));
  PetscCall(MatDestroy(&saddle.penalty));
  PetscCall(MatDestroy(&saddle.transpose));
  PetscFunctionReturn(PETSC_SUCCESS);
}

// -saddle: [A B^T; B -I/k] [u; p] = [r; 0] with FGMRES + PCFIELDSPLIT (prefix saddle_), then J u = r
// with FGMRES preconditioned by the displacement part of that PC (prefix condensed_).
PetscErrorCode SolveSaddlePoint(Mat springs_matrix, Mat gradient, Mat jacobian, double k, Vec right,
                                Vec solution) {
  PetscFunctionBeginUser;
  SaddleSystem saddle;
  PetscCall(CreateSaddleSystem(springs_matrix, gradient, k, right, saddle));
  Mat system = saddle.nest;
  Vec saddle_right = saddle.right, saddle_solution = saddle.solution;
  KSP saddle_solver;
  PetscCall(CreateSolver(system, KSPFGMRES, PCFIELDSPLIT, "saddle_", &saddle_solver));
  PetscCall(KSPGMRESSetRestart(saddle_solver, 300));
  PetscCall(KSPSetFromOptions(saddle_solver));
  double start = MPI_Wtime();
  PetscCall(KSPSolve(saddle_solver, saddle_right, saddle_solution));
  PetscCall(Report(saddle_solver, "FGMRES + fieldsplit on [A B^T; B -I/k]", MPI_Wtime() - start));
  // The same preconditioner for J itself (what mss would use): FGMRES on J u = r.
  CondensedPreconditioner condensed;
  PetscCall(KSPGetPC(saddle_solver, &condensed.saddle));
  condensed.displacement = saddle.fields[0];
  condensed.in = saddle_right, condensed.out = saddle_solution;
  KSP condensed_solver;
  PetscCall(CreateShellSolver(jacobian, KSPFGMRES, "condensed_", &condensed, ApplyCondensedPreconditioner,
                              &condensed_solver));
  start = MPI_Wtime();
  PetscCall(KSPSolve(condensed_solver, right, solution));
  PetscCall(Report(condensed_solver, "FGMRES on J, the fieldsplit as preconditioner", MPI_Wtime() - start));
  PetscCall(KSPDestroy(&condensed_solver));
  PetscCall(KSPDestroy(&saddle_solver));
  PetscCall(DestroySaddleSystem(saddle));
  PetscFunctionReturn(PETSC_SUCCESS);
}

// -vanka (one rank, n even): [A B^T; B -I/k] [u; p] = [r; 0] with FGMRES + PCMG (prefix vanka_):
// interpolation diag(P, P_p) (P the cell multigrid's, P_p each coarse cell's pressure to its 8
// children), Galerkin coarse level solved exactly, smoother Richardson + multiplicative PCASM over
// each cell's free corner coordinates and its own pressure (Vanka). Prints the relative residual of
// J u = r of the displacement part.
PetscErrorCode SolveVanka(Mat springs_matrix, Mat gradient, Mat jacobian, double k, const Lattice &box,
                          const DistributedLattice &lattice, const std::vector<PetscInt> &rows,
                          const std::vector<char> &constrained, Vec right, Vec solution) {
  PetscFunctionBeginUser;
  PetscMPIInt size;
  PetscCallMPI(MPI_Comm_size(lattice.Comm(), &size));
  PetscCheck(size == 1, lattice.Comm(), PETSC_ERR_SUP, "-vanka runs on one rank");
  Mat system, displacement_interpolation, pressure_interpolation, interpolation;
  const PetscInt cells = lattice.LocalCellCount();
  SaddleSystem saddle;
  PetscCall(CreateSaddleSystem(springs_matrix, gradient, k, right, saddle));
  PetscCall(MatConvert(saddle.nest, MATAIJ, MAT_INITIAL_MATRIX, &system));
  PetscCall(AssembleCellInterpolation(box, lattice, rows, &displacement_interpolation));
  const std::array<GlobalId, 3> size_cells = box.Cells();
  const PetscInt coarse_cells = (PetscInt)(size_cells[0] * size_cells[1] * size_cells[2] / 8);
  PetscCall(MatCreateAIJ(PETSC_COMM_WORLD, cells, coarse_cells, PETSC_DETERMINE, PETSC_DETERMINE, 1, nullptr,
                         0, nullptr, &pressure_interpolation));
  for (PetscInt c = 0; c < cells; ++c) {
    const std::array<GlobalId, 3> index = box.CellIndex(lattice.CellIds()[c]);
    const PetscInt coarse =
        (PetscInt)(index[0] / 2 + size_cells[0] / 2 * (index[1] / 2 + size_cells[1] / 2 * (index[2] / 2)));
    PetscCall(MatSetValue(pressure_interpolation, c, coarse, 1.0, INSERT_VALUES));
  }
  PetscCall(MatAssemblyBegin(pressure_interpolation, MAT_FINAL_ASSEMBLY));
  PetscCall(MatAssemblyEnd(pressure_interpolation, MAT_FINAL_ASSEMBLY));
  {
    Mat parts[4] = {displacement_interpolation, nullptr, nullptr, pressure_interpolation}, nested;
    PetscCall(MatCreateNest(PETSC_COMM_WORLD, 2, nullptr, 2, nullptr, parts, &nested));
    PetscCall(MatConvert(nested, MATAIJ, MAT_INITIAL_MATRIX, &interpolation));
    PetscCall(MatDestroy(&nested));
  }
  KSP solver, smoother, coarse;
  PC pc, smoother_pc, coarse_pc;
  PetscCall(KSPCreate(PETSC_COMM_WORLD, &solver));
  PetscCall(KSPSetOperators(solver, system, system));
  PetscCall(KSPSetType(solver, KSPFGMRES));
  PetscCall(KSPGMRESSetRestart(solver, 300));
  PetscCall(KSPSetTolerances(solver, 1e-10, PETSC_DEFAULT, PETSC_DEFAULT, 2000));
  PetscCall(KSPGetPC(solver, &pc));
  PetscCall(PCSetType(pc, PCMG));
  PetscCall(PCMGSetLevels(pc, 2, nullptr));
  PetscCall(PCMGSetGalerkin(pc, PC_MG_GALERKIN_BOTH));
  PetscCall(PCMGSetInterpolation(pc, 1, interpolation));
  PetscCall(PCMGGetCoarseSolve(pc, &coarse));
  PetscCall(KSPSetType(coarse, KSPPREONLY));
  PetscCall(KSPGetPC(coarse, &coarse_pc));
  PetscCall(PCSetType(coarse_pc, PCLU));
  PetscCall(PCFactorSetMatSolverType(coarse_pc, MATSOLVERMUMPS));
  PetscCall(PCMGGetSmoother(pc, 1, &smoother));
  PetscCall(KSPSetTolerances(smoother, PETSC_DEFAULT, PETSC_DEFAULT, PETSC_DEFAULT, 1));
  std::vector<std::vector<PetscInt>> patches;
  const std::vector<PetscInt> &corners = lattice.Corners();
  const std::vector<PetscInt> particle_blocks = lattice.LocalToGlobalBlocks();
  const PetscInt displacement_count = 3 * lattice.OwnedCount();
  for (PetscInt c = 0; c < cells; ++c) {
    std::vector<PetscInt> indices;
    for (int a = 0; a < corner_count; ++a) {
      const PetscInt p = corners[8 * c + a];
      if (constrained[p]) continue;
      for (int d = 0; d < 3; ++d)
        indices.push_back(3 * particle_blocks[p] + d);
    }
    indices.push_back(displacement_count + c);
    patches.push_back(indices);
  }
  PetscCall(UseMultiplicativeSchwarz(smoother, patches, &smoother_pc));
  PetscCall(KSPSetOptionsPrefix(solver, "vanka_"));
  PetscCall(KSPSetFromOptions(solver));
  PetscCall(KSPSetUp(solver));
  PetscCall(UseSubdomainLU(smoother_pc));
  Vec part, check, flat_right, flat_solution;
  PetscCall(MatCreateVecs(system, &flat_solution, &flat_right));
  PetscCall(VecCopy(saddle.right, flat_right)); // one rank: the same layout
  const double start = MPI_Wtime();
  PetscCall(KSPSolve(solver, flat_right, flat_solution));
  PetscCall(Report(solver, "FGMRES + Vanka multigrid on [A B^T; B -I/k]", MPI_Wtime() - start));
  PetscCall(VecCopy(flat_solution, saddle.solution));
  PetscCall(VecGetSubVector(saddle.solution, saddle.fields[0], &part));
  PetscCall(VecCopy(part, solution));
  PetscCall(VecRestoreSubVector(saddle.solution, saddle.fields[0], &part));
  PetscCall(VecDuplicate(right, &check));
  PetscCall(MatMult(jacobian, solution, check));
  PetscCall(VecAYPX(check, -1.0, right));
  PetscReal residual, norm;
  PetscCall(VecNorm(check, NORM_2, &residual));
  PetscCall(VecNorm(right, NORM_2, &norm));
  PetscCall(PetscPrintf(PETSC_COMM_WORLD, "  |r - J u| / |r| of its displacement: %.2e\n",
                        (double)(residual / norm)));
  for (Vec *v : {&flat_right, &flat_solution, &check})
    PetscCall(VecDestroy(v));
  PetscCall(KSPDestroy(&solver));
  for (Mat *m : {&system, &displacement_interpolation, &pressure_interpolation, &interpolation})
    PetscCall(MatDestroy(m));
  PetscCall(DestroySaddleSystem(saddle));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Run() {
  PetscInt n = 8;
  PetscReal nu = 0.4999;
  PetscReal dt = 0.01;
  PetscBool macro_cells = PETSC_FALSE, patches = PETSC_FALSE, saddle = PETSC_FALSE, two_level = PETSC_FALSE;
  PetscFunctionBeginUser;
  PetscCall(PetscOptionsGetBool(nullptr, nullptr, "-two_level", &two_level, nullptr));
  PetscCall(PetscOptionsGetBool(nullptr, nullptr, "-patch_smoother", &patches, nullptr));
  PetscCall(PetscOptionsGetBool(nullptr, nullptr, "-saddle", &saddle, nullptr));
  PetscBool vanka = PETSC_FALSE;
  PetscCall(PetscOptionsGetBool(nullptr, nullptr, "-vanka", &vanka, nullptr));
  PetscCall(PetscOptionsGetReal(nullptr, nullptr, "-dt", &dt, nullptr));
  PetscCheck(dt >= 0, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE, "-dt must be 0 (static) or positive");
  PetscCall(PetscOptionsGetInt(nullptr, nullptr, "-n", &n, nullptr));
  PetscCall(PetscOptionsGetReal(nullptr, nullptr, "-nu", &nu, nullptr));
  PetscCall(PetscOptionsGetBool(nullptr, nullptr, "-macro_cells", &macro_cells, nullptr));
  PetscCheck(!macro_cells || n % 2 == 0, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
             "-macro_cells needs an even -n");
  PetscCheck(!two_level || n % 2 == 0, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
             "-two_level needs an even -n");
  PetscCheck(n >= 2, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE, "-n must be at least 2");
  PetscCheck(nu > 0 && nu < 0.5, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE, "-nu must lie in ]0, 0.5[");
  const Lattice lattice = Lattice::Shape(LatticeShape::box, {n, n, n}, 1.0 / n);
  DistributedLattice distributed;
  PetscCall(distributed.Setup(PETSC_COMM_WORLD, lattice, 100000));
  Material material, springs_only;
  material.poisson_ratio = nu;
  springs_only = material;
  springs_only.volume_correction = false;
  ForceModel full, springs;
  PetscCall(full.Setup(distributed, material, Eigen::Vector3d::Zero()));
  PetscCall(springs.Setup(distributed, springs_only, Eigen::Vector3d::Zero()));
  const double k = full.MaterialConstants().front().volume_energy_scale,
               shift = dt > 0 ? 4.0 / (dt * dt) : 0.0;

  std::vector<PetscInt> rows;
  std::vector<char> constrained(distributed.LocalCount(), 0);
  const std::vector<PetscInt> blocks = distributed.LocalToGlobalBlocks();
  for (PetscInt p = 0; p < distributed.LocalCount(); ++p) {
    const auto index = lattice.ParticleIndex(distributed.ParticleIds()[p]);
    if (index[2] != 0 && index[2] != n) continue;
    constrained[p] = 1;
    if (p < distributed.OwnedCount())
      for (int d = 0; d < 3; ++d)
        rows.push_back(3 * blocks[p] + d);
  }
  // constrained rows: the mass term's diagonal, or a stiffness-sized one for the static system
  const double scale =
      shift > 0 ? shift * full.MaterialConstants().front().corner_mass * 8 : material.young_modulus / n;
  Mat jacobian, springs_matrix, gradient;
  PetscCall(AssembleOperator(full, shift, rows, scale, &jacobian));
  PetscCall(AssembleOperator(springs, shift, rows, scale, &springs_matrix));
  PetscCall(AssembleVolumeGradient(distributed, lattice, full.ReferencePositions(), constrained, PETSC_FALSE,
                                   &gradient));

  Vec right, solution, check, split, cell_values;
  PetscCall(MatCreateVecs(jacobian, &solution, &right));
  PetscCall(VecDuplicate(right, &check));
  PetscCall(VecDuplicate(right, &split));
  PetscCall(MatCreateVecs(gradient, nullptr, &cell_values));
  PetscRandom random;
  PetscCall(PetscRandomCreate(PETSC_COMM_WORLD, &random));
  PetscCall(PetscRandomSetSeed(random, 7));
  PetscCall(PetscRandomSeed(random));
  // J = A + k B^T B, checked on a random vector
  PetscCall(VecSetRandom(right, random));
  PetscCall(MatMult(jacobian, right, check));
  PetscCall(MatMult(springs_matrix, right, split));
  PetscCall(MatMult(gradient, right, cell_values));
  PetscCall(VecScale(cell_values, k));
  PetscCall(MatMultTransposeAdd(gradient, cell_values, split, split));
  PetscCall(VecAXPY(split, -1.0, check));
  PetscReal difference, size;
  PetscCall(VecNorm(split, NORM_2, &difference));
  PetscCall(VecNorm(check, NORM_2, &size));
  PetscCall(PetscPrintf(PETSC_COMM_WORLD,
                        "n = %d (%lld particles), nu = %g: |J - (A + k B^T B)| / |J| = %.1e\n", (int)n,
                        (long long)distributed.GlobalParticleCount(), (double)nu, difference / size));

  if (macro_cells) { // J_m = A + k B_m^T B_m
    Mat product;
    PetscCall(MatDestroy(&gradient));
    PetscCall(AssembleVolumeGradient(distributed, lattice, full.ReferencePositions(), constrained, PETSC_TRUE,
                                     &gradient));
    PetscCall(MatTransposeMatMult(gradient, gradient, MAT_INITIAL_MATRIX, PETSC_DEFAULT, &product));
    PetscCall(MatAXPY(product, 1.0 / k, springs_matrix, DIFFERENT_NONZERO_PATTERN));
    PetscCall(MatScale(product, k));
    PetscCall(MatDestroy(&jacobian));
    jacobian = product;
    PetscCall(VecDestroy(&cell_values));
    PetscCall(MatCreateVecs(gradient, nullptr, &cell_values));
    PetscCall(
        PetscPrintf(PETSC_COMM_WORLD, "macro-cells: %lld volume constraints\n", (long long)(n * n * n / 8)));
  }
  const double constraint_volume = (macro_cells ? 8 : 1) * full.MaterialConstants().front().rest_volume;

  PetscCall(VecSetRandom(right, random));
  for (const PetscInt row : rows)
    PetscCall(VecSetValue(right, row, 0.0, INSERT_VALUES));
  PetscCall(VecAssemblyBegin(right));
  PetscCall(VecAssemblyEnd(right));

  KSP plain;
  PetscCall(CreateSolver(jacobian, KSPCG, two_level ? PCMG : PCGAMG, "plain_", &plain));
  if (two_level) PetscCall(SetCellMultigrid(plain, lattice, distributed, rows));
  PetscCall(KSPSetFromOptions(plain));
  if (patches) PetscCall(UseCellPatchSmoother(distributed, constrained, plain));
  char dump_path[PETSC_MAX_PATH_LEN];
  PetscBool dump = PETSC_FALSE;
  PetscCall(PetscOptionsGetString(nullptr, nullptr, "-dump_dense", dump_path, sizeof(dump_path), &dump));
  if (dump) { // one rank: J, the preconditioner applied to unit vectors, B, particle indices
    PetscCall(KSPSetUp(plain));
    PC pc;
    PetscCall(KSPGetPC(plain, &pc));
    PetscInt size;
    PetscCall(VecGetSize(right, &size));
    PetscMPIInt ranks;
    PetscCallMPI(MPI_Comm_size(PETSC_COMM_WORLD, &ranks));
    PetscCheck(ranks == 1, PETSC_COMM_WORLD, PETSC_ERR_SUP, "-dump_dense runs on one rank");
    FILE *file = std::fopen(dump_path, "wb");
    PetscCheck(file, PETSC_COMM_SELF, PETSC_ERR_FILE_OPEN, "-dump_dense %s: cannot write this file",
               dump_path);
    Vec unit, image;
    PetscCall(VecDuplicate(right, &unit));
    PetscCall(VecDuplicate(right, &image));
    for (int which = 0; which < 2; ++which)
      for (PetscInt i = 0; i < size; ++i) {
        PetscCall(VecSet(unit, 0.0));
        PetscCall(VecSetValue(unit, i, 1.0, INSERT_VALUES));
        PetscCall(VecAssemblyBegin(unit));
        PetscCall(VecAssemblyEnd(unit));
        if (which == 0)
          PetscCall(MatMult(jacobian, unit, image));
        else
          PetscCall(PCApply(pc, unit, image));
        const PetscScalar *values;
        PetscCall(VecGetArrayRead(image, &values));
        std::fwrite(values, sizeof(double), (std::size_t)size, file);
        PetscCall(VecRestoreArrayRead(image, &values));
      }
    for (PetscInt i = 0; i < size; ++i) {
      PetscCall(VecSet(unit, 0.0));
      PetscCall(VecSetValue(unit, i, 1.0, INSERT_VALUES));
      PetscCall(VecAssemblyBegin(unit));
      PetscCall(VecAssemblyEnd(unit));
      PetscCall(MatMult(gradient, unit, cell_values));
      const PetscScalar *values;
      PetscInt cells;
      PetscCall(VecGetLocalSize(cell_values, &cells));
      PetscCall(VecGetArrayRead(cell_values, &values));
      std::fwrite(values, sizeof(double), (std::size_t)cells, file);
      PetscCall(VecRestoreArrayRead(cell_values, &values));
    }
    for (PetscInt p = 0; p < distributed.OwnedCount(); ++p) {
      const auto index = lattice.ParticleIndex(distributed.ParticleIds()[p]);
      const double position[4] = {(double)blocks[p], (double)index[0], (double)index[1], (double)index[2]};
      std::fwrite(position, sizeof(double), 4, file);
    }
    std::fclose(file);
    PetscCall(VecDestroy(&unit));
    PetscCall(VecDestroy(&image));
  }
  double start = MPI_Wtime();
  PetscCall(KSPSolve(plain, right, solution));
  PetscCall(Report(plain,
                   two_level ? (patches ? "GMRES + two-level, ASM cell patches" : "CG + cell multigrid on J")
                             : (patches ? "GMRES + GAMG, cell-patch smoother, on J" : "CG + GAMG on J"),
                   MPI_Wtime() - start));

  BlockPreconditioner block;
  block.volume_gradient = gradient;
  PetscCall(CreateSolver(springs_matrix, KSPPREONLY, PCGAMG, "inner_", &block.inner));
  PetscCall(KSPSetFromOptions(block.inner));
  PetscCall(KSPSetUp(block.inner));
  PetscCall(VecDuplicate(right, &block.first));
  PetscCall(VecDuplicate(right, &block.corrected));
  PetscCall(VecDuplicate(cell_values, &block.pressure));
  PetscCall(VecDuplicate(cell_values, &block.schur_inverse));
  PetscCall(VecSet(block.schur_inverse, 1.0 / (1.0 / k + constraint_volume / LameMu(material))));
  KSP outer;
  PetscCall(CreateShellSolver(jacobian, KSPGMRES, "outer_", &block, ApplyBlockPreconditioner, &outer));
  PC inner_pc;
  PetscCall(KSPGetPC(block.inner, &inner_pc));
  PCType inner_type;
  PetscCall(PCGetType(inner_pc, &inner_type));
  char name[96];
  PetscCall(PetscSNPrintf(name, sizeof(name), "GMRES + block (A^-1: %s, S_p: pressure mass)", inner_type));
  start = MPI_Wtime();
  PetscCall(KSPSolve(outer, right, solution));
  PetscCall(Report(outer, name, MPI_Wtime() - start));

  if (vanka)
    PetscCall(SolveVanka(springs_matrix, gradient, jacobian, k, lattice, distributed, rows, constrained,
                         right, solution));
  if (saddle) PetscCall(SolveSaddlePoint(springs_matrix, gradient, jacobian, k, right, solution));
  PetscCall(KSPDestroy(&outer));
  PetscCall(KSPDestroy(&block.inner));
  PetscCall(KSPDestroy(&plain));
  for (Vec *v : {&block.first, &block.corrected, &block.pressure, &block.schur_inverse, &right, &solution,
                 &check, &split, &cell_values})
    PetscCall(VecDestroy(v));
  PetscCall(PetscRandomDestroy(&random));
  PetscCall(MatDestroy(&gradient));
  PetscCall(MatDestroy(&springs_matrix));
  PetscCall(MatDestroy(&jacobian));
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace

int main(int argc, char **argv) {
  PetscCall(PetscInitialize(&argc, &argv, nullptr, "pressure Schur-complement study"));
  PetscCall(Run());
  PetscCall(PetscFinalize());
  return 0;
}
