// Resections, cuts and tears found after a step (topology_events.hpp).
#include "simulation/topology_events.hpp"

#include "model/element_topology.hpp"
#include "model/tool_geometry.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <iterator>
#include <limits>
#include <map>

namespace mss {

namespace {

/// Every rank's values, concatenated in rank order. Collective.
PetscErrorCode GatherValues(MPI_Comm comm, const std::vector<double> &local, std::vector<double> &all) {
  PetscMPIInt size;
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Comm_size(comm, &size));
  int count = (int)local.size();
  std::vector<int> counts(size), offsets(size + 1, 0);
  PetscCallMPI(MPI_Allgather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, comm));
  for (int r = 0; r < size; ++r)
    offsets[r + 1] = offsets[r] + counts[r];
  all.resize(offsets[size]);
  PetscCallMPI(MPI_Allgatherv(local.data(), count, MPI_DOUBLE, all.data(), counts.data(), offsets.data(),
                              MPI_DOUBLE, comm));
  PetscFunctionReturn(PETSC_SUCCESS);
}

/// Every rank's ids, sorted and unique. Collective.
PetscErrorCode GatherIds(MPI_Comm comm, const std::vector<GlobalId> &local, std::vector<GlobalId> &all) {
  PetscFunctionBeginUser;
  std::vector<double> values(local.begin(), local.end()), gathered;
  PetscCall(GatherValues(comm, values, gathered));
  all.assign(gathered.begin(), gathered.end());
  std::sort(all.begin(), all.end());
  all.erase(std::unique(all.begin(), all.end()), all.end());
  PetscFunctionReturn(PETSC_SUCCESS);
}

Eigen::Vector3d Corner(const PetscScalar *x, const PetscInt *corners, PetscInt cell, int a) {
  return Eigen::Map<const Eigen::Vector3d>(x + 3 * corners[8 * cell + a]);
}

Eigen::Vector3d CellCentre(const PetscScalar *x, const PetscInt *corners, PetscInt cell) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int a = 0; a < corner_count; ++a)
    sum += Corner(x, corners, cell, a);
  return sum / corner_count;
}

/// Centre of the cell's face on the `high` side of `axis`.
Eigen::Vector3d FaceCentre(const PetscScalar *x, const PetscInt *corners, PetscInt cell, int axis,
                           bool high) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int a = 0; a < corner_count; ++a)
    if (CornerOffset(a, axis) == (int)high) sum += Corner(x, corners, cell, a);
  return sum / 4;
}

/// Whether segment [p, q] meets triangle (a, b, c) (Moller-Trumbore, closed).
bool SegmentMeetsTriangle(const Eigen::Vector3d &p, const Eigen::Vector3d &q, const Eigen::Vector3d &a,
                          const Eigen::Vector3d &b, const Eigen::Vector3d &c) {
  const Eigen::Vector3d direction = q - p, e1 = b - a, e2 = c - a;
  const Eigen::Vector3d h = direction.cross(e2);
  const double determinant = e1.dot(h);
  if (std::abs(determinant) < 1e-30) return false; // parallel
  const Eigen::Vector3d s = p - a;
  const double u = s.dot(h) / determinant;
  if (u < 0 || u > 1) return false;
  const Eigen::Vector3d w = s.cross(e1);
  const double v = direction.dot(w) / determinant;
  if (v < 0 || u + v > 1) return false;
  const double t = e2.dot(w) / determinant;
  return t >= 0 && t <= 1;
}

/// Neighbour of cell index c along axis (side -1 or +1), and the id of the face between them.
bool Neighbour(const Lattice &grid, std::array<GlobalId, 3> c, int axis, int side, GlobalId &face) {
  c[axis] += side;
  if (!grid.CellExists(c[0], c[1], c[2])) return false;
  if (side < 0) {
    face = Lattice::FaceId(grid.CellId(c[0], c[1], c[2]), axis);
  } else {
    c[axis] -= side;
    face = Lattice::FaceId(grid.CellId(c[0], c[1], c[2]), axis);
  }
  return !grid.FaceSeparated(face);
}

} // namespace

