// The cell multigrid: trilinear interpolation from the lattice with twice the spacing, cell-patch
// smoother, exact Galerkin coarse solve (cell_multigrid.hpp).
#include "solvers/cell_multigrid.hpp"

#include "common/options.hpp"
#include "solvers/direct_solver.hpp"
#include "solvers/cell_patch_smoother.hpp"
#include "solvers/line_patch_smoother.hpp"

#include <Eigen/Dense>
#include <petscao.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <limits>
#include <map>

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
/// harmonic: the rows of the cell centres (three odd lattice coordinates) hold every direction of
/// their 8 coarse particles, zeros for now, for UpdateHarmonicRows.
PetscErrorCode AssembleInterpolation(const Lattice &lattice, const DistributedLattice &distributed,
                                     const std::vector<char> &constrained, bool harmonic,
                                     Mat *interpolation) {
  std::vector<PetscInt> number, mask;
  PetscInt owned;
  const CoarseGrid grid(lattice);
  PetscFunctionBeginUser;
  PetscCall(NumberCoarseParticles(lattice, distributed, constrained, number, mask, &owned));
  PetscCall(MatCreateAIJ(distributed.Comm(), 3 * distributed.OwnedCount(), 3 * owned, PETSC_DETERMINE,
                         PETSC_DETERMINE, 24, nullptr, 24, nullptr, interpolation));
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
    const bool centre = index[0] % 2 == 1 && index[1] % 2 == 1 && index[2] % 2 == 1;
    for (int d = 0; d < 3; ++d) {
      const PetscInt row = 3 * (distributed.OwnedOffset() + p) + d;
      if (constrained[3 * p + d]) {
        if (at_coarse && count > 0) {
          const PetscInt column = 3 * number[(std::size_t)candidates[0].coarse] + d;
          PetscCall(MatSetValue(*interpolation, row, column, 1.0, INSERT_VALUES));
        }
        continue;
      }
      for (int b = 0; b < count; ++b)
        for (int e = 0; e < 3; ++e) {
          // a cell centre's row gets every direction (harmonic rows, UpdateHarmonicRows)
          if ((e != d && !(harmonic && centre)) || (mask[(std::size_t)candidates[b].coarse] & (1 << e)))
            continue;
          const PetscInt column = 3 * number[(std::size_t)candidates[b].coarse] + e;
          const double weight = e == d ? candidates[b].weight / total : 0.0;
          PetscCall(MatSetValue(*interpolation, row, column, weight, INSERT_VALUES));
        }
    }
  }
  PetscCall(MatAssemblyBegin(*interpolation, MAT_FINAL_ASSEMBLY));
  PetscCall(MatAssemblyEnd(*interpolation, MAT_FINAL_ASSEMBLY));
  PetscFunctionReturn(PETSC_SUCCESS);
}

/// A cell centre (three odd lattice coordinates) owned here: its global rows and which are free.
struct Centre {
  PetscInt rows[3];
  bool free[3];
};

/// The smoother's state. Its patches are numbered in `coordinates`: this rank's owned and ghost
/// coordinates and those of the lattice lines it factors, global indices increasing, so that every
/// cell's patch is whole on the rank that owns the cell (ghost corners included), every line whole
/// on one rank, and the smoother the same at every rank count.
struct Smoother {
  CellPatchSmoother patches;
  LinePatchSmoother lines;
  IS coordinates = nullptr;
  VecScatter scatter = nullptr; ///< global vector -> coordinates
  Vec in = nullptr, out = nullptr;
  Mat *block = nullptr;        ///< the operator on coordinates x coordinates (one sequential matrix)
  KSP coarse = nullptr;        ///< the coarse solver, whose factorization is kept as long as the patches
  bool rebuild = true;         ///< factor patches and coarse matrix at the next set-up
  bool reuse = true;           ///< keep them until RefreshCellMultigrid (else rebuild at every set-up)
  Mat interpolation = nullptr; ///< P (a reference)
  Mat coarse_matrix = nullptr; ///< P^T J P, computed at every rebuild (the coarse level's operator)
  Mat product = nullptr;       ///< (J P) on the centres' rows
  Mat centre_matrix = nullptr; ///< the centres' rows of J
  IS centre_rows = nullptr, all_columns = nullptr;
  bool harmonic = true;        ///< J-harmonic cell-centre rows in P (UpdateHarmonicRows)
  std::vector<Centre> centres; ///< the cell centres owned here
};

