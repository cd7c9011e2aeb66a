// The contact of the body with the scene's rigid tools: one more term of the mechanical system.
// Each rank treats the surface particles it owns (particles with an exposed cell face around them;
// a face on a box face with a boundary condition is a support, not exposed):
// penalty contact with Coulomb friction (model/contact_law.hpp) against each tool's signed
// distance (model/tool_geometry.hpp). Detection: the surface particles are grouped in tiles of
// 4^3 lattice points; one pass per evaluation bounds each tile's current positions (shared by all
// tools), then only the particles of tiles that overlap a tool's bounding box are tested. The
// friction history (each particle's stick point) changes only when a step is accepted (Commit),
// so Newton iterations and rejected steps see the state of the last accepted step.
#pragma once

#include "contact/live_input.hpp"
#include "io/frames.hpp"
#include "io/scene.hpp"
#include "partition/distributed_lattice.hpp"

#include "model/contact_law.hpp"

#include <petscmat.h>

#include <array>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace mss {

/// The contact force of one tool on one of the rank's surface particles.
struct ParticleContactForce {
  size_t tool = 0;
  PetscInt surface = 0; ///< index among the rank's surface particles
  Eigen::Vector3d force = Eigen::Vector3d::Zero();
};

/// What a tool feels, after an accepted step.
struct ToolReport {
  Eigen::Vector3d force = Eigen::Vector3d::Zero(); ///< exerted by the body on the tool (N)
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  GlobalId contacts = 0; ///< particles in contact
};

class ToolContact {
public:
  ToolContact() = default;
  ToolContact(const ToolContact &) = delete;
  ToolContact &operator=(const ToolContact &) = delete;

  /// The tools of the scene on the lattice's owned surface particles. mass: lumped masses.
  /// default_stiffness: the penalty stiffness of a tool without tool_NAME_stiffness.
  /// candidate_cells: local cells whose corners include every surface particle (a particle whose
  /// cells all have their 26 neighbours and no split corner is not on the surface).
  /// lightest_new_particle: the lightest particle a change applied in place may make (infinity
  /// where none is applied in place): the contact's stable step allows for it.
  PetscErrorCode Setup(const DistributedLattice &lattice, const Scene &scene, Vec mass,
                       double default_stiffness, const std::vector<PetscInt> &candidate_cells,
                       double lightest_new_particle = std::numeric_limits<double>::infinity());
  /// After a change applied in place: the surface particles found anew among the corners of
  /// `candidate_cells` (as at Setup), the friction histories kept per particle, each new particle
  /// (copies: new owned slot, parent's local slot) taking its parent's. Collective.
  PetscErrorCode ChangeSurface(Vec mass, const std::vector<PetscInt> &candidate_cells,
                               const std::vector<std::array<PetscInt, 2>> &copies);
  bool Empty() const { return tools_.empty(); }
  size_t ToolCount() const { return tools_.size(); }
  const ToolDescription &Description(size_t tool) const { return tools_[tool].description; }
  double Stiffness(size_t tool) const { return tools_[tool].law.normal_stiffness; }

  /// Places the tools at `time` (dynamic) or at load fraction `load` (static).
  void MoveTo(double time);
  void MoveToLoad(double load);
  /// Refuses a tool that starts inside the body (positions ghosted or global). Collective.
  PetscErrorCode CheckStart(Vec positions) const;

  /// forces += contact forces (owned entries of both global vectors).
  PetscErrorCode AddForces(Vec positions, Vec forces) const;
  /// matrix (assembled) += the contact stiffness blocks on the owned particles; reassembles.
  /// symmetric: without the unsymmetric part of the sliding friction's derivative (CG).
  PetscErrorCode AddStiffness(Vec positions, Mat matrix, bool symmetric) const;
  /// The contact forces at positions (ghosted or global), tool by tool.
  PetscErrorCode CollectForces(Vec positions, std::vector<ParticleContactForce> &forces) const;
  /// The implicit contact of a step (implicit_volume): forces holds the contact forces that the
  /// positions (owned entries) include as dt^2 W f; they are taken out, and each particle then
  /// inside a tool is placed where y = u + dt^2 W f(y) (model/implicit_contact.hpp), tool after
  /// tool; forces becomes the new contact forces. inverse_mass: W per coordinate (ghosted or
  /// global), zero on constrained coordinates. Local: no communication.
  PetscErrorCode SolveImplicit(Vec positions, Vec inverse_mass, double step_squared,
                               std::vector<ParticleContactForce> &forces) const;
  /// The largest contact stiffness over the mass of a surface particle (1/s^2), for the stable step.
  double LargestFrequencySquared() const { return largest_frequency_squared_; }

