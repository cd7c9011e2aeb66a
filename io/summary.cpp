// JSON rendering of the run summary.
#include "io/summary.hpp"

#include "io/output_directory.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>

namespace mss {

namespace {
std::string Number(double value) {
  if (!std::isfinite(value)) return "null";
  char text[32];
  std::snprintf(text, sizeof(text), "%.17g", value);
  return text;
}
std::string Quote(const std::string &text) {
  std::string quoted = "\"";
  for (char c : text) {
    if (c == '"' || c == '\\')
      quoted += '\\', quoted += c;
    else if (c == '\n')
      quoted += "\\n";
    else if ((unsigned char)c < 0x20)
      quoted += ' ';
    else
      quoted += c;
  }
  return quoted + "\"";
}
std::string Vector(const Eigen::Vector3d &v) {
  return "[" + Number(v.x()) + ", " + Number(v.y()) + ", " + Number(v.z()) + "]";
}
std::string Statistics(const std::array<double, 3> &v) {
  return "{\"median\": " + Number(v[0]) + ", \"p99\": " + Number(v[1]) + ", \"max\": " + Number(v[2]) + "}";
}
void WriteTools(std::ostringstream &out, const RunSummary &s) {
  if (s.tools.empty()) return;
  out << "  \"tools\": {\n";
  for (size_t t = 0; t < s.tools.size(); ++t) {
    const ToolSummary &tool = s.tools[t];
    out << "    " << Quote(tool.name) << ": {\"shape\": " << Quote(tool.shape)
        << ", \"motion\": " << Quote(tool.motion) << ", \"force\": " << Vector(tool.force)
        << ", \"position\": " << Vector(tool.position) << ", \"contacts\": " << tool.contacts
        << ", \"stiffness\": " << Number(tool.stiffness) << ", \"friction\": " << Number(tool.friction);
    if (tool.samples > 0)
      out << ", \"samples\": " << tool.samples
          << ", \"sample_wall_seconds\": " << Statistics(tool.sample_seconds)
          << ", \"sample_compute_seconds\": " << Statistics(tool.compute_seconds);
    out << "}" << (t + 1 < s.tools.size() ? "," : "") << "\n";
  }
  out << "  },\n";
}
} // namespace

// "labels" (per label: cells, material, volumes) and "label_image" (with a label map).
static void WriteLabels(std::ostream &out, const RunSummary &s) {
  out << "  \"labels\": {";
  for (size_t n = 0; n < s.labels.size(); ++n) {
    const LabelSummary &l = s.labels[n];
    out << (n ? ",\n" : "\n") << "    \"" << l.label << "\": {\"cells\": " << l.cells
        << ", \"E\": " << Number(l.young_modulus) << ", \"nu\": " << Number(l.poisson_ratio)
        << ", \"density\": " << Number(l.density) << ", \"volume_initial\": " << Number(l.volume_initial)
        << ", \"volume_final\": " << Number(l.volume_final)
        << ", \"minimum_volume_ratio\": " << Number(l.minimum_volume_ratio) << "}";
  }
  out << "\n  },\n";
  const LabelImageSummary &summary = s.label_image;
  const LabelImage &image = summary.image;
  if (summary.file.empty()) return;
  auto triple = [&](const auto &v) {
    std::ostringstream text;
    text << "[" << Number(v[0]) << ", " << Number(v[1]) << ", " << Number(v[2]) << "]";
    return text.str();
  };
  out << "  \"label_image\": {\"file\": " << Quote(summary.file) << ", \"format\": " << Quote(image.format)
      << ", \"voxels\": " << triple(image.voxels) << ", \"voxel_size\": " << triple(image.voxel_size)
      << ", \"axes\": " << Quote(image.axes) << ", \"origin\": " << triple(image.origin)
      << ", \"resampled\": " << (image.resampled ? "true" : "false")
      << ", \"spacing\": " << Number(summary.spacing) << ", \"cells\": " << triple(summary.cells) << "},\n";
}

std::string SummaryJson(const RunSummary &s) {
  std::ostringstream out;
  out << "{\n";
  out << "  \"status\": " << Quote(s.status) << ",\n";
  out << "  \"problem\": " << Quote(s.problem) << ",\n";
  out << "  \"integrator\": " << Quote(s.integrator) << ",\n";
  if (!s.simd.empty()) out << "  \"simd\": " << Quote(s.simd) << ",\n";
  if (!s.integrator_choice.empty()) out << "  \"integrator_choice\": " << Quote(s.integrator_choice) << ",\n";
  if (!s.linear_solver.empty()) out << "  \"linear_solver\": " << Quote(s.linear_solver) << ",\n";
  if (!s.jacobian.empty()) out << "  \"jacobian\": " << Quote(s.jacobian) << ",\n";
  out << "  \"calibration\": " << Quote(s.calibration) << ",\n";
  out << "  \"time\": " << Number(s.time) << ",\n";
  out << "  \"steps\": " << s.steps << ",\n";
  out << "  \"dt\": " << Number(s.dt) << ",\n";
  out << "  \"stable_dt\": " << Number(s.stable_dt) << ",\n";
  out << "  \"wall_seconds\": " << Number(s.wall_seconds) << ",\n";
  out << "  \"loop_seconds\": " << Number(s.loop_seconds) << ",\n";
  out << "  \"setup_seconds\": " << Number(s.setup_seconds) << ",\n";
  out << "  \"ranks\": " << s.ranks << ",\n";
  out << "  \"cells\": " << s.cells << ",\n";
  out << "  \"particles\": " << s.particles << ",\n";
  out << "  \"volume_initial\": " << Number(s.volume_initial) << ",\n";
  out << "  \"volume_final\": " << Number(s.volume_final) << ",\n";
  out << "  \"minimum_volume_ratio\": " << Number(s.minimum_volume_ratio) << ",\n";
  out << "  \"energy\": {\"elastic\": " << Number(s.energy_elastic)
      << ", \"kinetic\": " << Number(s.energy_kinetic) << ", \"gravity\": " << Number(s.energy_gravity)
      << "},\n";
  out << "  \"solver\": {\"nonlinear_iterations\": " << s.nonlinear_iterations
      << ", \"linear_iterations\": " << s.linear_iterations << ", \"rejected_steps\": " << s.rejected_steps
      << "},\n";
  out << "  \"active_terms\": [";
  for (size_t t = 0; t < s.active_terms.size(); ++t)
    out << (t ? ", " : "") << Quote(s.active_terms[t]);
  out << "],\n";
  out << "  \"partition\": {\"cells_per_rank_max\": " << s.cells_per_rank_max
      << ", \"cells_per_rank_mean\": " << Number(s.cells_per_rank_mean)
      << ", \"ghosts_per_rank_max\": " << s.ghosts_per_rank_max
      << ", \"ghosts_per_rank_mean\": " << Number(s.ghosts_per_rank_mean)
      << ", \"block\": " << s.partition_block << "},\n";
  WriteTools(out, s);
  WriteLabels(out, s);
  if (s.topology.enabled) {
    const TopologySummary &t = s.topology;
    out << "  \"topology\": {\"events\": " << t.events << ", \"removed_cells\": " << t.removed_cells
        << ", \"cut_faces\": " << t.cut_faces << ", \"torn_faces\": " << t.torn_faces
        << ", \"separated_faces\": " << t.separated_faces
        << ", \"removed_cells_total\": " << t.removed_cells_total
        << ", \"rebuild_seconds\": " << Number(t.rebuild_seconds)
        << ", \"detect_seconds\": " << Number(t.detect_seconds) << ", \"rebalances\": " << t.rebalances
        << ", \"rebalance_seconds\": " << Number(t.rebalance_seconds) << ", \"in_place\": " << t.in_place
        << ", \"in_place_seconds\": " << Number(t.in_place_seconds)
        << ", \"checkpoint_setups\": " << t.checkpoint_setups
        << ", \"checkpoint_setup_seconds\": " << Number(t.checkpoint_setup_seconds) << "},\n";
  }
  if (s.realtime.enabled)
    out << "  \"realtime\": {\"lag_maximum\": " << Number(s.realtime.lag_maximum)
        << ", \"lag_final\": " << Number(s.realtime.lag_final) << ", \"steps\": " << s.realtime.steps
        << ", \"steps_late\": " << s.realtime.steps_late << "},\n";
  out << "  \"faces\": {\n";
  for (int face = 0; face < face_count; ++face) {
    const FaceSummary &f = s.faces[face];
    out << "    " << Quote(FaceName(face)) << ": {\"condition\": " << Quote(f.condition)
        << ", \"particles\": " << f.particles << ", \"mean_displacement\": " << Vector(f.mean_displacement)
        << ", \"reaction\": " << Vector(f.reaction) << "}" << (face + 1 < face_count ? "," : "") << "\n";
  }
  out << "  }\n}\n";
  return out.str();
}

PetscErrorCode WriteSummary(MPI_Comm comm, const std::string &directory, const RunSummary &summary) {
  PetscMPIInt rank;
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  int written = 1;
  if (rank == 0) written = WriteFileAtomically(directory, "summary.json", SummaryJson(summary));
  PetscCallMPI(MPI_Bcast(&written, 1, MPI_INT, 0, comm));
  PetscCheck(written, comm, PETSC_ERR_FILE_WRITE, "cannot write '%s/summary.json'", directory.c_str());
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