/// Whether the lattice edge from particle (i, j, k) to its neighbour along axis belongs to a cell.
bool EdgeExists(const Lattice &lattice, std::array<GlobalId, 3> index, int axis) {
  const int a = (axis + 1) % 3, b = (axis + 2) % 3;
  for (int da = -1; da <= 0; ++da)
    for (int db = -1; db <= 0; ++db) {
      std::array<GlobalId, 3> cell = index;
      cell[a] += da, cell[b] += db;
      if (lattice.CellExists(cell[0], cell[1], cell[2])) return true;
    }
  return false;
}

/// The lattice lines this rank factors: maximal runs of at least 3 particles joined by cell edges
/// along one axis, each taken by the rank owning its middle particle. Returns their particles'
/// global block indices, line after line, in order along the line. Collective.
PetscErrorCode FindLines(const Lattice &lattice, const DistributedLattice &distributed,
                         std::vector<PetscInt> &offsets, std::vector<PetscInt> &particles) {
  const std::vector<PetscInt> blocks = distributed.LocalToGlobalBlocks();
  const std::array<GlobalId, 3> cells = lattice.Cells();
  PetscFunctionBeginUser;
  PetscCheck((cells[0] + 1) * (cells[1] + 1) * (cells[2] + 1) <= std::numeric_limits<PetscInt>::max(),
             distributed.Comm(), PETSC_ERR_SUP,
             "the cell multigrid's line smoother needs 32-bit particle ids");
  offsets.assign(1, 0);
  particles.clear();
  // the runs (first, last particle) of each lattice line met, keyed by axis and the other two
  // indices: every line is scanned once
  std::map<std::array<GlobalId, 3>, std::vector<std::array<GlobalId, 2>>> runs;
  const auto runs_of = [&](int axis,
                           std::array<GlobalId, 3> at) -> const std::vector<std::array<GlobalId, 2>> & {
    const std::array<GlobalId, 3> key = {axis, at[(axis + 1) % 3], at[(axis + 2) % 3]};
    const auto found = runs.find(key);
    if (found != runs.end()) return found->second;
    std::vector<std::array<GlobalId, 2>> &line = runs[key];
    for (at[axis] = 0; at[axis] < cells[axis]; ++at[axis]) {
      if (!EdgeExists(lattice, at, axis)) continue;
      if (line.empty() || line.back()[1] != at[axis]) line.push_back({at[axis], at[axis]});
      line.back()[1] = at[axis] + 1;
    }
    return line;
  };
  std::vector<PetscInt> application, petsc;
  for (PetscInt p = 0; p < distributed.OwnedCount(); ++p) {
    application.push_back((PetscInt)distributed.ParticleIds()[p]);
    petsc.push_back(blocks[(std::size_t)p]);
    const std::array<GlobalId, 3> index = lattice.ParticleIndex(distributed.ParticleIds()[p]);
    for (int axis = 0; axis < 3; ++axis) {
      for (const auto &[first, last] : runs_of(axis, index)) {
        if (last - first < 2 || index[axis] != (first + last) / 2) continue;
        std::array<GlobalId, 3> at = index;
        for (at[axis] = first; at[axis] <= last; ++at[axis])
          particles.push_back((PetscInt)lattice.ParticleId(at[0], at[1], at[2]));
        offsets.push_back((PetscInt)particles.size());
      }
    }
  }
  AO ordering;
  // AOMAPPING: the lattice ids of a masked lattice are not a permutation of 0 .. N - 1
  PetscCall(AOCreateMapping(distributed.Comm(), (PetscInt)application.size(), application.data(),
                            petsc.data(), &ordering));
  PetscCall(AOApplicationToPetsc(ordering, (PetscInt)particles.size(), particles.data()));
  PetscCall(AODestroy(&ordering));
  PetscFunctionReturn(PETSC_SUCCESS);
}

