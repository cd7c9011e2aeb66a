// Contact with the rigid tools (tool_contact.hpp).
#include "contact/tool_contact.hpp"

#include "model/implicit_contact.hpp"
#include "model/tool_mesh.hpp"
#include "model/tool_motion.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace mss {

namespace {
constexpr GlobalId tile_edge = 4; ///< lattice points per tile edge

// The face of the bounding box that a cell index outside the box lies beyond, or -1 (inside).
int BoxFaceBeyond(const Lattice &lattice, const GlobalId (&cell)[3]) {
  for (int axis = 0; axis < 3; ++axis) {
    if (cell[axis] < 0) return 2 * axis;
    if (cell[axis] >= lattice.Cells()[axis]) return 2 * axis + 1;
  }
  return -1;
}

// Exposed cell faces around a particle: each contributes a quarter of its area h^2. A cell face
// on a face of the bounding box with a boundary condition is a support (a symmetry plane, a
// wall), not exposed. Only the cells that hold the particle count; a separated face is exposed.
int ExposedCorners(const Lattice &lattice, const std::array<FaceCondition, face_count> &faces,
                   GlobalId particle, int &cells) {
  const std::array<GlobalId, 3> point = lattice.ParticleIndex(particle);
  const GlobalId i = point[0], j = point[1], k = point[2];
  int exposed = 0;
  cells = 0;
  // only at a split point may the cells around hold other particles there
  const bool split = particle >= lattice.GridPointCount() || lattice.IsSplitPoint(i, j, k);
  for (int c = 0; c < 8; ++c) {
    const GlobalId ci = i - 1 + (c & 1), cj = j - 1 + ((c >> 1) & 1), ck = k - 1 + ((c >> 2) & 1);
    if (!lattice.CellExists(ci, cj, ck)) continue;
    if (split && lattice.CornerParticle(ci, cj, ck, 7 - c) != particle) continue;
    ++cells;
    // the three faces of the cell through the particle, and the cells across them
    const GlobalId across[3][3] = {{ci + (c & 1 ? -1 : 1), cj, ck},
                                   {ci, cj + ((c >> 1) & 1 ? -1 : 1), ck},
                                   {ci, cj, ck + ((c >> 2) & 1 ? -1 : 1)}};
    for (int axis = 0; axis < 3; ++axis) {
      const GlobalId(&n)[3] = across[axis];
      const int face = BoxFaceBeyond(lattice, n);
      if (!lattice.CellExists(n[0], n[1], n[2]))
        exposed += face < 0 || faces[face].kind == FaceKind::free;
      else if (split) // a separated face between them: the cell across holds another particle
        exposed += lattice.CornerParticle(n[0], n[1], n[2], (7 - c) ^ (1 << axis)) != particle;
    }
  }
  return exposed;
}
} // namespace