void TopologyEvents::Setup(const Scene &scene, const std::vector<double> &saved, double start_time) {
  removals_ = scene.removals;
  removal_done_.assign(removals_.size(), 0);
  tear_strain_ = scene.tear_strain;
  tear_most_strained_ = scene.problem == ProblemKind::statics;
  blades_.clear();
  for (size_t t = 0; t < scene.tools.size(); ++t)
    if (scene.tools[t].cuts) blades_.push_back({t, scene.tools[t].motion.start, {}});
  active_ = scene.ChangesTopology();
  if (saved.empty()) { // a new run, or a checkpoint without this state: past removals are done
    for (size_t n = 0; n < removals_.size(); ++n)
      removal_done_[n] = start_time > 0 && removals_[n].time < start_time;
    return;
  }
  size_t at = 0;
  for (size_t n = 0; n < removals_.size() && at < saved.size(); ++n)
    removal_done_[n] = saved[at++] != 0;
  for (Blade &blade : blades_) {
    if (at + 4 > saved.size()) break;
    blade.previous = Eigen::Vector3d(saved.data() + at);
    const size_t sweeps = (size_t)saved[at + 3];
    at += 4;
    for (size_t n = 0; n < sweeps && at + 13 <= saved.size(); ++n, at += 13)
      blade.trail.push_back({Eigen::Vector3d(saved.data() + at), Eigen::Vector3d(saved.data() + at + 3),
                             Eigen::Vector3d(saved.data() + at + 6), Eigen::Vector3d(saved.data() + at + 9),
                             saved[at + 12]});
  }
}

std::vector<double> TopologyEvents::Scalars() const {
  std::vector<double> scalars(removal_done_.begin(), removal_done_.end());
  for (const Blade &blade : blades_) {
    scalars.insert(scalars.end(), blade.previous.data(), blade.previous.data() + 3);
    scalars.push_back((double)blade.trail.size());
    for (const Sweep &w : blade.trail) {
      for (const Eigen::Vector3d *point : {&w.a0, &w.b0, &w.a1, &w.b1})
        scalars.insert(scalars.end(), point->data(), point->data() + 3);
      scalars.push_back(w.travel);
    }
  }
  return scalars;
}