/// The patches: the free corner coordinates of each local cell, a patch of its own for each owned
/// coordinate in no cell's patch on any rank (constrained ones included), and with lines the free
/// coordinates of every lattice line this rank factors.
PetscErrorCode BuildSmoother(const Lattice &lattice, const DistributedLattice &distributed,
                             const std::vector<char> &constrained, bool with_lines, Smoother &smoother) {
  const PetscInt owned = 3 * distributed.OwnedCount(), local = 3 * distributed.LocalCount();
  const std::vector<PetscInt> blocks = distributed.LocalToGlobalBlocks();
  Vec flags, local_flags;
  PetscScalar *flag;
  PetscFunctionBeginUser;
  std::vector<PetscInt> line_offsets{0}, line_particles;
  if (with_lines) PetscCall(FindLines(lattice, distributed, line_offsets, line_particles));
  // every coordinate the patches touch, global indices increasing
  std::vector<PetscInt> global((std::size_t)local);
  for (PetscInt p = 0; p < distributed.LocalCount(); ++p)
    for (int d = 0; d < 3; ++d)
      global[(std::size_t)(3 * p + d)] = 3 * blocks[(std::size_t)p] + d;
  std::vector<PetscInt> sorted = global;
  for (const PetscInt b : line_particles)
    for (int d = 0; d < 3; ++d)
      sorted.push_back(3 * b + d);
  std::sort(sorted.begin(), sorted.end());
  sorted.erase(std::unique(sorted.begin(), sorted.end()), sorted.end());
  const auto place = [&](PetscInt coordinate) {
    return (PetscInt)(std::lower_bound(sorted.begin(), sorted.end(), coordinate) - sorted.begin());
  };
  const PetscInt count_touched = (PetscInt)sorted.size();
  PetscCall(ISCreateGeneral(PETSC_COMM_SELF, count_touched, sorted.data(), PETSC_COPY_VALUES,
                            &smoother.coordinates));
  PetscCall(VecCreateSeq(PETSC_COMM_SELF, count_touched, &smoother.in));
  PetscCall(VecDuplicate(smoother.in, &smoother.out));
  // constrained flags of every touched coordinate
  PetscCall(distributed.CreateParticleVector(&flags));
  PetscCall(VecGetArray(flags, &flag));
  for (PetscInt q = 0; q < owned; ++q)
    flag[q] = constrained[(std::size_t)q];
  PetscCall(VecRestoreArray(flags, &flag));
  PetscCall(VecScatterCreate(flags, smoother.coordinates, smoother.in, nullptr, &smoother.scatter));
  PetscCall(VecScatterBegin(smoother.scatter, flags, smoother.in, INSERT_VALUES, SCATTER_FORWARD));
  PetscCall(VecScatterEnd(smoother.scatter, flags, smoother.in, INSERT_VALUES, SCATTER_FORWARD));
  std::vector<char> touched_constrained((std::size_t)count_touched);
  PetscCall(VecGetArray(smoother.in, &flag));
  for (PetscInt r = 0; r < count_touched; ++r)
    touched_constrained[(std::size_t)r] = flag[r] != 0;
  PetscCall(VecRestoreArray(smoother.in, &flag));
  // cell patches; how often each coordinate is in one, summed over the ranks
  std::vector<PetscInt> offsets{0}, indices;
  PetscCall(VecSet(flags, 0.0));
  PetscCall(VecGhostGetLocalForm(flags, &local_flags));
  PetscCall(VecGetArray(local_flags, &flag));
  const std::vector<PetscInt> &corners = distributed.Corners();
  for (PetscInt c = 0; c < distributed.LocalCellCount(); ++c) {
    const std::size_t start = indices.size();
    for (int a = 0; a < 8; ++a)
      for (int d = 0; d < 3; ++d) {
        const PetscInt q = 3 * corners[(std::size_t)(8 * c + a)] + d;
        const PetscInt r = place(global[(std::size_t)q]);
        if (touched_constrained[(std::size_t)r]) continue;
        indices.push_back(r);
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
    if (count[q] == 0)
      indices.push_back(place(global[(std::size_t)q])), offsets.push_back((PetscInt)indices.size());
  PetscCall(VecRestoreArrayRead(flags, &count));
  PetscCall(VecDestroy(&flags));
  smoother.patches.SetPatches(std::move(offsets), std::move(indices));
  // line patches, in order along each line
  std::vector<PetscInt> line_rows, line_row_offsets{0};
  for (std::size_t l = 0; l + 1 < line_offsets.size(); ++l) {
    const std::size_t start = line_rows.size();
    for (PetscInt i = line_offsets[l]; i < line_offsets[l + 1]; ++i)
      for (int d = 0; d < 3; ++d) {
        const PetscInt r = place(3 * line_particles[(std::size_t)i] + d);
        if (!touched_constrained[(std::size_t)r]) line_rows.push_back(r);
      }
    if (line_rows.size() - start < 2) {
      line_rows.resize(start);
      continue;
    }
    line_row_offsets.push_back((PetscInt)line_rows.size());
  }
  smoother.lines.SetLines(std::move(line_row_offsets), std::move(line_rows));
  PetscFunctionReturn(PETSC_SUCCESS);
}

/// Makes P's cell-centre rows J-harmonic: P_c = -J_cc^-1 sum_{j != c} J_cj P_j over the free
/// coordinates of each centre, from J P (the centres couple to no other centre, and their
/// neighbours interpolate from the 8 coarse particles around them only: same pattern as the
/// trilinear rows). Then the coarse operator P^T J P is recomputed. What it buys: the trilinear
/// P of a volume-preserving coarse field changes the volumes of the 8 fine cells of a coarse cell
/// by patterns (+ on one half, - on the other) that the centre particle can undo; with them the
/// coarse level locks smooth volume-preserving fields (docs/performance.md).
PetscErrorCode UpdateHarmonicRows(Mat operator_matrix, Smoother &smoother) {
  Mat P = smoother.interpolation;
  PetscFunctionBeginUser;
  // the centre rows' pattern, then zero them: J P at a centre is then sum_{j != c} J_cj P_j exactly,
  // whatever those rows held before (bitwise the same after a restart)
  std::vector<std::array<std::vector<PetscInt>, 3>> patterns(smoother.centres.size());
  for (std::size_t i = 0; i < smoother.centres.size(); ++i)
    for (int d = 0; d < 3; ++d) {
      if (!smoother.centres[i].free[d]) continue;
      PetscInt entries;
      const PetscInt *column;
      PetscCall(MatGetRow(P, smoother.centres[i].rows[d], &entries, &column, nullptr));
      patterns[i][(std::size_t)d].assign(column, column + entries);
      PetscCall(MatRestoreRow(P, smoother.centres[i].rows[d], &entries, &column, nullptr));
    }
  for (std::size_t i = 0; i < smoother.centres.size(); ++i)
    for (int d = 0; d < 3; ++d) {
      const std::vector<PetscInt> &columns = patterns[i][(std::size_t)d];
      const std::vector<PetscScalar> zeros(columns.size(), 0.0);
      PetscCall(MatSetValues(P, 1, &smoother.centres[i].rows[d], (PetscInt)columns.size(), columns.data(),
                             zeros.data(), INSERT_VALUES));
    }
  PetscCall(MatAssemblyBegin(P, MAT_FINAL_ASSEMBLY));
  PetscCall(MatAssemblyEnd(P, MAT_FINAL_ASSEMBLY));
  // (J P) on the centres' rows only: their rows of J (3 per centre, in order), times P
  if (!smoother.centre_rows) {
    std::vector<PetscInt> rows;
    for (const Centre &centre : smoother.centres)
      rows.insert(rows.end(), centre.rows, centre.rows + 3);
    PetscCall(ISCreateGeneral(PetscObjectComm((PetscObject)P), (PetscInt)rows.size(), rows.data(),
                              PETSC_COPY_VALUES, &smoother.centre_rows));
    PetscInt first, end;
    PetscCall(MatGetOwnershipRangeColumn(operator_matrix, &first, &end));
    PetscCall(ISCreateStride(PetscObjectComm((PetscObject)P), end - first, first, 1, &smoother.all_columns));
  }
  const MatReuse reuse = smoother.product ? MAT_REUSE_MATRIX : MAT_INITIAL_MATRIX;
  PetscCall(MatCreateSubMatrix(operator_matrix, smoother.centre_rows, smoother.all_columns, reuse,
                               &smoother.centre_matrix));
  PetscCall(MatMatMult(smoother.centre_matrix, P, reuse, PETSC_DEFAULT, &smoother.product));
  PetscInt product_start;
  PetscCall(MatGetOwnershipRange(smoother.product, &product_start, nullptr));
  std::vector<std::array<std::vector<PetscScalar>, 3>> rows(smoother.centres.size());
  for (std::size_t i = 0; i < smoother.centres.size(); ++i) {
    const Centre &centre = smoother.centres[i];
    Eigen::Matrix3d block;
    PetscScalar values[9];
    PetscCall(MatGetValues(operator_matrix, 3, centre.rows, 3, centre.rows, values));
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b)
        block(a, b) = (centre.free[a] && centre.free[b]) ? values[3 * a + b] : (a == b ? 1.0 : 0.0);
    const Eigen::Matrix3d inverse = block.inverse();
    // J P at the centre's free rows, on each row's pattern of P (the union of the rows' patterns)
    std::vector<PetscInt> columns;
    for (int d = 0; d < 3; ++d)
      columns.insert(columns.end(), patterns[i][(std::size_t)d].begin(), patterns[i][(std::size_t)d].end());
    std::sort(columns.begin(), columns.end());
    columns.erase(std::unique(columns.begin(), columns.end()), columns.end());
    std::array<std::vector<PetscScalar>, 3> product;
    for (int d = 0; d < 3; ++d) {
      product[(std::size_t)d].assign(columns.size(), 0.0);
      if (!centre.free[d]) continue;
      PetscInt entries;
      const PetscInt *column;
      const PetscScalar *value;
      const PetscInt product_row = product_start + 3 * (PetscInt)i + d;
      PetscCall(MatGetRow(smoother.product, product_row, &entries, &column, &value));
      for (PetscInt e = 0; e < entries; ++e) {
        const auto at = std::lower_bound(columns.begin(), columns.end(), column[e]);
        if (at != columns.end() && *at == column[e])
          product[(std::size_t)d][(std::size_t)(at - columns.begin())] = value[e];
      }
      PetscCall(MatRestoreRow(smoother.product, product_row, &entries, &column, &value));
    }
    for (int d = 0; d < 3; ++d) {
      if (!centre.free[d]) continue;
      for (const PetscInt column : patterns[i][(std::size_t)d]) {
        const std::size_t c =
            (std::size_t)(std::lower_bound(columns.begin(), columns.end(), column) - columns.begin());
        double value = 0;
        for (int e = 0; e < 3; ++e)
          if (centre.free[e]) value -= inverse(d, e) * product[(std::size_t)e][c];
        rows[i][(std::size_t)d].push_back(value);
      }
    }
  }
  for (std::size_t i = 0; i < smoother.centres.size(); ++i)
    for (int d = 0; d < 3; ++d) {
      const std::vector<PetscInt> &columns = patterns[i][(std::size_t)d];
      if (columns.empty()) continue;
      PetscCall(MatSetValues(P, 1, &smoother.centres[i].rows[d], (PetscInt)columns.size(), columns.data(),
                             rows[i][(std::size_t)d].data(), INSERT_VALUES));
    }
  PetscCall(MatAssemblyBegin(P, MAT_FINAL_ASSEMBLY));
  PetscCall(MatAssemblyEnd(P, MAT_FINAL_ASSEMBLY));
  PetscFunctionReturn(PETSC_SUCCESS);
}

/// The coarse operator P^T J P, at every rebuild only: between rebuilds the coarse solver keeps its
/// factorization, so PCMG's own Galerkin product (at every set-up) would be wasted.
PetscErrorCode UpdateCoarseOperator(Mat operator_matrix, Smoother &smoother) {
  PetscFunctionBeginUser;
  if (!smoother.coarse_matrix) {
    // On several ranks the all-at-once algorithm, which gathers the remote contributions to each
    // coarse row into slots of their own before adding them in a fixed order: PETSc's default
    // sums them in message-arrival order, which changes the coarse operator's round-off from run
    // to run at three or more ranks.
    PetscMPIInt size;
    PetscCallMPI(MPI_Comm_size(PetscObjectComm((PetscObject)operator_matrix), &size));
    PetscCall(MatProductCreate(operator_matrix, smoother.interpolation, nullptr, &smoother.coarse_matrix));
    PetscCall(MatProductSetType(smoother.coarse_matrix, MATPRODUCT_PtAP));
    if (size > 1) PetscCall(MatProductSetAlgorithm(smoother.coarse_matrix, "allatonce"));
    PetscCall(MatProductSetFill(smoother.coarse_matrix, PETSC_DEFAULT));
    PetscCall(MatProductSetFromOptions(smoother.coarse_matrix));
    PetscCall(MatProductSymbolic(smoother.coarse_matrix));
    PetscCall(KSPSetOperators(smoother.coarse, smoother.coarse_matrix, smoother.coarse_matrix));
  }
  PetscCall(MatProductNumeric(smoother.coarse_matrix));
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
  // PCMG sets up the fine smoother after the Galerkin product and before the coarse solver: this
  // decides for both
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
  const PetscInt singular_line = smoother->lines.Factor(rows, row_start, columns, values);
  PetscCall(MatSeqAIJRestoreArrayRead(block, &values));
  PetscCall(MatRestoreRowIJ(block, 0, PETSC_FALSE, PETSC_FALSE, &rows, &row_start, &columns, &done));
  PetscCheck(singular < 0, PETSC_COMM_SELF, PETSC_ERR_MAT_LU_ZRPVT,
             "the cell multigrid's smoother met a singular cell block (patch %d): choose -linear_solver gamg",
             (int)singular);
  PetscCheck(singular_line < 0, PETSC_COMM_SELF, PETSC_ERR_MAT_LU_ZRPVT,
             "the cell multigrid's smoother met a singular line block (line %d): choose -linear_solver gamg "
             "or -cell_multigrid_lines false",
             (int)singular_line);
  if (smoother->harmonic) PetscCall(UpdateHarmonicRows(operator_matrix, *smoother)); // collective
  PetscCall(UpdateCoarseOperator(operator_matrix, *smoother));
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
  smoother->lines.Apply(r, z);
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
  PetscCall(MatDestroy(&smoother->interpolation));
  PetscCall(MatDestroy(&smoother->coarse_matrix));
  PetscCall(MatDestroy(&smoother->product));
  PetscCall(MatDestroy(&smoother->centre_matrix));
  PetscCall(ISDestroy(&smoother->centre_rows));
  PetscCall(ISDestroy(&smoother->all_columns));
  delete smoother;
  PetscFunctionReturn(PETSC_SUCCESS);
}

/// Per owned coordinate: 1 where it is constrained (constrained_rows: global rows, increasing).
std::vector<char> ConstrainedFlags(const DistributedLattice &distributed,
                                   const std::vector<PetscInt> &constrained_rows) {
  std::vector<char> constrained(3 * (std::size_t)distributed.OwnedCount(), 0);
  for (const PetscInt row : constrained_rows)
    constrained[(std::size_t)(row - 3 * distributed.OwnedOffset())] = 1;
  return constrained;
}

} // namespace

