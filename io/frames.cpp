// XDMF + HDF5 frame output.
#include "io/frames.hpp"

#include "io/hdf5_call.hpp"
#include "io/output_directory.hpp"
#include "io/state_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <sstream>

namespace mss {

FrameWriter::~FrameWriter() {
  VecDestroy(&natural_positions_);
  VecDestroy(&natural_reference_);
  VecDestroy(&cell_values_);
  VecDestroy(&natural_cell_values_);
}

// Collectively writes `file` via a temporary name; `write` fills the open HDF5 file.
template <typename Writer>
static PetscErrorCode WriteHdf5Atomically(MPI_Comm comm, const std::string &file, Writer write) {
  PetscFunctionBeginUser;
  hid_t handle;
  const std::string temporary = file + ".tmp";
  PetscCall(CreateParallelFile(comm, temporary, &handle));
  PetscCall(write(handle));
  Hdf5CollectiveCall(handle, H5Fflush(handle, H5F_SCOPE_GLOBAL));
  Hdf5Call(H5Fclose(handle));
  PetscMPIInt rank;
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  int renamed = 1;
  if (rank == 0) renamed = std::rename(temporary.c_str(), file.c_str()) == 0;
  PetscCallMPI(MPI_Bcast(&renamed, 1, MPI_INT, 0, comm));
  PetscCheck(renamed, comm, PETSC_ERR_FILE_WRITE, "cannot rename '%s'", temporary.c_str());
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode FrameWriter::Setup(const DistributedLattice &lattice, Vec reference,
                                  const std::string &directory, int mesh) {
  PetscFunctionBeginUser;
  directory_ = directory;
  mesh_ = mesh;
  mesh_pending_ = false;
  reference_ = reference;
  PetscMPIInt rank;
  PetscCallMPI(MPI_Comm_rank(lattice.Comm(), &rank));
  if (rank == 0) mkdir((directory + "/frames").c_str(), 0755);
  PetscCallMPI(MPI_Barrier(lattice.Comm()));
  PetscCall(WriteMesh(lattice, reference));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode FrameWriter::ChangeMesh(const DistributedLattice &lattice, Vec reference) {
  PetscFunctionBeginUser;
  lattice_ = &lattice;
  reference_ = reference;
  mesh_pending_ = true;
  for (Vec *vector : {&natural_positions_, &natural_reference_, &cell_values_, &natural_cell_values_})
    PetscCall(VecDestroy(vector)); // laid out for the lattice before the change
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode FrameWriter::FlushMesh() {
  PetscFunctionBeginUser;
  if (!mesh_pending_) PetscFunctionReturn(PETSC_SUCCESS);
  ++mesh_;
  mesh_pending_ = false;
  PetscCall(WriteMesh(*lattice_, reference_));
  PetscFunctionReturn(PETSC_SUCCESS);
}

std::string FrameWriter::MeshName(int mesh) {
  return mesh == 0 ? "frames/mesh.h5" : "frames/mesh-" + std::to_string(mesh) + ".h5";
}

std::vector<double> FrameWriter::Meshes() const {
  std::vector<double> meshes = {(double)mesh_};
  for (const FrameMesh &frame : frame_meshes_)
    meshes.insert(meshes.end(), {(double)frame.mesh, (double)frame.particles, (double)frame.cells,
                                 (double)frame.separated_faces});
  return meshes;
}

void FrameWriter::ContinueSeries(const std::vector<double> &times, const std::vector<double> &meshes) {
  times_ = times;
  index_end_ = -1;
  frame_meshes_.clear();
  for (size_t n = 1; n + 3 < meshes.size(); n += 4)
    frame_meshes_.push_back(
        {(int)meshes[n], (GlobalId)meshes[n + 1], (GlobalId)meshes[n + 2], (GlobalId)meshes[n + 3]});
  // a checkpoint without them: every frame in the current mesh
  while (frame_meshes_.size() < times_.size())
    frame_meshes_.push_back(
        {mesh_, lattice_->GlobalParticleCount(), lattice_->GlobalCellCount(), separated_faces_});
}

// The separated faces as quadrilaterals, one per side, in natural particle indices, sorted by
// face: rank 0 gathers them (they are few).
static PetscErrorCode SeparatedFaceQuads(const DistributedLattice &lattice,
                                         const std::vector<GlobalId> &particle_index,
                                         std::vector<std::int64_t> &quads) {
  PetscFunctionBeginUser;
  const Lattice &grid = lattice.GetLattice();
  std::vector<double> local; // face id, side, 4 corners
  for (PetscInt c = 0; c < lattice.LocalCellCount(); ++c) {
    const std::array<GlobalId, 3> index = grid.CellIndex(lattice.CellIds()[c]);
    for (int axis = 0; axis < 3; ++axis)
      for (int high = 0; high <= 1; ++high) {
        std::array<GlobalId, 3> low_cell = index;
        low_cell[axis] -= 1 - high;
        if (low_cell[axis] < 0) continue;
        const GlobalId face = Lattice::FaceId(grid.CellId(low_cell[0], low_cell[1], low_cell[2]), axis);
        if (!grid.FaceSeparated(face)) continue;
        local.insert(local.end(), {(double)face, (double)high});
        const int u = (axis + 1) % 3, v = (axis + 2) % 3;
        for (const int corner : {0, 1, 3, 2}) // around the face
          local.push_back(
              (double)particle_index[lattice.Corners()[8 * c + (high << axis) + ((corner & 1) << u) +
                                                       ((corner >> 1) << v)]]);
      }
  }
  PetscMPIInt size;
  PetscCallMPI(MPI_Comm_size(lattice.Comm(), &size));
  int count = (int)local.size();
  std::vector<int> counts(size), offsets(size + 1, 0);
  PetscCallMPI(MPI_Gather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, lattice.Comm()));
  for (int r = 0; r < size; ++r)
    offsets[r + 1] = offsets[r] + counts[r];
  std::vector<double> all(offsets[size]);
  PetscCallMPI(MPI_Gatherv(local.data(), count, MPI_DOUBLE, all.data(), counts.data(), offsets.data(),
                           MPI_DOUBLE, 0, lattice.Comm()));
  std::vector<std::array<std::int64_t, 6>> rows(all.size() / 6);
  for (size_t n = 0; n < rows.size(); ++n)
    for (int m = 0; m < 6; ++m)
      rows[n][m] = (std::int64_t)all[6 * n + m];
  std::sort(rows.begin(), rows.end());
  quads.clear();
  for (const auto &row : rows)
    quads.insert(quads.end(), row.begin() + 2, row.end());
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode FrameWriter::WriteMesh(const DistributedLattice &lattice, Vec reference) {
  PetscFunctionBeginUser;
  lattice_ = &lattice;
  for (Vec *vector : {&natural_positions_, &natural_reference_, &cell_values_, &natural_cell_values_})
    PetscCall(VecDestroy(vector));
  const std::string directory = directory_;
  PetscCall(lattice.PrepareCellOutput());
  PetscCall(lattice.CreateNaturalVector(&natural_positions_));
  PetscCall(lattice.CreateNaturalVector(&natural_reference_));
  PetscCall(lattice.ToNatural(reference, natural_reference_));
  PetscCall(lattice.CreateCellVector(1, &cell_values_));
  PetscCall(lattice.CreateNaturalCellVector(1, &natural_cell_values_));

  // Connectivity in VTK/XDMF hexahedron order, as natural particle indices.
  std::vector<GlobalId> particle_index;
  PetscCall(lattice.NaturalParticleIndices(particle_index));
  static const int vtk_order[8] = {0, 1, 3, 2, 4, 5, 7, 6};
  Vec topology, natural_topology;
  PetscCall(lattice.CreateCellVector(8, &topology));
  PetscCall(lattice.CreateNaturalCellVector(8, &natural_topology));
  PetscScalar *values;
  PetscCall(VecGetArray(topology, &values));
  const auto &corners = lattice.Corners();
  for (PetscInt c = 0; c < lattice.LocalCellCount(); ++c)
    for (int a = 0; a < 8; ++a)
      values[8 * c + a] = (PetscScalar)particle_index[corners[8 * c + vtk_order[a]]];
  PetscCall(VecRestoreArray(topology, &values));
  PetscCall(lattice.CellsToNatural(topology, natural_topology));
  const GlobalId cells = lattice.GlobalCellCount(), local_cells = (GlobalId)lattice.NaturalCellIds().size();
  std::vector<std::int64_t> connectivity(8 * local_cells);
  const PetscScalar *read;
  PetscCall(VecGetArrayRead(natural_topology, &read));
  for (size_t n = 0; n < connectivity.size(); ++n)
    connectivity[n] = (std::int64_t)read[n];
  PetscCall(VecRestoreArrayRead(natural_topology, &read));
  PetscCall(VecDestroy(&topology));
  PetscCall(VecDestroy(&natural_topology));

  std::vector<std::int64_t> quads;
  PetscCall(SeparatedFaceQuads(lattice, particle_index, quads));
  PetscMPIInt rank;
  PetscCallMPI(MPI_Comm_rank(lattice.Comm(), &rank));
  PetscCallMPI(
      MPI_Bcast(&(separated_faces_ = (GlobalId)quads.size() / 4), 1, MPI_INT64_T, 0, lattice.Comm()));
  PetscCall(WriteHdf5Atomically(
      lattice.Comm(), directory + "/" + MeshName(mesh_), [&](hid_t file) -> PetscErrorCode {
        PetscFunctionBeginUser;
        if (separated_faces_ > 0) {
          PetscCall(WriteInt64Dataset(file, "separated_faces", separated_faces_, 4, 0,
                                      rank == 0 ? separated_faces_ : 0, quads.data()));
          const std::vector<GlobalId> &faces = lattice.GetLattice().SeparatedFaces(); // 3 cell + axis
          PetscCall(WriteInt64Dataset(file, "separated_face_id", (GlobalId)faces.size(), 1, 0,
                                      rank == 0 ? (GlobalId)faces.size() : 0, faces.data()));
        }
        PetscCall(WriteInt64Dataset(file, "topology", cells, 8, lattice.NaturalCellOffset(), local_cells,
                                    connectivity.data()));
        PetscCall(WriteInt64Dataset(file, "cell_id", cells, 1, lattice.NaturalCellOffset(), local_cells,
                                    lattice.NaturalCellIds().data()));
        const GlobalId particles = lattice.GlobalParticleCount(),
                       local = (GlobalId)lattice.NaturalIds().size();
        PetscCall(WriteInt64Dataset(file, "particle_id", particles, 1, lattice.NaturalOffset(), local,
                                    lattice.NaturalIds().data()));
        const PetscScalar *x;
        PetscCall(VecGetArrayRead(natural_reference_, &x));
        PetscCall(WriteDoubleDataset(file, "reference", particles, 3, lattice.NaturalOffset(), local, x));
        PetscCall(VecRestoreArrayRead(natural_reference_, &x));
        PetscFunctionReturn(PETSC_SUCCESS);
      }));
  PetscFunctionReturn(PETSC_SUCCESS);
}

static std::string DataItem(const std::string &dimensions, const char *type, const std::string &path) {
  return "<DataItem Dimensions=\"" + dimensions + "\" NumberType=\"" + type +
         "\" Precision=\"8\" Format=\"HDF\">" + path + "</DataItem>";
}

std::string FrameWriter::GridText(size_t frame) const {
  const FrameMesh &mesh = frame_meshes_[frame];
  const GlobalId particles = mesh.particles, cells = mesh.cells;
  const std::string node_vectors = std::to_string(particles) + " 3", cell_count = std::to_string(cells);
  char file[64];
  std::snprintf(file, sizeof(file), "frames/frame-%06d.h5", (int)frame);
  const std::string path(file);
  std::ostringstream xdmf, surfaces;
  xdmf.precision(17);
  xdmf << "   <Grid Name=\"frame-" << frame << "\" GridType=\"Uniform\">\n"
       << "    <Time Value=\"" << times_[frame] << "\"/>\n"
       << "    <Topology TopologyType=\"Hexahedron\" NumberOfElements=\"" << cells << "\">"
       << DataItem(cell_count + " 8", "Int", MeshName(mesh.mesh) + ":/topology") << "</Topology>\n"
       << "    <Geometry GeometryType=\"XYZ\">" << DataItem(node_vectors, "Float", path + ":/position")
       << "</Geometry>\n"
       << "    <Attribute Name=\"displacement\" AttributeType=\"Vector\" Center=\"Node\">"
       << DataItem(node_vectors, "Float", path + ":/displacement") << "</Attribute>\n";
  for (const std::string &field : field_names_)
    xdmf << "    <Attribute Name=\"" << field << "\" AttributeType=\"Scalar\" Center=\"Cell\">"
         << DataItem(cell_count, "Float", path + ":/" + field) << "</Attribute>\n";
  for (const auto &[field, scalar] : particle_fields_)
    xdmf << "    <Attribute Name=\"" << field << "\" AttributeType=\"" << (scalar ? "Scalar" : "Vector")
         << "\" Center=\"Node\">"
         << DataItem(std::to_string(particles) + (scalar ? "" : " 3"), "Float", path + ":/" + field)
         << "</Attribute>\n";
  xdmf << "   </Grid>\n";
  if (mesh.separated_faces > 0) // the separated faces, both sides, at this frame's positions
    surfaces << "   <Grid Name=\"separated_faces\" GridType=\"Uniform\">\n"
             << "    <Topology TopologyType=\"Quadrilateral\" NumberOfElements=\"" << mesh.separated_faces
             << "\">"
             << DataItem(std::to_string(mesh.separated_faces) + " 4", "Int",
                         MeshName(mesh.mesh) + ":/separated_faces")
             << "</Topology>\n"
             << "    <Geometry GeometryType=\"XYZ\">" << DataItem(node_vectors, "Float", path + ":/position")
             << "</Geometry>\n   </Grid>\n";
  if (surface_names_.empty() && mesh.separated_faces == 0) return xdmf.str();
  // with surfaces (tools): the body and each surface, a spatial collection at this time
  std::string body = xdmf.str();
  body.replace(body.find("    <Time Value"), body.find("/>\n") + 3 - body.find("    <Time Value"), "");
  std::ostringstream collection;
  collection.precision(17);
  collection << "   <Grid Name=\"frame-" << frame
             << "-all\" GridType=\"Collection\" CollectionType=\"Spatial\">\n"
             << "    <Time Value=\"" << times_[frame] << "\"/>\n"
             << body << surfaces.str();
  for (size_t s = 0; s < surface_names_.size(); ++s) {
    const std::string &name = surface_names_[s];
    collection << "   <Grid Name=\"" << name << "\" GridType=\"Uniform\">\n"
               << "    <Topology TopologyType=\"Triangle\" NumberOfElements=\"" << surface_sizes_[s][1]
               << "\">"
               << DataItem(std::to_string(surface_sizes_[s][1]) + " 3", "Int",
                           path + ":/" + name + "_triangles")
               << "</Topology>\n"
               << "    <Geometry GeometryType=\"XYZ\">"
               << DataItem(std::to_string(surface_sizes_[s][0]) + " 3", "Float",
                           path + ":/" + name + "_points")
               << "</Geometry>\n   </Grid>\n";
  }
  collection << "   </Grid>\n";
  return collection.str();
}

// The first time (and after a restart) the whole index through a temporary file; then each frame
// appended in place: its grid and the closing tags written over the old closing tags in one
// write, so that the cost per frame is constant and a killed run leaves a valid index.
bool FrameWriter::UpdateIndex() {
  static const std::string closing = "  </Grid>\n </Domain>\n</Xdmf>\n";
  const std::string path = directory_ + "/frames.xdmf";
  if (index_end_ < 0) {
    std::string xdmf = "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n <Domain>\n"
                       "  <Grid Name=\"mss\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
    for (size_t f = 0; f < times_.size(); ++f)
      xdmf += GridText(f);
    index_end_ = (long long)xdmf.size();
    return WriteFileAtomically(directory_, "frames.xdmf", xdmf + closing);
  }
  const std::string text = GridText(times_.size() - 1) + closing;
  const int descriptor = open(path.c_str(), O_WRONLY);
  if (descriptor < 0) return false;
  const bool ok = pwrite(descriptor, text.data(), text.size(), (off_t)index_end_) == (ssize_t)text.size();
  close(descriptor);
  index_end_ += (long long)(text.size() - closing.size());
  return ok;
}

PetscErrorCode FrameWriter::Write(double time, Vec positions, const std::vector<CellField> &cell_fields,
                                  const std::vector<ParticleField> &particle_fields,
                                  const std::vector<FrameSurface> &surfaces) {
  PetscFunctionBeginUser;
  PetscCall(FlushMesh());
  const DistributedLattice &lattice = *lattice_;
  const PetscInt frame = (PetscInt)times_.size();
  char name[64];
  std::snprintf(name, sizeof(name), "frames/frame-%06d.h5", (int)frame);
  PetscCall(lattice.ToNatural(positions, natural_positions_));
  field_names_.clear();
  for (const CellField &field : cell_fields)
    field_names_.push_back(field.name);
  particle_fields_.clear();
  for (const ParticleField &field : particle_fields)
    particle_fields_.push_back({field.name, field.scalar});
  surface_names_.clear();
  surface_sizes_.clear();
  for (const FrameSurface &surface : surfaces) {
    surface_names_.push_back(surface.name);
    surface_sizes_.push_back({surface.points.size() / 3, surface.triangles.size() / 3});
  }
  PetscMPIInt rank;
  PetscCallMPI(MPI_Comm_rank(lattice.Comm(), &rank));
  const GlobalId particles = lattice.GlobalParticleCount(), local = (GlobalId)lattice.NaturalIds().size();
  const GlobalId cells = lattice.GlobalCellCount(), local_cells = (GlobalId)lattice.NaturalCellIds().size();
  PetscCall(WriteHdf5Atomically(lattice.Comm(), directory_ + "/" + name, [&](hid_t file) -> PetscErrorCode {
    PetscFunctionBeginUser;
    const PetscScalar *x, *x0;
    PetscCall(VecGetArrayRead(natural_positions_, &x));
    PetscCall(VecGetArrayRead(natural_reference_, &x0));
    PetscCall(WriteDoubleDataset(file, "position", particles, 3, lattice.NaturalOffset(), local, x));
    std::vector<double> displacement(3 * local);
    for (size_t q = 0; q < displacement.size(); ++q)
      displacement[q] = x[q] - x0[q];
    PetscCall(WriteDoubleDataset(file, "displacement", particles, 3, lattice.NaturalOffset(), local,
                                 displacement.data()));
    PetscCall(VecRestoreArrayRead(natural_reference_, &x0));
    PetscCall(VecRestoreArrayRead(natural_positions_, &x));
    for (const CellField &field : cell_fields) {
      const std::vector<double> &values = field.values;
      PetscScalar *cell;
      PetscCall(VecGetArray(cell_values_, &cell));
      std::copy(values.begin(), values.end(), cell);
      PetscCall(VecRestoreArray(cell_values_, &cell));
      PetscCall(lattice.CellsToNatural(cell_values_, natural_cell_values_));
      const PetscScalar *natural;
      PetscCall(VecGetArrayRead(natural_cell_values_, &natural));
      PetscCall(WriteDoubleDataset(file, field.name.c_str(), cells, 1, lattice.NaturalCellOffset(),
                                   local_cells, natural));
      PetscCall(VecRestoreArrayRead(natural_cell_values_, &natural));
    }
    for (const ParticleField &field : particle_fields) {
      PetscCall(lattice.ToNatural(field.values, natural_positions_));
      const PetscScalar *v;
      PetscCall(VecGetArrayRead(natural_positions_, &v));
      std::vector<double> first(field.scalar ? local : 0);
      for (size_t n = 0; n < first.size(); ++n)
        first[n] = v[3 * n];
      PetscCall(WriteDoubleDataset(file, field.name.c_str(), particles, field.scalar ? 1 : 3,
                                   lattice.NaturalOffset(), local, field.scalar ? first.data() : v));
      PetscCall(VecRestoreArrayRead(natural_positions_, &v));
    }
    for (const FrameSurface &surface : surfaces) { // rank 0 writes them
      const GlobalId points = (GlobalId)surface.points.size() / 3,
                     triangles = (GlobalId)surface.triangles.size() / 3;
      PetscCall(WriteDoubleDataset(file, (surface.name + "_points").c_str(), points, 3, 0,
                                   rank == 0 ? points : 0, surface.points.data()));
      PetscCall(WriteInt64Dataset(file, (surface.name + "_triangles").c_str(), triangles, 3, 0,
                                  rank == 0 ? triangles : 0, surface.triangles.data()));
    }
    PetscFunctionReturn(PETSC_SUCCESS);
  }));
  times_.push_back(time);
  frame_meshes_.push_back({mesh_, particles, cells, separated_faces_});

  int written = 1;
  if (rank == 0) written = UpdateIndex();
  PetscCallMPI(MPI_Bcast(&written, 1, MPI_INT, 0, lattice.Comm()));
  PetscCheck(written, lattice.Comm(), PETSC_ERR_FILE_WRITE, "cannot write '%s/frames.xdmf'",
             directory_.c_str());
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