PetscErrorCode ToolContact::Setup(const DistributedLattice &lattice, const Scene &scene, Vec mass,
                                  double default_stiffness, const std::vector<PetscInt> &candidate_cells,
                                  double lightest_new_particle) {
  PetscFunctionBeginUser;
  lattice_ = &lattice;
  faces_ = scene.faces;
  if (scene.tools.empty()) PetscFunctionReturn(PETSC_SUCCESS);
  double lightest;
  PetscCall(BuildSurface(mass, candidate_cells, lightest));
  // the lightest surface particle bounds the contact's stable step (and the lightest particle a
  // change in place may make: the step stays)
  lightest_ = std::min(lightest, lightest_new_particle);
  for (const ToolDescription &description : scene.tools) {
    Tool tool;
    tool.description = description;
    const double k = description.stiffness > 0 ? description.stiffness : default_stiffness;
    tool.law = {k, k, description.friction};
    tool.center = description.motion.start;
    if (description.friction > 0) tool.history.resize(surface_.size());
    if (!description.cuts) largest_frequency_squared_ = std::max(largest_frequency_squared_, k / lightest_);
    tools_.push_back(std::move(tool));
  }
  reports_.resize(tools_.size());
  for (size_t t = 0; t < tools_.size(); ++t)
    reports_[t].position = tools_[t].center;
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode ToolContact::BuildSurface(Vec mass, const std::vector<PetscInt> &candidate_cells,
                                         double &lightest) {
  PetscFunctionBeginUser;
  const DistributedLattice &lattice = *lattice_;
  const Lattice &global = lattice.GetLattice();
  const double h = global.Spacing();
  std::vector<PetscInt> candidates; // owned corners of the candidate cells (work: the surface's)
  for (PetscInt c : candidate_cells)
    for (int a = 0; a < 8; ++a)
      if (lattice.Corners()[8 * c + a] < lattice.OwnedCount())
        candidates.push_back(lattice.Corners()[8 * c + a]);
  std::sort(candidates.begin(), candidates.end());
  candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
  // owned surface particles, sorted by tile
  std::vector<std::pair<GlobalId, PetscInt>> keyed;
  std::vector<double> area_of(candidates.size(), 0.0);
  for (size_t n = 0; n < candidates.size(); ++n) {
    const PetscInt p = candidates[n];
    const auto index = global.ParticleIndex(lattice.ParticleIds()[p]);
    int cells;
    const int exposed = ExposedCorners(global, faces_, lattice.ParticleIds()[p], cells);
    if (cells == 8 || exposed == 0) continue;
    area_of[n] = 0.25 * exposed * h * h;
    const std::array<GlobalId, 3> tiles = {global.Cells()[0] / tile_edge + 1,
                                           global.Cells()[1] / tile_edge + 1,
                                           global.Cells()[2] / tile_edge + 1};
    const GlobalId tile =
        index[0] / tile_edge + tiles[0] * (index[1] / tile_edge + tiles[1] * (index[2] / tile_edge));
    keyed.push_back({tile, (PetscInt)n});
  }
  std::sort(keyed.begin(), keyed.end());
  surface_.clear(), surface_area_.clear(), tile_start_.clear();
  for (size_t n = 0; n < keyed.size(); ++n) {
    if (n == 0 || keyed[n].first != keyed[n - 1].first) tile_start_.push_back((PetscInt)n);
    surface_.push_back(candidates[keyed[n].second]);
    surface_area_.push_back(area_of[keyed[n].second]);
  }
  tile_start_.push_back((PetscInt)keyed.size());
  tile_bounds_.resize(tile_start_.size() - 1);
  const PetscScalar *m;
  lightest = std::numeric_limits<double>::infinity();
  PetscCall(VecGetArrayRead(mass, &m));
  for (PetscInt p : surface_)
    lightest = std::min(lightest, (double)m[3 * p]);
  PetscCall(VecRestoreArrayRead(mass, &m));
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &lightest, 1, MPI_DOUBLE, MPI_MIN, lattice.Comm()));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode ToolContact::ChangeSurface(Vec mass, const std::vector<PetscInt> &candidate_cells,
                                          const std::vector<std::array<PetscInt, 2>> &copies) {
  PetscFunctionBeginUser;
  if (std::all_of(tools_.begin(), tools_.end(), [](const Tool &tool) { return tool.description.cuts; }))
    PetscFunctionReturn(PETSC_SUCCESS); // blades only: no contact surface is used
  // the friction histories through particle vectors, each new particle's from its parent
  std::vector<std::pair<std::string, Vec>> vectors;
  std::vector<double> scalars;
  PetscCall(SaveState(vectors, scalars));
  for (auto &entry : vectors) {
    Vec local;
    PetscScalar *v;
    PetscCall(VecGhostUpdateBegin(entry.second, INSERT_VALUES, SCATTER_FORWARD));
    PetscCall(VecGhostUpdateEnd(entry.second, INSERT_VALUES, SCATTER_FORWARD));
    PetscCall(VecGhostGetLocalForm(entry.second, &local));
    PetscCall(VecGetArray(local, &v));
    CopyParentEntries(v, copies);
    PetscCall(VecRestoreArray(local, &v));
    PetscCall(VecGhostRestoreLocalForm(entry.second, &local));
  }
  double lightest;
  PetscCall(BuildSurface(mass, candidate_cells, lightest));
  PetscCheck(lightest >= lightest_, lattice_->Comm(), PETSC_ERR_PLIB,
             "a change in place made a surface particle lighter than the contact's stable step allows");
  for (Tool &tool : tools_)
    if (!tool.history.empty()) tool.history.assign(surface_.size(), ContactHistory{});
  std::map<std::string, Vec> named(vectors.begin(), vectors.end());
  PetscCall(RestoreState(named, scalars));
  for (auto &entry : vectors)
    PetscCall(VecDestroy(&entry.second));
  PetscFunctionReturn(PETSC_SUCCESS);
}

void ToolContact::MoveTo(double time) {
  for (Tool &tool : tools_)
    if (tool.description.motion.kind != ToolMotionKind::input)
      tool.center = ToolCenter(tool.description.motion, time, 0.0, false);
    else // towards the target, reached after one sample interval
      tool.center =
          tool.sample_center +
          std::min(time - tool.sample_time, 1.0 / tool.description.motion.input_rate) * tool.sample_velocity;
}