PetscErrorCode ReadCellMultigridOptions(MPI_Comm comm, CellMultigridOptions &options) {
  PetscFunctionBeginUser;
  PetscOptionsBegin(comm, nullptr, "cell multigrid options (linear_solver cell_multigrid)", "mss");
  PetscCall(ReadSwitchOption(PetscOptionsObject, "-cell_multigrid_reuse",
                             "keep patches and coarse factorization for one time or load step",
                             options.reuse));
  PetscCall(ReadSwitchOption(PetscOptionsObject, "-cell_multigrid_lines", "line patches in the smoother",
                             options.lines));
  PetscCall(ReadSwitchOption(PetscOptionsObject, "-cell_multigrid_harmonic",
                             "J-harmonic cell-centre rows in the interpolation", options.harmonic));
  PetscOptionsEnd();
  PetscFunctionReturn(PETSC_SUCCESS);
}

GlobalId CellMultigridCoarseCount(const Lattice &lattice) {
  const CoarseGrid grid(lattice);
  GlobalId count = 0;
  for (GlobalId k = 0; k < grid.size[2]; ++k)
    for (GlobalId j = 0; j < grid.size[1]; ++j)
      for (GlobalId i = 0; i < grid.size[0]; ++i)
        count += ParticleExists(lattice, 2 * i, 2 * j, 2 * k);
  return count;
}