PetscErrorCode TopologyEvents::Detect(const MechanicalSystem &system, Vec positions, double time,
                                      TopologyChange &change) {
  PetscFunctionBeginUser;
  change = TopologyChange{};
  if (!active_) PetscFunctionReturn(PETSC_SUCCESS);
  const double start = MPI_Wtime();
  const MPI_Comm comm = system.Lattice().Comm();
  Vec local;
  const PetscScalar *x;
  PetscCall(VecGhostGetLocalForm(positions, &local));
  PetscCall(VecGetArrayRead(local, &x));
  std::vector<GlobalId> cells, cut, torn;
  PetscCall(DetectRemovals(system, x, time, cells));
  PetscCall(DetectCuts(system, x, cut));
  if (tear_strain_ > 0) PetscCall(DetectTears(system, x, torn));
  PetscCall(VecRestoreArrayRead(local, &x));
  PetscCall(VecGhostRestoreLocalForm(positions, &local));
  // the ranks' removed cells and cut faces in one gather: removed cells as -1 - id
  std::vector<GlobalId> found = cut, all_found, all_cut, all_torn;
  for (GlobalId cell : cells)
    found.push_back(-1 - cell);
  PetscCall(GatherIds(comm, found, all_found));
  for (GlobalId id : all_found)
    if (id < 0)
      change.removed_cells.push_back(-1 - id);
    else
      all_cut.push_back(id);
  std::sort(change.removed_cells.begin(), change.removed_cells.end());
  all_torn = torn; // decided alike on every rank from gathered strains
  std::sort(all_torn.begin(), all_torn.end());
  all_torn.erase(std::unique(all_torn.begin(), all_torn.end()), all_torn.end());
  std::set_union(all_cut.begin(), all_cut.end(), all_torn.begin(), all_torn.end(),
                 std::back_inserter(change.separated_faces));
  change.cut_faces = (GlobalId)all_cut.size();
  change.torn_faces = (GlobalId)change.separated_faces.size() - change.cut_faces;
  counts_.detect_seconds += MPI_Wtime() - start;
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode TopologyEvents::DetectRemovals(const MechanicalSystem &system, const PetscScalar *x,
                                              double time, std::vector<GlobalId> &cells) {
  PetscFunctionBeginUser;
  const DistributedLattice &lattice = system.Lattice();
  const PetscInt *corners = lattice.Corners().data();
  for (size_t n = 0; n < removals_.size(); ++n) {
    if (removal_done_[n] || time < removals_[n].time * (1 - 1e-12)) continue;
    removal_done_[n] = 1;
    for (PetscInt c = 0; c < lattice.LocalCellCount(); ++c)
      if (DistanceToTool(removals_[n].region, removals_[n].center, CellCentre(x, corners, c)).gap <= 0)
        cells.push_back(lattice.CellIds()[c]);
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode TopologyEvents::LargestDisplacement(const MechanicalSystem &system, const PetscScalar *x,
                                                   double &largest) {
  const DistributedLattice &lattice = system.Lattice();
  Vec local;
  const PetscScalar *x0;
  PetscFunctionBeginUser;
  PetscCall(VecGhostGetLocalForm(system.Model().ReferencePositions(), &local));
  PetscCall(VecGetArrayRead(local, &x0));
  double squared = 0;
  for (PetscInt q = 0; q < 3 * lattice.LocalCount(); q += 3) {
    const double dx = x[q] - x0[q], dy = x[q + 1] - x0[q + 1], dz = x[q + 2] - x0[q + 2];
    squared = std::max(squared, dx * dx + dy * dy + dz * dz);
  }
  PetscCall(VecRestoreArrayRead(local, &x0));
  PetscCall(VecGhostRestoreLocalForm(system.Model().ReferencePositions(), &local));
  largest = std::sqrt(squared);
  PetscFunctionReturn(PETSC_SUCCESS);
}

// The blade swept the quadrilateral between its segments at the last and at this detection; its
// trail keeps the sweeps of the last h of travel. A cell's centre is within the largest particle
// displacement of its rest centre, so only the local cells whose rest centre lies in the trail's
// box widened by it are tested (by lattice index, in increasing id as the local cells are).
PetscErrorCode TopologyEvents::DetectCuts(const MechanicalSystem &system, const PetscScalar *x,
                                          std::vector<GlobalId> &faces) {
  PetscFunctionBeginUser;
  const DistributedLattice &lattice = system.Lattice();
  const Lattice &grid = lattice.GetLattice();
  const PetscInt *corners = lattice.Corners().data();
  const double h = grid.Spacing();
  double largest = -1; // computed once, for the first blade that moved
  for (Blade &blade : blades_) {
    const ToolShape &shape = system.Tools().Description(blade.tool).shape;
    const Eigen::Vector3d now = system.Tools().Center(blade.tool);
    const Eigen::Vector3d half = 0.5 * shape.length * shape.axis;
    const double travel = (now - blade.previous).norm();
    if (travel > 0)
      blade.trail.push_back({blade.previous - half, blade.previous + half, now - half, now + half, travel});
    blade.previous = now;
    double kept = 0;
    for (const Sweep &sweep : blade.trail)
      kept += sweep.travel;
    while (blade.trail.size() > 1 && kept - blade.trail.front().travel >= h) {
      kept -= blade.trail.front().travel;
      blade.trail.erase(blade.trail.begin());
    }
    if (blade.trail.empty() || travel == 0) continue; // cuts only while it moves
    Eigen::Vector3d low = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), high = -low;
    for (const Sweep &sweep : blade.trail)
      for (const Eigen::Vector3d *point : {&sweep.a0, &sweep.b0, &sweep.a1, &sweep.b1})
        low = low.cwiseMin(*point), high = high.cwiseMax(*point);
    low.array() -= h, high.array() += h;
    if (largest < 0) PetscCall(LargestDisplacement(system, x, largest));
    std::array<GlobalId, 3> first, last; // the cells whose rest centre (i + 1/2) h can be in the box
    for (int d = 0; d < 3; ++d) {
      first[d] = std::max<GlobalId>(0, (GlobalId)std::ceil((low[d] - largest) / h - 0.5));
      last[d] = std::min<GlobalId>(grid.Cells()[d] - 1, (GlobalId)std::floor((high[d] + largest) / h - 0.5));
    }
    for (GlobalId k = first[2]; k <= last[2]; ++k)
      for (GlobalId j = first[1]; j <= last[1]; ++j)
        for (GlobalId i = first[0]; i <= last[0]; ++i) {
          const PetscInt c = grid.CellExists(i, j, k) ? lattice.LocalCell(grid.CellId(i, j, k)) : -1;
          if (c < 0) continue;
          const Eigen::Vector3d centre = CellCentre(x, corners, c);
          if ((centre.array() < low.array()).any() || (centre.array() > high.array()).any()) continue;
          const std::array<GlobalId, 3> index = {i, j, k};
          for (int axis = 0; axis < 3; ++axis)
            for (int side : {-1, 1}) {
              GlobalId face;
              if (!Neighbour(grid, index, axis, side, face)) continue;
              const Eigen::Vector3d middle = FaceCentre(x, corners, c, axis, side > 0);
              for (const Sweep &w : blade.trail)
                if (SegmentMeetsTriangle(centre, middle, w.a0, w.b0, w.b1) ||
                    SegmentMeetsTriangle(centre, middle, w.a0, w.b1, w.a1)) {
                  faces.push_back(face);
                  break;
                }
            }
        }
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

namespace {

/// The axial strain of local cell c along axis: the mean strain of its 4 edges along it.
double AxialStrain(const PetscScalar *x, const PetscInt *corners, PetscInt c, int axis, double h) {
  double sum = 0;
  for (int a = 0; a < corner_count; ++a)
    if (CornerOffset(a, axis) == 0)
      sum += (Corner(x, corners, c, a + (1 << axis)) - Corner(x, corners, c, a)).norm();
  return sum / (4 * h) - 1;
}

/// The largest squared length of local cell c's 4 edges along axis (no square roots: a cell whose
/// edges are all shorter than h (1 + s) has an axial strain below s).
double LongestEdgeSquared(const PetscScalar *x, const PetscInt *corners, PetscInt c, int axis) {
  double longest = 0;
  for (int a = 0; a < corner_count; ++a)
    if (CornerOffset(a, axis) == 0) {
      const PetscScalar *p = x + 3 * corners[8 * c + a], *q = x + 3 * corners[8 * c + a + (1 << axis)];
      const double dx = q[0] - p[0], dy = q[1] - p[1], dz = q[2] - p[2];
      longest = std::max(longest, dx * dx + dy * dy + dz * dz);
    }
  return longest;
}

/// The faces, along each candidate's axis, whose two cells' mean strain exceeds `tear` (with
/// `most_strained`, only the face(s) of the largest strain); candidates and known: (cell, axis,
/// strain) triples, the same on every rank.
std::vector<GlobalId> TornFaces(const Lattice &grid, const std::vector<double> &candidates,
                                const std::vector<double> &known, double tear, bool most_strained) {
  std::map<std::pair<GlobalId, int>, double> strain_of;
  for (size_t n = 0; n < known.size(); n += 3)
    strain_of[{(GlobalId)known[n], (int)known[n + 1]}] = known[n + 2];
  std::vector<std::pair<double, GlobalId>> torn; // strain, face
  for (size_t n = 0; n < candidates.size(); n += 3) {
    const std::array<GlobalId, 3> index = grid.CellIndex((GlobalId)candidates[n]);
    const int axis = (int)candidates[n + 1];
    for (int side : {-1, 1}) {
      GlobalId face;
      if (!Neighbour(grid, index, axis, side, face)) continue;
      std::array<GlobalId, 3> other = index;
      other[axis] += side;
      const auto theirs = strain_of.find({grid.CellId(other[0], other[1], other[2]), axis});
      const double mean = theirs == strain_of.end() ? 0 : 0.5 * (candidates[n + 2] + theirs->second);
      if (mean > tear) torn.push_back({mean, face});
    }
  }
  double largest = 0;
  for (const auto &entry : torn)
    largest = std::max(largest, entry.first);
  std::vector<GlobalId> faces;
  for (const auto &entry : torn)
    if (!most_strained || entry.first >= largest * (1 - 1e-12)) faces.push_back(entry.second);
  return faces;
}

} // namespace

bool TopologyEvents::TearsExcluded(const DistributedLattice &lattice, const PetscScalar *x,
                                   double limit) const {
  const size_t count = 3 * (size_t)lattice.LocalCount();
  if (!tear_check_recorded_ || tear_checked_positions_.size() != count) return false;
  double moved = 0; // the largest squared distance a particle moved since the last full check
  for (size_t q = 0; q < count; q += 3) {
    const double dx = x[q] - tear_checked_positions_[q], dy = x[q + 1] - tear_checked_positions_[q + 1],
                 dz = x[q + 2] - tear_checked_positions_[q + 2];
    moved = std::max(moved, dx * dx + dy * dy + dz * dz);
  }
  // a margin far above the round-off of the lengths compared
  return tear_checked_longest_ + 2 * std::sqrt(moved) < limit * (1 - 1e-9);
}

void TopologyEvents::RecordTearCheck(const DistributedLattice &lattice, const PetscScalar *x,
                                     double longest) {
  tear_checked_positions_.assign(x, x + 3 * (size_t)lattice.LocalCount());
  tear_checked_longest_ = longest;
  tear_check_recorded_ = true;
}

// The cells above the tear strain and their neighbours' strains are gathered, so that every rank
// decides each face from both cells' strains. Each rank measures its cells' edges only where the
// particles moved enough since its last full check for an edge to pass h (1 + tear strain).
PetscErrorCode TopologyEvents::DetectTears(const MechanicalSystem &system, const PetscScalar *x,
                                           std::vector<GlobalId> &faces) {
  PetscFunctionBeginUser;
  const DistributedLattice &lattice = system.Lattice();
  const Lattice &grid = lattice.GetLattice();
  const std::vector<GlobalId> &ids = lattice.CellIds();
  const PetscInt *corners = lattice.Corners().data();
  const double h = grid.Spacing(), limit = h * (1 + tear_strain_);
  std::vector<double> candidates, all_candidates;
  if (!TearsExcluded(lattice, x, limit)) {
    double longest = 0;
    for (PetscInt c = 0; c < lattice.LocalCellCount(); ++c)
      for (int axis = 0; axis < 3; ++axis) {
        const double squared = LongestEdgeSquared(x, corners, c, axis);
        longest = std::max(longest, squared);
        if (squared <= limit * limit) continue;
        const double strain = AxialStrain(x, corners, c, axis, h);
        if (strain > tear_strain_)
          candidates.insert(candidates.end(), {(double)ids[c], (double)axis, strain});
      }
    RecordTearCheck(lattice, x, std::sqrt(longest));
  }
  PetscCall(GatherValues(lattice.Comm(), candidates, all_candidates));
  // the strains of the candidates' neighbours along the candidate's axis, from their ranks
  std::vector<double> neighbours, known;
  for (size_t n = 0; n < all_candidates.size(); n += 3) {
    const int axis = (int)all_candidates[n + 1];
    for (int side : {-1, 1}) {
      std::array<GlobalId, 3> index = grid.CellIndex((GlobalId)all_candidates[n]);
      index[axis] += side;
      if (!grid.CellExists(index[0], index[1], index[2])) continue;
      const GlobalId other = grid.CellId(index[0], index[1], index[2]);
      const auto found = std::lower_bound(ids.begin(), ids.end(), other);
      if (found == ids.end() || *found != other) continue;
      neighbours.insert(neighbours.end(),
                        {(double)other, (double)axis, AxialStrain(x, corners, found - ids.begin(), axis, h)});
    }
  }
  PetscCall(GatherValues(lattice.Comm(), neighbours, known));
  known.insert(known.end(), all_candidates.begin(), all_candidates.end());
  faces = TornFaces(grid, all_candidates, known, tear_strain_, tear_most_strained_);
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