void ToolContact::StartSample(Tool &tool, double time, const Eigen::Vector3d &target) {
  const double rate = tool.description.motion.input_rate;
  tool.sample_center = tool.center;
  tool.sample_velocity = (target - tool.center) * rate;
  tool.sample_time = time;
  tool.next_sample = time + 1.0 / rate;
}

PetscErrorCode ToolContact::OpenInputs(bool restart) {
  PetscFunctionBeginUser;
  for (Tool &tool : tools_) {
    const ToolMotion &motion = tool.description.motion;
    if (motion.kind != ToolMotionKind::input) continue;
    tool.input = std::make_unique<LiveInput>();
    Eigen::Vector3d target;
    PetscCall(
        tool.input->Open(lattice_->Comm(), motion.input, motion.input_timeout, motion.input_wait, target));
    if (!restart) StartSample(tool, 0.0, target);
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

void ToolContact::MoveToLoad(double load) {
  for (Tool &tool : tools_)
    tool.center = ToolCenter(tool.description.motion, 0.0, load, true);
}

void ToolContact::ComputeTileBounds(const PetscScalar *x) const {
  for (size_t t = 0; t + 1 < tile_start_.size(); ++t) {
    BoundingBox &box = tile_bounds_[t];
    box.lower.setConstant(std::numeric_limits<double>::infinity());
    box.upper.setConstant(-std::numeric_limits<double>::infinity());
    for (PetscInt s = tile_start_[t]; s < tile_start_[t + 1]; ++s) {
      const Eigen::Map<const Eigen::Vector3d> position(x + 3 * surface_[s]);
      box.lower = box.lower.cwiseMin(position);
      box.upper = box.upper.cwiseMax(position);
    }
  }
}

template <typename Visit> void ToolContact::ForEachContact(const PetscScalar *x, Visit &&visit) const {
  if (surface_.empty()) return;
  ComputeTileBounds(x);
  static const ContactHistory none;
  for (size_t t = 0; t < tools_.size(); ++t) {
    const Tool &tool = tools_[t];
    if (tool.description.cuts) continue; // a blade cuts (topology_events.cpp); it does not push
    const BoundingBox reach = ToolBoundingBox(tool.description.shape, tool.center);
    for (size_t tile = 0; tile + 1 < tile_start_.size(); ++tile) {
      if (!tile_bounds_[tile].Overlaps(reach)) continue;
      for (PetscInt s = tile_start_[tile]; s < tile_start_[tile + 1]; ++s) {
        const Eigen::Map<const Eigen::Vector3d> position(x + 3 * surface_[s]);
        const SurfaceDistance distance = DistanceToTool(tool.description.shape, tool.center, position);
        if (!(distance.gap < 0)) continue;
        const ContactHistory &previous = tool.history.empty() ? none : tool.history[s];
        visit(t, s, EvaluateContact(tool.law, distance, position - tool.center, previous));
      }
    }
  }
}

PetscErrorCode ToolContact::CheckStart(Vec positions) const {
  const PetscScalar *x;
  PetscFunctionBeginUser;
  if (tools_.empty()) PetscFunctionReturn(PETSC_SUCCESS);
  std::vector<int> inside(tools_.size(), 0);
  PetscCall(VecGetArrayRead(positions, &x));
  const double tolerance =
      1e-9 * lattice_->GetLattice().Spacing(); // a tool touching the surface is not inside
  // every particle: a tool may start wholly inside; a blade (no contact force) may start anywhere
  for (size_t t = 0; t < tools_.size(); ++t)
    for (PetscInt p = 0; p < lattice_->OwnedCount() && !inside[t] && !tools_[t].description.cuts; ++p)
      inside[t] = DistanceToTool(tools_[t].description.shape, tools_[t].center,
                                 Eigen::Map<const Eigen::Vector3d>(x + 3 * p))
                      .gap < -tolerance;
  PetscCall(VecRestoreArrayRead(positions, &x));
  PetscCallMPI(
      MPI_Allreduce(MPI_IN_PLACE, inside.data(), (int)inside.size(), MPI_INT, MPI_MAX, lattice_->Comm()));
  for (size_t t = 0; t < tools_.size(); ++t) {
    const Eigen::Vector3d &c = tools_[t].center;
    PetscCheck(
        !inside[t], lattice_->Comm(), PETSC_ERR_USER_INPUT,
        "tool_%s_position = %g,%g,%g starts inside the body: move the tool so that it does not overlap "
        "the lattice at the start",
        tools_[t].description.name.c_str(), c.x(), c.y(), c.z());
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode ToolContact::AddForces(Vec positions, Vec forces) const {
  const PetscScalar *x;
  PetscScalar *f;
  PetscFunctionBeginUser;
  PetscCall(VecGetArrayRead(positions, &x));
  PetscCall(VecGetArray(forces, &f));
  ForEachContact(x, [&](size_t, PetscInt s, const ContactResponse &response) {
    Eigen::Map<Eigen::Vector3d>(f + 3 * surface_[s]) += response.force;
  });
  PetscCall(VecRestoreArray(forces, &f));
  PetscCall(VecRestoreArrayRead(positions, &x));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode ToolContact::CollectForces(Vec positions, std::vector<ParticleContactForce> &forces) const {
  const PetscScalar *x;
  PetscFunctionBeginUser;
  forces.clear();
  PetscCall(VecGetArrayRead(positions, &x));
  ForEachContact(x, [&](size_t t, PetscInt s, const ContactResponse &response) {
    forces.push_back({t, s, response.force});
  });
  PetscCall(VecRestoreArrayRead(positions, &x));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode ToolContact::SolveImplicit(Vec positions, Vec inverse_mass, double step_squared,
                                          std::vector<ParticleContactForce> &forces) const {
  const PetscScalar *w;
  PetscScalar *x;
  PetscFunctionBeginUser;
  PetscCall(VecGetArray(positions, &x));
  PetscCall(VecGetArrayRead(inverse_mass, &w));
  for (const ParticleContactForce &contact : forces) { // u: the positions without these forces
    const PetscInt p = surface_[contact.surface];
    for (int d = 0; d < 3; ++d)
      x[3 * p + d] -= step_squared * w[3 * p + d] * contact.force[d];
  }
  std::vector<ParticleContactForce> inside;
  ForEachContact(x, [&](size_t t, PetscInt s, const ContactResponse &) {
    inside.push_back({t, s, Eigen::Vector3d::Zero()});
  });
  const double tolerance = 1e-12 * lattice_->GetLattice().Spacing();
  static const ContactHistory none;
  forces.clear();
  for (const ParticleContactForce &contact : inside) { // in ForEachContact's order: tool by tool
    const Tool &tool = tools_[contact.tool];
    const PetscInt p = surface_[contact.surface];
    Eigen::Map<Eigen::Vector3d> position(x + 3 * p);
    if (!(DistanceToTool(tool.description.shape, tool.center, position).gap < 0))
      continue; // placed out of this tool by an earlier one
    const ImplicitContactResult result = SolveImplicitContact(
        tool.law, tool.description.shape, tool.center, position, Eigen::Map<const Eigen::Vector3d>(w + 3 * p),
        step_squared, tool.history.empty() ? none : tool.history[contact.surface], tolerance);
    position = result.position;
    forces.push_back({contact.tool, contact.surface, result.response.force});
  }
  PetscCall(VecRestoreArrayRead(inverse_mass, &w));
  PetscCall(VecRestoreArray(positions, &x));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode ToolContact::AddStiffness(Vec positions, Mat matrix, bool symmetric) const {
  const PetscScalar *x;
  PetscFunctionBeginUser;
  PetscCall(VecGetArrayRead(positions, &x));
  std::vector<std::pair<PetscInt, Eigen::Matrix3d>> blocks;
  ForEachContact(x, [&](size_t, PetscInt s, const ContactResponse &response) {
    blocks.push_back(
        {lattice_->OwnedOffset() + surface_[s],
         symmetric ? response.stiffness : Eigen::Matrix3d(response.stiffness + response.unsymmetric)});
  });
  PetscCall(VecRestoreArrayRead(positions, &x));
  for (auto &[row, block] : blocks) {
    const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> values = block;
    PetscCall(MatSetValuesBlocked(matrix, 1, &row, 1, &row, values.data(), ADD_VALUES));
  }
  PetscCall(MatAssemblyBegin(matrix, MAT_FINAL_ASSEMBLY));
  PetscCall(MatAssemblyEnd(matrix, MAT_FINAL_ASSEMBLY));
  PetscFunctionReturn(PETSC_SUCCESS);
}

void ToolContact::RecordHistories(Tool &tool, const PetscScalar *x,
                                  const std::vector<std::pair<PetscInt, ContactHistory>> &contacts) const {
  for (PetscInt s : tool.known) // forgotten unless near the tool again
    tool.history[s] = ContactHistory{};
  tool.known.clear();
  // out of contact within one lattice spacing of the tool's box: where the particle is now (the
  // tiles' bounds of the last evaluation at these positions select the candidates)
  const BoundingBox reach =
      ToolBoundingBox(tool.description.shape, tool.center).Grown(lattice_->GetLattice().Spacing());
  for (size_t tile = 0; tile + 1 < tile_start_.size(); ++tile) {
    if (!tile_bounds_[tile].Overlaps(reach)) continue;
    for (PetscInt s = tile_start_[tile]; s < tile_start_[tile + 1]; ++s) {
      const Eigen::Map<const Eigen::Vector3d> position(x + 3 * surface_[s]);
      if (!reach.Contains(position)) continue;
      tool.history[s] = {position - tool.center, false, true};
      tool.known.push_back(s);
    }
  }
  for (const auto &[s, history] : contacts) {
    if (!tool.history[s].known) tool.known.push_back(s);
    tool.history[s] = history;
  }
}

PetscErrorCode ToolContact::Commit(Vec positions, double time) {
  const PetscScalar *x;
  PetscFunctionBeginUser;
  if (tools_.empty()) PetscFunctionReturn(PETSC_SUCCESS);
  std::vector<double> sums(4 * tools_.size(), 0.0); // force x, y, z and contacts per tool
  std::vector<std::vector<std::pair<PetscInt, ContactHistory>>> updates(tools_.size());
  PetscCall(VecGetArrayRead(positions, &x));
  ForEachContact(x, [&](size_t t, PetscInt s, const ContactResponse &response) {
    for (int d = 0; d < 3; ++d)
      sums[4 * t + d] -= response.force[d];
    sums[4 * t + 3] += 1;
    if (!tools_[t].history.empty()) updates[t].push_back({s, response.history});
  });
  for (size_t t = 0; t < tools_.size(); ++t)
    if (!tools_[t].history.empty()) RecordHistories(tools_[t], x, updates[t]);
  PetscCall(VecRestoreArrayRead(positions, &x));
  PetscCallMPI(
      MPI_Allreduce(MPI_IN_PLACE, sums.data(), (int)sums.size(), MPI_DOUBLE, MPI_SUM, lattice_->Comm()));
  for (size_t t = 0; t < tools_.size(); ++t) {
    reports_[t].force = Eigen::Vector3d(sums[4 * t], sums[4 * t + 1], sums[4 * t + 2]);
    reports_[t].contacts = (GlobalId)sums[4 * t + 3];
    reports_[t].position = tools_[t].center;
  }
  for (size_t t = 0; t < tools_.size(); ++t) {
    Tool &tool = tools_[t];
    const double interval = 1.0 / tool.description.motion.input_rate;
    if (!tool.input || time < tool.next_sample - 1e-9 * interval) continue;
    Eigen::Vector3d target = tool.sample_center + interval * tool.sample_velocity;
    PetscCall(
        tool.input->Exchange(time, reports_[t].force, tool.center, (long long)reports_[t].contacts, target));
    StartSample(tool, time, target);
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode ToolContact::ContactTraction(Vec positions, Vec traction, Vec pressure) const {
  const PetscScalar *x;
  PetscScalar *p, *normal;
  PetscFunctionBeginUser;
  PetscCall(VecSet(traction, 0.0));
  PetscCall(VecSet(pressure, 0.0));
  if (tools_.empty()) PetscFunctionReturn(PETSC_SUCCESS);
  PetscCall(VecGetArrayRead(positions, &x));
  PetscCall(VecGetArray(traction, &p));
  PetscCall(VecGetArray(pressure, &normal));
  ForEachContact(x, [&](size_t, PetscInt s, const ContactResponse &response) {
    Eigen::Map<Eigen::Vector3d>(p + 3 * surface_[s]) += response.force / surface_area_[s];
    normal[3 * surface_[s]] += response.normal_force / surface_area_[s];
  });
  PetscCall(VecRestoreArray(pressure, &normal));
  PetscCall(VecRestoreArray(traction, &p));
  PetscCall(VecRestoreArrayRead(positions, &x));
  PetscFunctionReturn(PETSC_SUCCESS);
}

std::vector<FrameSurface> ToolContact::Surfaces(double plane_size) const {
  std::vector<FrameSurface> surfaces;
  for (const Tool &tool : tools_) {
    const SurfaceMesh mesh = ToolSurfaceMesh(tool.description.shape, tool.center, plane_size);
    surfaces.push_back({"tool_" + tool.description.name, mesh.points, mesh.triangles});
  }
  return surfaces;
}

PetscErrorCode ToolContact::SaveState(std::vector<std::pair<std::string, Vec>> &vectors,
                                      std::vector<double> &scalars) const {
  PetscFunctionBeginUser;
  for (const Tool &tool : tools_) {
    for (const Eigen::Vector3d *v : {&tool.center, &tool.sample_center, &tool.sample_velocity})
      scalars.insert(scalars.end(), v->data(), v->data() + 3);
    scalars.insert(scalars.end(), {tool.sample_time, tool.next_sample});
    if (tool.history.empty()) continue;
    Vec anchor, state;
    PetscCall(lattice_->CreateParticleVector(&anchor));
    PetscCall(VecDuplicate(anchor, &state));
    PetscCall(VecSet(anchor, 0.0));
    PetscCall(VecSet(state, 0.0));
    PetscScalar *a, *s;
    PetscCall(VecGetArray(anchor, &a));
    PetscCall(VecGetArray(state, &s));
    for (size_t n = 0; n < surface_.size(); ++n) { // state: 0 unknown, 1 known, 2 in contact
      Eigen::Map<Eigen::Vector3d>(a + 3 * surface_[n]) = tool.history[n].anchor;
      s[3 * surface_[n]] = tool.history[n].active ? 2 : tool.history[n].known ? 1 : 0;
    }
    PetscCall(VecRestoreArray(state, &s));
    PetscCall(VecRestoreArray(anchor, &a));
    vectors.push_back({"tool_" + tool.description.name + "_anchor", anchor});
    vectors.push_back({"tool_" + tool.description.name + "_state", state});
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode ToolContact::RestoreState(const std::map<std::string, Vec> &vectors,
                                         const std::vector<double> &scalars) {
  PetscFunctionBeginUser;
  constexpr size_t per_tool = 11;
  PetscCheck(scalars.size() == per_tool * tools_.size(), lattice_->Comm(), PETSC_ERR_USER_INPUT,
             "the checkpoint holds the state of %d tools, the scene has %d: restart with the scene's tools",
             (int)(scalars.size() / per_tool), (int)tools_.size());
  for (size_t t = 0; t < tools_.size(); ++t) {
    Tool &tool = tools_[t];
    const double *v = scalars.data() + per_tool * t;
    tool.center = Eigen::Vector3d(v[0], v[1], v[2]);
    tool.sample_center = Eigen::Vector3d(v[3], v[4], v[5]);
    tool.sample_velocity = Eigen::Vector3d(v[6], v[7], v[8]);
    tool.sample_time = v[9], tool.next_sample = v[10];
    reports_[t].position = tool.center;
    if (tool.history.empty()) continue;
    const std::string name = "tool_" + tool.description.name;
    const auto anchor = vectors.find(name + "_anchor"), state = vectors.find(name + "_state");
    PetscCheck(anchor != vectors.end() && state != vectors.end(), lattice_->Comm(), PETSC_ERR_USER_INPUT,
               "the checkpoint has no friction state of tool %s", tool.description.name.c_str());
    const PetscScalar *a, *s;
    PetscCall(VecGetArrayRead(anchor->second, &a));
    PetscCall(VecGetArrayRead(state->second, &s));
    tool.known.clear();
    for (PetscInt n = 0; n < (PetscInt)surface_.size(); ++n) {
      tool.history[n].active = s[3 * surface_[n]] == 2;
      tool.history[n].known = s[3 * surface_[n]] != 0;
      tool.history[n].anchor = Eigen::Map<const Eigen::Vector3d>(a + 3 * surface_[n]);
      if (tool.history[n].known) tool.known.push_back(n);
    }
    PetscCall(VecRestoreArrayRead(state->second, &s));
    PetscCall(VecRestoreArrayRead(anchor->second, &a));
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode ToolContact::CloseInputs() {
  PetscFunctionBeginUser;
  for (Tool &tool : tools_)
    if (tool.input) PetscCall(tool.input->Close());
  PetscFunctionReturn(PETSC_SUCCESS);
}

void ToolContact::TakeInputs(ToolContact &from) {
  for (size_t t = 0; t < tools_.size() && t < from.tools_.size(); ++t)
    tools_[t].input = std::move(from.tools_[t].input);
}

} // namespace mss