  /// After an accepted step at `time` (dynamic) with these positions: friction histories, the
  /// reports, and the live input's exchange when a sample is due. Collective.
  PetscErrorCode Commit(Vec positions, double time);
  const std::vector<ToolReport> &Reports() const { return reports_; }
  /// Per particle, all tools: the contact force over the particle's surface area (Pa), and in
  /// the first component of pressure its normal part.
  PetscErrorCode ContactTraction(Vec positions, Vec traction, Vec pressure) const;
  /// The tools' surfaces where they are now, for the frames; a plane drawn `plane_size` wide.
  std::vector<FrameSurface> Surfaces(double plane_size) const;

  /// Checkpoint: the friction histories as particle vectors (names tool_NAME_anchor,
  /// tool_NAME_state) and the live inputs' state as scalars. Caller destroys the vectors.
  PetscErrorCode SaveState(std::vector<std::pair<std::string, Vec>> &vectors,
                           std::vector<double> &scalars) const;
  PetscErrorCode RestoreState(const std::map<std::string, Vec> &vectors, const std::vector<double> &scalars);
  /// Live inputs: wall-time statistics of the samples, and closing the sockets.
  const LiveInput *Input(size_t tool) const { return tools_[tool].input.get(); }
  PetscErrorCode CloseInputs();
  /// After a topology change: the live inputs' open connections of `from`, the same scene's tools.
  void TakeInputs(ToolContact &from);
  /// Where tool `tool` is now (its centre; a point of a plane).
  const Eigen::Vector3d &Center(size_t tool) const { return tools_[tool].center; }
  /// Opens the live inputs' sockets and waits for their clients (dynamic runs, before the first
  /// step; after a restart the restored motion is kept). Collective.
  PetscErrorCode OpenInputs(bool restart);

private:
  struct Tool {
    ToolDescription description;
    ContactLaw law;
    Eigen::Vector3d center = Eigen::Vector3d::Zero();
    std::vector<ContactHistory> history; ///< per surface particle (friction only)
    std::vector<PetscInt> known;         ///< surface particles with a known history (friction only)
    std::unique_ptr<LiveInput> input;    ///< motion input only
    // live input: the straight move from sample_center at sample_time towards the newest target
    Eigen::Vector3d sample_center = Eigen::Vector3d::Zero(), sample_velocity = Eigen::Vector3d::Zero();
    double sample_time = 0, next_sample = 0;
  };
  /// After an accepted step (friction): the histories of the particles in contact, and of those
  /// within a lattice spacing of the tool's box their present position; the others forgotten (a
  /// contact starting from farther in one step sticks from where it starts). Cost: the particles
  /// near the tool, not the surface.
  void RecordHistories(Tool &tool, const PetscScalar *x,
                       const std::vector<std::pair<PetscInt, ContactHistory>> &contacts) const;
  /// Live input: a new sample at `time` towards `target`.
  void StartSample(Tool &tool, double time, const Eigen::Vector3d &target);
  /// Calls visit(tool, surface index, response) for every owned surface particle in contact.
  template <typename Visit> void ForEachContact(const PetscScalar *x, Visit &&visit) const;
  void ComputeTileBounds(const PetscScalar *x) const;
  /// surface_, surface_area_ and the tiles from the owned corners of `candidate_cells`; the
  /// lightest surface particle's mass (all ranks). Collective.
  PetscErrorCode BuildSurface(Vec mass, const std::vector<PetscInt> &candidate_cells, double &lightest);

  const DistributedLattice *lattice_ = nullptr;
  std::vector<Tool> tools_;
  std::vector<PetscInt> surface_;    ///< owned particle index of each surface particle, by tile
  std::vector<double> surface_area_; ///< exposed area around each surface particle
  std::vector<PetscInt> tile_start_; ///< surface particles of tile t: [tile_start_[t], tile_start_[t+1])
  mutable std::vector<BoundingBox> tile_bounds_;
  std::vector<ToolReport> reports_;
  double largest_frequency_squared_ = 0;
  double lightest_ = 0;                         ///< the mass the contact's stable step was found for
  std::array<FaceCondition, face_count> faces_; ///< the box faces' conditions (supports are not exposed)
};

} // namespace mss