PetscErrorCode AssembleCellInterpolation(const Lattice &lattice, const DistributedLattice &distributed,
                                         const std::vector<PetscInt> &constrained_rows, Mat *interpolation) {
  const std::vector<char> constrained = ConstrainedFlags(distributed, constrained_rows);
  PetscFunctionBeginUser;
  PetscCall(AssembleInterpolation(lattice, distributed, constrained, false, interpolation));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode SetCellMultigrid(KSP ksp, const Lattice &lattice, const DistributedLattice &distributed,
                                const std::vector<PetscInt> &constrained_rows) {
  const std::vector<char> constrained = ConstrainedFlags(distributed, constrained_rows);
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
  CellMultigridOptions options;
  PetscCall(ReadCellMultigridOptions(distributed.Comm(), options));
  PetscCall(KSPSetType(ksp, KSPCG));
  PetscCall(KSPSetTolerances(ksp, 1e-8, PETSC_DEFAULT, PETSC_DEFAULT, 2000));
  PetscCall(KSPGetPC(ksp, &pc));
  PetscCall(PCSetType(pc, PCMG));
  PetscCall(PCMGSetLevels(pc, 2, nullptr));
  PetscCall(PCMGSetType(pc, PC_MG_MULTIPLICATIVE));
  // P^T J P by the smoother's set-up; EXTERNAL, not NONE: NONE makes PCMG restrict through the DM
  // that SNES attaches (a DMShell without vectors)
  PetscCall(PCMGSetGalerkin(pc, PC_MG_GALERKIN_EXTERNAL));
  const bool lines = options.lines, harmonic = options.harmonic;
  PetscCall(AssembleInterpolation(lattice, distributed, constrained, harmonic, &interpolation));
  PetscCall(PCMGSetInterpolation(pc, 1, interpolation));

  PetscCall(PCMGGetSmoother(pc, 1, &smoother));
  PetscCall(KSPSetType(smoother, KSPCHEBYSHEV));
  PetscCall(KSPChebyshevEstEigSet(smoother, 0, 0.1, 0, 1.1));
  PetscCall(KSPSetTolerances(smoother, PETSC_DEFAULT, PETSC_DEFAULT, PETSC_DEFAULT, 2));
  PetscCall(KSPGetPC(smoother, &smoother_pc));
  PetscCall(PCSetType(smoother_pc, PCSHELL));
  auto *state = new Smoother;
  PetscCall(BuildSmoother(lattice, distributed, constrained, lines, *state));
  state->interpolation = interpolation; // the reference this function held
  state->harmonic = harmonic;
  if (harmonic) {
    const std::vector<PetscInt> blocks = distributed.LocalToGlobalBlocks();
    for (PetscInt p = 0; p < distributed.OwnedCount(); ++p) {
      const std::array<GlobalId, 3> index = lattice.ParticleIndex(distributed.ParticleIds()[p]);
      if (index[0] % 2 == 0 || index[1] % 2 == 0 || index[2] % 2 == 0) continue;
      Centre centre;
      for (int d = 0; d < 3; ++d) {
        centre.rows[d] = 3 * blocks[(std::size_t)p] + d;
        centre.free[d] = !constrained[(std::size_t)(3 * p + d)];
      }
      state->centres.push_back(centre);
    }
  }
  PetscCall(PCShellSetContext(smoother_pc, state));
  PetscCall(PCShellSetSetUp(smoother_pc, SmootherSetUp));
  PetscCall(PCShellSetApply(smoother_pc, SmootherApply));
  PetscCall(PCShellSetDestroy(smoother_pc, SmootherDestroy));
  PetscCall(PCShellSetName(smoother_pc, smoother_name));

  PetscCall(PCMGGetCoarseSolve(pc, &coarse));
  PetscCall(SetDirectSolver(coarse, true));
  state->coarse = coarse;
  { // an empty operator of the coarse size until the first set-up computes P^T J P (PCMG sizes its
    // coarse vectors from it before the smoothers are set up)
    Mat placeholder;
    PetscInt rows, global_rows;
    PetscCall(MatGetLocalSize(interpolation, nullptr, &rows));
    PetscCall(MatGetSize(interpolation, nullptr, &global_rows));
    PetscCall(MatCreateAIJ(distributed.Comm(), rows, rows, global_rows, global_rows, 0, nullptr, 0, nullptr,
                           &placeholder));
    PetscCall(MatAssemblyBegin(placeholder, MAT_FINAL_ASSEMBLY));
    PetscCall(MatAssemblyEnd(placeholder, MAT_FINAL_ASSEMBLY));
    PetscCall(KSPSetOperators(coarse, placeholder, placeholder));
    PetscCall(MatDestroy(&placeholder));
  }
  state->reuse = options.reuse;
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
