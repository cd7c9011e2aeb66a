// Set-up of a simulation from a scene, and its final record.
#include "simulation/simulation.hpp"

#include "common/options.hpp"
#include "io/mask_file.hpp"
#include "io/output_directory.hpp"
#include "io/state_file.hpp"
#include "simulation/force_batches.hpp"

#include <dirent.h>

#include <algorithm>
#include <climits>
#include <limits>
#include <cstdarg>
#include <cstdlib>

namespace mss {

namespace {

// Each label's number, cell count and material, and a hash of every cell's label (FNV-1a, in
// halves exactly representable as doubles): what a restart must find unchanged.
std::vector<double> MaterialFingerprint(const Lattice &lattice, const std::vector<Material> &materials) {
  std::vector<double> fingerprint;
  for (size_t n = 0; n < materials.size(); ++n) {
    const Material &m = materials[n];
    fingerprint.insert(fingerprint.end(),
                       {(double)lattice.Labels()[n], (double)lattice.LabelCellCounts()[n], m.young_modulus,
                        m.poisson_ratio, m.density, m.stiffness_ratio, (double)m.volume_correction,
                        (double)m.face_diagonals, (double)m.calibration});
  }
  std::uint64_t hash = 1469598103934665603ull;
  const std::array<GlobalId, 3> &n = lattice.Cells();
  for (GlobalId k = 0; k < n[2]; ++k) // natural cell order
    for (GlobalId j = 0; j < n[1]; ++j)
      for (GlobalId i = 0; i < n[0]; ++i)
        hash = (hash ^ lattice.Label(i, j, k)) * 1099511628211ull;
  fingerprint.push_back((double)(hash >> 32));
  fingerprint.push_back((double)(hash & 0xffffffffull));
  return fingerprint;
}

} // namespace

Simulation::~Simulation() {
  if (holds_output_lock_) ReleaseOutputDirectory(comm_, scene_.output_dir, created_output_directory_);
  for (auto &entry : restart_vectors_)
    VecDestroy(&entry.second);
  VecDestroy(&positions_);
  VecDestroy(&forces_);
  VecDestroy(&velocities_);
}

PetscErrorCode Simulation::Print(const char *format, ...) const {
  PetscMPIInt rank;
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Comm_rank(comm_, &rank));
  if (rank == 0) {
    va_list arguments;
    va_start(arguments, format);
    std::vprintf(format, arguments);
    va_end(arguments);
    std::fflush(stdout);
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::Setup(MPI_Comm comm, const Scene &scene) {
  PetscFunctionBeginUser;
  start_seconds_ = MPI_Wtime();
  comm_ = comm;
  scene_ = scene;
  PetscCall(RegisterStages());
  PetscCall(ReadSimdOption(comm));
  PetscCall(PetscLogStagePush(stages_.setup));
  PetscCall(BuildLattice());
  PetscCall(ApplySavedTopology());
  PetscCall(PrepareOutput());
  distributed_->ReserveSpareSlots(scene_.ChangesTopology());
  PetscCall(distributed_->Setup(comm, lattice_, scene.partition_max_blocks, SavedPartition()));
  PetscCall(system_->Setup(*distributed_, scene_, materials_));
  PetscCall(SetupState());
  if (scene.output_interval > 0) PetscCall(SetupFrames());
  PetscCall(RecordSetup());
  PetscCall(PetscLogStagePop());
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::RegisterStages() {
  static RunStages registered;
  static bool is_registered = false;
  PetscFunctionBeginUser;
  if (!is_registered) {
    PetscCall(PetscLogStageRegister("MssSetup", &registered.setup));
    PetscCall(PetscLogStageRegister("MssSolve", &registered.solve));
    PetscCall(PetscLogStageRegister("MssOutput", &registered.output));
    is_registered = true;
  }
  stages_ = registered;
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::BuildLattice() {
  PetscFunctionBeginUser;
  if (scene_.shape == LatticeShape::labels)
    PetscCall(ReadLabelLattice(comm_, scene_.labels_file, scene_.spacing, lattice_, label_image_));
  else if (scene_.shape == LatticeShape::mask)
    PetscCall(ReadMaskLattice(comm_, scene_.mask_file, scene_.spacing, lattice_));
  else
    lattice_ = mss::Lattice::Shape(scene_.shape, scene_.cells, scene_.spacing);
  scene_.cells = lattice_.Cells(), scene_.spacing = lattice_.Spacing(); // a mask's or image's own
  // PETSc's indices (32-bit in Debian's build) count coordinates: 3 per particle of the box
  const std::array<GlobalId, 3> &n = lattice_.Cells();
  const double coordinates = 3.0 * (double)(n[0] + 1) * (double)(n[1] + 1) * (double)(n[2] + 1);
  PetscCheck(
      coordinates < (double)PETSC_MAX_INT, comm_, PETSC_ERR_USER_INPUT,
      "the lattice of %lld x %lld x %lld cells is too large for this PETSc's %d-bit indices (at most %.0f "
      "particles in the bounding box): use fewer cells or a PETSc built with 64-bit indices",
      (long long)n[0], (long long)n[1], (long long)n[2], (int)(8 * sizeof(PetscInt)),
      (double)PETSC_MAX_INT / 3);
  const std::string lattice_error = lattice_.Validate();
  PetscCheck(lattice_error.empty(), comm_, PETSC_ERR_USER_INPUT, "%s", lattice_error.c_str());
  PetscCall(ResolveLabelMaterials(comm_, scene_, lattice_, materials_));
  material_fingerprint_ = MaterialFingerprint(lattice_, materials_);
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::PrepareOutput() {
  PetscFunctionBeginUser;
  // A restart continues its run: it may replace the results in the checkpoint's own directory.
  bool overwrite = scene_.output_overwrite, own_directory = false;
  const std::string checkpoint_directory = restart_path_.substr(0, restart_path_.find_last_of('/') + 1);
  if (IsRestart()) {
    char here[PATH_MAX], there[PATH_MAX];
    if (realpath(scene_.output_dir.c_str(), here) && realpath((checkpoint_directory + ".").c_str(), there))
      own_directory = std::string(here) == std::string(there);
  }
  PetscCall(PrepareOutputDirectory(comm_, scene_.output_dir, overwrite || own_directory,
                                   &created_output_directory_));
  holds_output_lock_ = true;
  // Continuing in its own directory, the run's earlier checkpoints (up to the one it restarts
  // from) are its own, for the rotation.
  if (own_directory) {
    const std::string restarted = restart_path_.substr(restart_path_.find_last_of('/') + 1);
    if (DIR *listing = opendir(scene_.output_dir.c_str())) {
      while (dirent *entry = readdir(listing)) {
        const std::string name = entry->d_name;
        if (name.rfind("checkpoint-", 0) == 0 && name.size() == restarted.size() && name <= restarted &&
            name.compare(name.size() - 3, 3, ".h5") == 0)
          own_checkpoints_.push_back(name);
      }
      closedir(listing);
    }
    std::sort(own_checkpoints_.begin(), own_checkpoints_.end());
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

// Positions: the reference, stretched, constrained coordinates prescribed; or the checkpoint's.
PetscErrorCode Simulation::SetupState() {
  PetscFunctionBeginUser;
  PetscCall(distributed_->CreateParticleVector(&positions_));
  PetscCall(distributed_->CreateParticleVector(&forces_));
  PetscCall(VecCopy(system_->Model().ReferencePositions(), positions_));
  if (scene_.initial_stretch.squaredNorm() > 0) {
    PetscScalar *x;
    PetscCall(VecGetArray(positions_, &x));
    for (PetscInt q = 0; q < 3 * distributed_->OwnedCount(); ++q)
      x[q] *= 1.0 + scene_.initial_stretch[q % 3];
    PetscCall(VecRestoreArray(positions_, &x));
  }
  PetscCall(system_->Conditions().SetPositions(positions_, 0.0, 0.0, scene_.problem == ProblemKind::statics));
  if (!IsRestart()) {
    PetscCall(system_->Tools().CheckStart(positions_));
    PetscCall(system_->Tools().Commit(positions_, 0.0)); // the friction histories' starting positions
    PetscFunctionReturn(PETSC_SUCCESS);
  }
  PetscCheck(
      restart_header_.material_scalars.empty() || restart_header_.material_scalars == material_fingerprint_,
      comm_, PETSC_ERR_USER_INPUT,
      "the checkpoint '%s' was written with other cell labels or materials than the scene now gives (the "
      "label file or material_label_L_* changed): restore them, or start a new run",
      restart_path_.c_str());
  PetscCall(ReadCheckpointVectors(*distributed_, restart_path_, restart_header_, restart_vectors_));
  PetscCheck(Restart().Vector("position") && Restart().Vector("velocity"), comm_, PETSC_ERR_USER_INPUT,
             "the checkpoint '%s' has no position or velocity dataset", restart_path_.c_str());
  PetscCall(VecCopy(Restart().Vector("position"), positions_));
  if (!system_->Tools().Empty())
    PetscCall(system_->Tools().RestoreState(restart_vectors_, restart_header_.tool_scalars));
  summary_.time = restart_header_.time;
  summary_.steps = restart_header_.step;
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::SetupFrames() {
  PetscFunctionBeginUser;
  frames_ = std::make_unique<FrameWriter>();
  const std::vector<double> &meshes = restart_header_.frame_meshes;
  PetscCall(frames_->Setup(*distributed_, system_->Model().ReferencePositions(), scene_.output_dir,
                           IsRestart() && !meshes.empty() ? (int)meshes.front() : 0));
  PetscCall(history_.Setup(comm_, scene_.output_dir, HistoryColumns()));
  if (IsRestart()) {
    // continue the series: the frames written before the checkpoint stay, later ones are redone
    frames_->ContinueSeries(restart_header_.frame_times, meshes);
    PetscCall(history_.ContinueAfter(restart_header_.frame_times.size()));
    next_frame_time_ = restart_header_.frame_times.size() * scene_.output_interval;
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

// The set-up's part of the summary, and its lines on stdout.
PetscErrorCode Simulation::RecordSetup() {
  PetscMPIInt size;
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Comm_size(comm_, &size));
  const PartitionQuality &quality = distributed_->Quality();
  const ForceModel &model = system_->Model();
  summary_.problem = scene_.problem == ProblemKind::statics ? "static" : "dynamic";
  summary_.calibration = CalibrationName(scene_.material.calibration);
  summary_.ranks = size;
  summary_.cells = distributed_->GlobalCellCount();
  summary_.particles = distributed_->GlobalParticleCount();
  summary_.active_terms = model.ActiveTerms();
  if (system_->HasDamping()) summary_.active_terms.push_back("damping");
  if (scene_.HasConstraints()) summary_.active_terms.push_back("boundary_conditions");
  if (!scene_.tools.empty()) summary_.active_terms.push_back("tool_contact");
  for (const ToolDescription &tool : scene_.tools)
    if (tool.friction > 0) {
      summary_.active_terms.push_back("tool_friction");
      break;
    }
  summary_.cells_per_rank_max = quality.cells_max;
  summary_.cells_per_rank_mean = quality.cells_mean;
  summary_.ghosts_per_rank_max = quality.ghosts_max;
  summary_.ghosts_per_rank_mean = quality.ghosts_mean;
  summary_.partition_block = quality.block_edge;
  VolumeStatistics volume;
  PetscCall(model.ComputeVolumeStatistics(model.ReferencePositions(), volume));
  summary_.volume_initial = volume.total;
  summary_.labels.clear();
  for (size_t n = 0; n < materials_.size(); ++n) {
    LabelSummary label;
    label.label = lattice_.Labels()[n];
    label.cells = lattice_.LabelCellCounts()[n];
    label.young_modulus = materials_[n].young_modulus;
    label.poisson_ratio = materials_[n].poisson_ratio;
    label.density = materials_[n].density;
    label.volume_initial = label.volume_final = volume.material_total[n];
    summary_.labels.push_back(label);
  }
  if (!scene_.labels_file.empty()) {
    summary_.label_image = {scene_.labels_file, label_image_, lattice_.Cells(), lattice_.Spacing()};
    const LabelImage &image = label_image_;
    std::string counts;
    for (const LabelSummary &label : summary_.labels)
      counts +=
          (counts.empty() ? "" : ", ") + std::to_string(label.label) + ": " + std::to_string(label.cells);
    PetscCall(Print("mss: label map %s (%s, %lld x %lld x %lld voxels%s): cells per label %s\n",
                    scene_.labels_file.c_str(), image.format.c_str(), (long long)image.voxels[0],
                    (long long)image.voxels[1], (long long)image.voxels[2],
                    image.resampled ? ", resampled" : "", counts.c_str()));
  }
  PetscCall(Print(
      "mss: %lld cells, %lld particles on %d ranks (cells/rank max %lld mean %.1f, ghosts/rank max %lld "
      "mean %.1f, METIS blocks of %d^3 cells, partition %.3f s, set-up %.3f s)\n",
      (long long)summary_.cells, (long long)summary_.particles, size, (long long)quality.cells_max,
      quality.cells_mean, (long long)quality.ghosts_max, quality.ghosts_mean, quality.block_edge,
      quality.partition_seconds, quality.setup_seconds));
  std::string terms;
  for (const std::string &term : summary_.active_terms)
    terms += (terms.empty() ? "" : ", ") + term;
  summary_.simd = SimdPathName(ActiveSimdPath());
  PetscCall(
      Print("mss: active terms: %s (hot loop: %s instructions)\n", terms.c_str(), summary_.simd.c_str()));
  PetscFunctionReturn(PETSC_SUCCESS);
}

namespace {
// Median, 99th percentile and largest of values (zeros when empty).
std::array<double, 3> Percentiles(std::vector<double> values) {
  if (values.empty()) return {0, 0, 0};
  std::sort(values.begin(), values.end());
  const auto at = [&](double q) {
    return values[std::min(values.size() - 1, (size_t)std::floor(q * (values.size() - 1) + 0.5))];
  };
  return {at(0.5), at(0.99), values.back()};
}
} // namespace

void Simulation::RecordTools() {
  const ToolContact &tools = system_->Tools();
  summary_.tools.clear();
  for (size_t t = 0; t < tools.ToolCount(); ++t) {
    const ToolDescription &description = tools.Description(t);
    ToolSummary tool;
    tool.name = description.name;
    tool.shape = tool_shape_values[(int)description.shape.kind];
    tool.motion = ToolMotionName(description.motion.kind);
    tool.force = tools.Reports()[t].force;
    tool.position = tools.Reports()[t].position;
    tool.contacts = tools.Reports()[t].contacts;
    tool.stiffness = tools.Stiffness(t);
    tool.friction = description.friction;
    if (const LiveInput *input = tools.Input(t)) {
      std::vector<double> compute = input->SampleSeconds();
      for (size_t n = 0; n < compute.size(); ++n)
        compute[n] -= input->WaitSeconds()[n];
      tool.samples = (long long)compute.size();
      tool.sample_seconds = Percentiles(input->SampleSeconds());
      tool.compute_seconds = Percentiles(compute);
    }
    summary_.tools.push_back(tool);
  }
}

bool Simulation::FrameDue(double time) const {
  return frames_ && time >= next_frame_time_ - 1e-9 * scene_.output_interval;
}

std::vector<std::string> Simulation::HistoryColumns() const {
  std::vector<std::string> columns = {
      "time",           "volume",         "minimum_volume_ratio", "maximum_spring_strain",
      "energy_elastic", "energy_kinetic", "energy_gravity"};
  for (int face = 0; face < face_count; ++face)
    for (const char *quantity : {"reaction", "displacement"})
      for (const char *axis : {"x", "y", "z"})
        columns.push_back(std::string(FaceName(face)) + "_" + quantity + "_" + axis);
  for (const ToolDescription &tool : scene_.tools) {
    for (const char *quantity : {"force_", ""})
      for (const char *axis : {"x", "y", "z"})
        columns.push_back("tool_" + tool.name + "_" + quantity + axis);
    columns.push_back("tool_" + tool.name + "_contacts");
  }
  if (!scene_.labels_file.empty())
    for (const CellLabel label : lattice_.Labels())
      columns.push_back("volume_label_" + std::to_string(label));
  if (scene_.ChangesTopology()) columns.insert(columns.end(), {"cells", "particles", "separated_faces"});
  return columns;
}

PetscErrorCode Simulation::WriteFrame(double time, Vec positions, Vec velocity) {
  PetscFunctionBeginUser;
  if (!frames_) PetscFunctionReturn(PETSC_SUCCESS);
  PetscCall(distributed_->UpdateNaturalOrder()); // after separations in place
  PetscCall(PetscLogStagePush(stages_.output));
  std::vector<CellField> fields = {{"volume_ratio", {}}, {"spring_strain", {}}};
  PetscCall(system_->Model().ComputeCellFields(positions, fields[0].values, fields[1].values));
  if (lattice_.Labels().size() > 1 || !scene_.labels_file.empty()) { // each cell's label
    fields.push_back({"label", std::vector<double>(distributed_->LocalCellCount())});
    for (PetscInt c = 0; c < distributed_->LocalCellCount(); ++c)
      fields.back().values[c] = lattice_.Label(distributed_->CellIds()[c]);
  }
  if (system_->Tools().Empty())
    PetscCall(frames_->Write(time, positions, fields));
  else { // the contact traction and pressure per particle, and the tools as their own grids
    std::vector<ParticleField> particle_fields = {{"contact_traction", nullptr, false},
                                                  {"contact_pressure", nullptr, true}};
    for (ParticleField &field : particle_fields)
      PetscCall(distributed_->CreateParticleVector(&field.values));
    PetscCall(
        system_->Tools().ContactTraction(positions, particle_fields[0].values, particle_fields[1].values));
    const auto &cells = lattice_.Cells();
    const double size = 2 * lattice_.Spacing() * std::max({cells[0], cells[1], cells[2]});
    PetscCall(frames_->Write(time, positions, fields, particle_fields, system_->Tools().Surfaces(size)));
    for (ParticleField &field : particle_fields)
      PetscCall(VecDestroy(&field.values));
  }
  Vec work_positions, work_forces;
  PetscCall(VecDuplicate(positions_, &work_positions));
  PetscCall(VecDuplicate(forces_, &work_forces));
  PetscCall(VecCopy(positions, work_positions));
  SystemMeasure measure;
  PetscCall(system_->Measure(work_positions, velocity, work_forces, measure));
  PetscCall(VecDestroy(&work_positions));
  PetscCall(VecDestroy(&work_forces));
  std::vector<double> row = {time,
                             measure.volume.total,
                             measure.volume.minimum_ratio,
                             measure.volume.maximum_spring_strain,
                             measure.energy.Elastic(),
                             measure.kinetic,
                             measure.energy.gravity};
  for (const FaceMeasure &face : measure.faces)
    for (const Eigen::Vector3d &v : {face.reaction, face.mean_displacement})
      row.insert(row.end(), {v.x(), v.y(), v.z()});
  for (const ToolReport &tool : system_->Tools().Reports()) {
    for (const Eigen::Vector3d &v : {tool.force, tool.position})
      row.insert(row.end(), {v.x(), v.y(), v.z()});
    row.push_back((double)tool.contacts);
  }
  if (!scene_.labels_file.empty())
    row.insert(row.end(), measure.volume.material_total.begin(), measure.volume.material_total.end());
  if (scene_.ChangesTopology())
    row.insert(row.end(),
               {(double)distributed_->GlobalCellCount(), (double)distributed_->GlobalParticleCount(),
                (double)lattice_.SeparatedFaces().size()});
  PetscCall(history_.Append(row));
  PetscCall(PetscLogStagePop());
  // the first multiple of the interval after this frame (a closed form: repeated additions of a
  // tiny interval to a large time would not advance)
  next_frame_time_ = NextMultiple(time, scene_.output_interval);
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::CheckpointState(double time, PetscInt step, double dt, double previous_time,
                                           const std::vector<double> &integrator_scalars,
                                           CheckpointHeader &header,
                                           std::vector<std::pair<std::string, Vec>> &vectors) {
  PetscFunctionBeginUser;
  PetscCall(distributed_->UpdateNaturalOrder()); // after separations in place
  header = CheckpointHeader{};
  header.time = time;
  header.step = step;
  header.dt = dt;
  header.previous_time = previous_time;
  header.integrator_scalars = integrator_scalars;
  std::vector<std::pair<std::string, Vec>> tool_vectors;
  PetscCall(system_->Tools().SaveState(tool_vectors, header.tool_scalars));
  vectors.insert(vectors.end(), tool_vectors.begin(), tool_vectors.end());
  header.material_scalars = material_fingerprint_;
  header.removed_cells.assign(lattice_.RemovedCells().begin(), lattice_.RemovedCells().end());
  header.separated_faces.assign(lattice_.SeparatedFaces().begin(), lattice_.SeparatedFaces().end());
  if (topology_.Active()) header.topology_scalars = topology_.Scalars();
  if (lattice_.HasTopologyChanges()) { // the partition kept since the last rebalance, for a restart
    PetscMPIInt size;
    PetscCallMPI(MPI_Comm_size(comm_, &size));
    const std::vector<int> &blocks = distributed_->Partition().BlockRanks();
    header.partition.assign(1, (double)size);
    header.partition.insert(header.partition.end(), blocks.begin(), blocks.end());
  }
  header.integrator = summary_.integrator;
  char *options;
  PetscCall(PetscOptionsGetAll(nullptr, &options));
  header.options = QuoteOptionValues(options);
  PetscCall(PetscFree(options));
  if (frames_) {
    header.frame_times = frames_->Times();
    header.frame_meshes = frames_->Meshes();
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::WriteCheckpoint(double time, PetscInt step, double dt, double previous_time,
                                           const std::vector<std::pair<std::string, Vec>> &vectors,
                                           const std::vector<double> &integrator_scalars, std::string &path) {
  PetscFunctionBeginUser;
  PetscCall(PetscLogStagePush(stages_.output));
  PetscCall(distributed_->UpdateNaturalOrder()); // after separations in place
  if (frames_) PetscCall(frames_->FlushMesh());  // the checkpoint names the mesh of its topology
  CheckpointHeader header;
  std::vector<std::pair<std::string, Vec>> all_vectors = vectors;
  PetscCall(CheckpointState(time, step, dt, previous_time, integrator_scalars, header, all_vectors));
  const double start = MPI_Wtime();
  PetscCall(mss::WriteCheckpoint(*distributed_, scene_.output_dir, header, all_vectors,
                                 scene_.checkpoint_keep, own_checkpoints_, path));
  checkpoint_step_ = step;
  for (size_t n = vectors.size(); n < all_vectors.size(); ++n)
    PetscCall(VecDestroy(&all_vectors[n].second));
  const double seconds = MPI_Wtime() - start;
  const double megabytes =
      (double)distributed_->GlobalParticleCount() * (8.0 + 24.0 * all_vectors.size()) / 1e6;
  PetscCall(Print("mss: checkpoint %s: step %lld, t = %.6g, %.1f MB in %.3f s (%.0f MB/s)\n", path.c_str(),
                  (long long)step, time, megabytes, seconds, megabytes / seconds));
  PetscCall(PetscLogStagePop());
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::Run() {
  PetscFunctionBeginUser;
  summary_.setup_seconds = MPI_Wtime() - start_seconds_;
  PetscCall(PetscLogStagePush(stages_.solve));
  const double start = MPI_Wtime();
  if (scene_.problem == ProblemKind::statics)
    PetscCall(RunStatic(*this));
  else
    PetscCall(RunDynamic(*this));
  summary_.loop_seconds = MPI_Wtime() - start;
  PetscCall(PetscLogStagePop());
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::Finish() {
  PetscFunctionBeginUser;
  PetscCall(PetscLogStagePush(stages_.output));
  PetscBool finite = PETSC_TRUE;
  PetscReal norm;
  PetscCall(VecNorm(positions_, NORM_INFINITY, &norm));
  if (PetscIsInfOrNanReal(norm)) finite = PETSC_FALSE;
  if (finite) {
    system_->Model().SetGravityScale(1.0);
    SystemMeasure measure;
    PetscCall(system_->Measure(positions_, velocities_, forces_, measure));
    summary_.volume_final = measure.volume.total;
    summary_.minimum_volume_ratio = measure.volume.minimum_ratio;
    for (size_t n = 0; n < summary_.labels.size(); ++n) {
      LabelSummary &label = summary_.labels[n];
      label.cells = lattice_.LabelCellCounts()[n]; // after the resections, if any
      label.volume_final = measure.volume.material_total[n];
      // a label whose cells were all removed has no V/V0: null in summary.json
      label.minimum_volume_ratio = label.cells > 0 ? measure.volume.material_minimum_ratio[n]
                                                   : std::numeric_limits<double>::quiet_NaN();
    }
    summary_.energy_elastic = measure.energy.Elastic();
    summary_.energy_gravity = measure.energy.gravity;
    if (velocities_) summary_.energy_kinetic = measure.kinetic;
    for (int face = 0; face < face_count; ++face) {
      summary_.faces[face].condition = FaceKindName(scene_.faces[face].kind);
      summary_.faces[face].particles = measure.faces[face].particles;
      summary_.faces[face].mean_displacement = measure.faces[face].mean_displacement;
      summary_.faces[face].reaction = measure.faces[face].reaction;
    }
    // final.h5: positions and velocities in the natural particle order.
    PetscCall(distributed_->UpdateNaturalOrder()); // after separations in place
    Vec natural_positions, natural_velocities = nullptr;
    PetscCall(distributed_->CreateNaturalVector(&natural_positions));
    PetscCall(distributed_->ToNatural(positions_, natural_positions));
    if (velocities_) {
      PetscCall(distributed_->CreateNaturalVector(&natural_velocities));
      PetscCall(distributed_->ToNatural(velocities_, natural_velocities));
    }
    PetscCall(WriteStateFile(*distributed_, scene_.output_dir + "/final.h5", natural_positions,
                             natural_velocities, summary_.time, summary_.steps));
    PetscCall(VecDestroy(&natural_positions));
    PetscCall(VecDestroy(&natural_velocities));
  } else {
    // Never write non-finite fields: the summary records the failure, final.h5 is not written.
    if (summary_.status == "ok") summary_.status = "non-finite positions";
    for (int face = 0; face < face_count; ++face)
      summary_.faces[face].condition = FaceKindName(scene_.faces[face].kind);
  }
  RecordTools();
  if (scene_.ChangesTopology()) {
    const TopologyCounts &counts = topology_.Counts();
    summary_.topology = {true,
                         counts.events,
                         counts.removed_cells,
                         counts.cut_faces,
                         counts.torn_faces,
                         (long long)lattice_.SeparatedFaces().size(),
                         (long long)lattice_.RemovedCells().size(),
                         counts.rebuild_seconds,
                         counts.detect_seconds,
                         counts.rebalances,
                         counts.rebalance_seconds,
                         counts.in_place,
                         counts.in_place_seconds,
                         counts.checkpoint_setups,
                         counts.checkpoint_setup_seconds};
  }
  summary_.wall_seconds = MPI_Wtime() - start_seconds_;
  PetscCall(WriteSummary(comm_, scene_.output_dir, summary_));
  ReleaseOutputDirectory(comm_, scene_.output_dir);
  holds_output_lock_ = false;
  PetscCall(PetscLogStagePop());
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
