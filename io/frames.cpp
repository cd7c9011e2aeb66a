// XDMF + HDF5 frame output.
#include "io/frames.hpp"

#include "io/hdf5_call.hpp"
#include "io/output_directory.hpp"
#include "io/state_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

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
                                  const std::string &directory) {
  PetscFunctionBeginUser;
  lattice_ = &lattice;
  directory_ = directory;
  PetscMPIInt rank;
  PetscCallMPI(MPI_Comm_rank(lattice.Comm(), &rank));
  if (rank == 0) mkdir((directory + "/frames").c_str(), 0755);
  PetscCallMPI(MPI_Barrier(lattice.Comm()));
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

  PetscCall(
      WriteHdf5Atomically(lattice.Comm(), directory + "/frames/mesh.h5", [&](hid_t file) -> PetscErrorCode {
        PetscFunctionBeginUser;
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

std::string FrameWriter::GridText(size_t frame, GlobalId particles, GlobalId cells) const {
  const std::string node_vectors = std::to_string(particles) + " 3", cell_count = std::to_string(cells);
  char file[64];
  std::snprintf(file, sizeof(file), "frames/frame-%06d.h5", (int)frame);
  const std::string path(file);
  std::ostringstream xdmf;
  xdmf.precision(17);
  xdmf << "   <Grid Name=\"frame-" << frame << "\" GridType=\"Uniform\">\n"
       << "    <Time Value=\"" << times_[frame] << "\"/>\n"
       << "    <Topology TopologyType=\"Hexahedron\" NumberOfElements=\"" << cells << "\">"
       << DataItem(cell_count + " 8", "Int", "frames/mesh.h5:/topology") << "</Topology>\n"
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
  if (surface_names_.empty()) return xdmf.str();
  // with surfaces (tools): the body and each surface, a spatial collection at this time
  std::string body = xdmf.str();
  body.replace(body.find("    <Time Value"), body.find("/>\n") + 3 - body.find("    <Time Value"), "");
  std::ostringstream collection;
  collection.precision(17);
  collection << "   <Grid Name=\"frame-" << frame
             << "-all\" GridType=\"Collection\" CollectionType=\"Spatial\">\n"
             << "    <Time Value=\"" << times_[frame] << "\"/>\n"
             << body;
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
bool FrameWriter::UpdateIndex(GlobalId particles, GlobalId cells) {
  static const std::string closing = "  </Grid>\n </Domain>\n</Xdmf>\n";
  const std::string path = directory_ + "/frames.xdmf";
  if (index_end_ < 0) {
    std::string xdmf = "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n <Domain>\n"
                       "  <Grid Name=\"mss\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
    for (size_t f = 0; f < times_.size(); ++f)
      xdmf += GridText(f, particles, cells);
    index_end_ = (long long)xdmf.size();
    return WriteFileAtomically(directory_, "frames.xdmf", xdmf + closing);
  }
  const std::string text = GridText(times_.size() - 1, particles, cells) + closing;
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

  int written = 1;
  if (rank == 0) written = UpdateIndex(particles, cells);
  PetscCallMPI(MPI_Bcast(&written, 1, MPI_INT, 0, lattice.Comm()));
  PetscCheck(written, lattice.Comm(), PETSC_ERR_FILE_WRITE, "cannot write '%s/frames.xdmf'",
             directory_.c_str());
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
