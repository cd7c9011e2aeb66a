// Parallel HDF5 checkpoints with an order-independent checksum.
#include "io/checkpoint.hpp"

#include "io/hdf5_call.hpp"
#include "io/state_file.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace mss {

namespace {

const char *checkpoint_format_name = "mss-checkpoint";

std::uint64_t Mix(std::uint64_t z) {
  z += 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// Checksum term of one value at a position of a dataset: summed (mod 2^64) over all values, so
// that any distribution over ranks gives the same total.
std::uint64_t Term(std::uint64_t dataset, std::uint64_t position, std::uint64_t bits) {
  return Mix(Mix(dataset * 0x100000001B3ull + position) ^ bits);
}

std::uint64_t Bits(double value) {
  std::uint64_t bits;
  std::memcpy(&bits, &value, sizeof(bits));
  return bits;
}

std::uint64_t HeaderChecksum(const CheckpointHeader &h) {
  std::uint64_t sum = Term(1000, 0, Bits(h.time)) + Term(1000, 1, Bits(h.dt)) +
                      Term(1000, 2, Bits(h.previous_time)) + Term(1000, 3, (std::uint64_t)h.step) +
                      Term(1000, 4, (std::uint64_t)h.particles) + Term(1000, 5, (std::uint64_t)h.cells);
  const std::string text = h.options + "|" + h.integrator;
  for (size_t c = 0; c < text.size(); ++c)
    sum += Term(1001, c, (unsigned char)text[c]);
  for (size_t f = 0; f < h.frame_times.size(); ++f)
    sum += Term(1002, f, Bits(h.frame_times[f]));
  for (size_t f = 0; f < h.integrator_scalars.size(); ++f)
    sum += Term(999, f, Bits(h.integrator_scalars[f]));
  for (size_t f = 0; f < h.tool_scalars.size(); ++f)
    sum += Term(998, f, Bits(h.tool_scalars[f]));
  for (size_t f = 0; f < h.material_scalars.size(); ++f)
    sum += Term(997, f, Bits(h.material_scalars[f]));
  for (size_t v = 0; v < h.vectors.size(); ++v)
    for (size_t c = 0; c < h.vectors[v].size(); ++c)
      sum += Term(1003 + v, c, (unsigned char)h.vectors[v][c]);
  return sum;
}

PetscErrorCode WriteStringAttribute(hid_t location, const char *name, const std::string &value) {
  PetscFunctionBeginUser;
  hid_t type = H5Tcopy(H5T_C_S1);
  Hdf5Call(H5Tset_size(type, std::max<size_t>(1, value.size())));
  hid_t space = H5Screate(H5S_SCALAR);
  hid_t attribute = H5Acreate2(location, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
  Hdf5CollectiveCall(location, H5Awrite(attribute, type, value.empty() ? " " : value.c_str()));
  H5Aclose(attribute);
  H5Sclose(space);
  H5Tclose(type);
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode WriteNumberAttribute(hid_t location, const char *name, hid_t type, const void *value,
                                    hsize_t count) {
  PetscFunctionBeginUser;
  hid_t space = count == 0 ? H5Screate(H5S_NULL) : H5Screate_simple(1, &count, nullptr);
  hid_t attribute = H5Acreate2(location, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
  if (count > 0) Hdf5CollectiveCall(location, H5Awrite(attribute, type, value));
  H5Aclose(attribute);
  H5Sclose(space);
  PetscFunctionReturn(PETSC_SUCCESS);
}

// Reads attributes on rank 0; returns an error text instead of failing.
bool ReadString(hid_t location, const char *name, std::string &value) {
  hid_t attribute = H5Aopen(location, name, H5P_DEFAULT);
  if (attribute < 0) return false;
  hid_t type = H5Aget_type(attribute);
  bool ok = H5Tget_class(type) == H5T_STRING;
  if (ok) {
    std::vector<char> text(H5Tget_size(type) + 1, 0);
    hid_t memory = H5Tcopy(H5T_C_S1);
    H5Tset_size(memory, text.size());
    ok = H5Aread(attribute, memory, text.data()) >= 0;
    H5Tclose(memory);
    value = text.data();
    if (value == " ") value.clear();
  }
  H5Tclose(type);
  H5Aclose(attribute);
  return ok;
}

bool ReadNumbers(hid_t location, const char *name, hid_t type, void *value, size_t size, hsize_t *count) {
  hid_t attribute = H5Aopen(location, name, H5P_DEFAULT);
  if (attribute < 0) return false;
  hid_t space = H5Aget_space(attribute);
  hsize_t n = 0;
  if (H5Sget_simple_extent_type(space) == H5S_SIMPLE)
    H5Sget_simple_extent_dims(space, &n, nullptr);
  else if (H5Sget_simple_extent_type(space) == H5S_SCALAR)
    n = 1;
  bool ok = n <= size;
  if (ok && n > 0) ok = H5Aread(attribute, type, value) >= 0;
  if (count) *count = n;
  H5Sclose(space);
  H5Aclose(attribute);
  return ok;
}

// "a,b,c" -> {a, b, c}: the dataset names stored in the "vectors" attribute.
std::vector<std::string> SplitNames(const std::string &names) {
  std::vector<std::string> parts;
  for (size_t start = 0; start < names.size();) {
    size_t end = names.find(',', start);
    if (end == std::string::npos) end = names.size();
    parts.push_back(names.substr(start, end - start));
    start = end + 1;
  }
  return parts;
}

// A small 1-D double dataset, read on one rank.
bool ReadSmallDataset(hid_t file, const char *name, std::vector<double> &values) {
  hid_t dataset = H5Dopen2(file, name, H5P_DEFAULT);
  if (dataset < 0) return false;
  hid_t space = H5Dget_space(dataset);
  hsize_t count = 0;
  bool good = H5Sget_simple_extent_ndims(space) == 1;
  if (good) H5Sget_simple_extent_dims(space, &count, nullptr);
  values.assign(count, 0.0);
  if (good && count > 0)
    good = H5Dread(dataset, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()) >= 0;
  H5Sclose(space);
  H5Dclose(dataset);
  return good;
}

std::string ReadHeaderOnRank0(const std::string &path, CheckpointHeader &h, std::uint64_t &checksum) {
  if (access(path.c_str(), R_OK) != 0) return "cannot read the checkpoint file '" + path + "'";
  DisableHdf5Errors();
  if (H5Fis_hdf5(path.c_str()) <= 0)
    return "'" + path + "' is not an HDF5 file: it is truncated, corrupted or not a checkpoint";
  hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file < 0) return "cannot open the checkpoint '" + path + "': it is truncated or corrupted";
  std::string format, error, names;
  int version = 0;
  long long step = 0, counts[2] = {0, 0};
  double numbers[3];
  if (!ReadString(file, "format", format) || format != checkpoint_format_name)
    error = "'" + path + "' is not an mss checkpoint (no format attribute '" + checkpoint_format_name + "')";
  else if (!ReadNumbers(file, "format_version", H5T_NATIVE_INT, &version, 1, nullptr))
    error = "'" + path + "' has no format_version: it is corrupted";
  else if (version != checkpoint_format_version)
    error = "'" + path + "' has checkpoint format version " + std::to_string(version) +
            "; this mss reads version " + std::to_string(checkpoint_format_version);
  else if (!ReadNumbers(file, "time_dt_previous", H5T_NATIVE_DOUBLE, numbers, 3, nullptr) ||
           !ReadNumbers(file, "step", H5T_NATIVE_LLONG, &step, 1, nullptr) ||
           !ReadNumbers(file, "particles_cells", H5T_NATIVE_LLONG, counts, 2, nullptr) ||
           !ReadNumbers(file, "checksum", H5T_NATIVE_UINT64, &checksum, 1, nullptr) ||
           !ReadString(file, "options", h.options) || !ReadString(file, "integrator", h.integrator) ||
           !ReadString(file, "vectors", names))
    error = "'" + path + "' misses checkpoint attributes: it is corrupted";
  else if (!ReadSmallDataset(file, "frame_times", h.frame_times) ||
           !ReadSmallDataset(file, "integrator_scalars", h.integrator_scalars))
    error = "'" + path + "' has no readable frame_times or integrator_scalars: it is corrupted";
  for (auto &[name, values] : h.OptionalScalars())
    if (error.empty() && H5Lexists(file, name, H5P_DEFAULT) > 0 && !ReadSmallDataset(file, name, *values))
      error = "'" + path + "' has no readable " + name + ": it is corrupted";
  H5Fclose(file);
  if (!error.empty()) return error;
  h.format_version = version;
  h.time = numbers[0], h.dt = numbers[1], h.previous_time = numbers[2];
  h.step = (PetscInt)step;
  h.particles = counts[0], h.cells = counts[1];
  h.vectors = SplitNames(names);
  return "";
}

PetscErrorCode BroadcastString(MPI_Comm comm, std::string &text) {
  PetscFunctionBeginUser;
  unsigned long long length = text.size();
  PetscCallMPI(MPI_Bcast(&length, 1, MPI_UNSIGNED_LONG_LONG, 0, comm));
  text.resize(length);
  PetscCallMPI(MPI_Bcast(text.data(), (int)length, MPI_CHAR, 0, comm));
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace

PetscErrorCode WriteCheckpoint(const DistributedLattice &lattice, const std::string &directory,
                               const CheckpointHeader &header,
                               const std::vector<std::pair<std::string, Vec>> &vectors, PetscInt keep,
                               std::vector<std::string> &own, std::string &path) {
  PetscFunctionBeginUser;
  const char *pause = std::getenv("MSS_TEST_CHECKPOINT_PAUSE");
  const double test_pause = pause ? std::atof(pause) : 0.0;
  MPI_Comm comm = lattice.Comm();
  PetscMPIInt rank;
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  char name[64];
  std::snprintf(name, sizeof(name), "checkpoint-%019lld.h5", (long long)header.step);
  path = directory + "/" + name;
  const std::string temporary = path + ".tmp";
  hid_t file;
  PetscCall(CreateParallelFile(comm, temporary, &file));
  const GlobalId rows = lattice.GlobalParticleCount(), offset = lattice.NaturalOffset(),
                 local = (GlobalId)lattice.NaturalIds().size();
  std::uint64_t local_sum = 0;
  for (GlobalId n = 0; n < local; ++n)
    local_sum += Term(0, offset + n, (std::uint64_t)lattice.NaturalIds()[n]);
  PetscCall(WriteInt64Dataset(file, "particle_id", rows, 1, offset, local, lattice.NaturalIds().data()));
  std::string names;
  Vec natural;
  PetscCall(lattice.CreateNaturalVector(&natural));
  for (size_t v = 0; v < vectors.size(); ++v) {
    PetscCall(lattice.ToNatural(vectors[v].second, natural));
    const PetscScalar *x;
    PetscCall(VecGetArrayRead(natural, &x));
    for (GlobalId q = 0; q < 3 * local; ++q)
      local_sum += Term(1 + v, 3 * offset + q, Bits(x[q]));
    PetscCall(WriteDoubleDataset(file, vectors[v].first.c_str(), rows, 3, offset, local, x));
    PetscCall(VecRestoreArrayRead(natural, &x));
    names += (v ? "," : "") + vectors[v].first;
    if (v == 0 && test_pause > 0) {
      Hdf5CollectiveCall(file, H5Fflush(file, H5F_SCOPE_GLOBAL));
      usleep((useconds_t)(test_pause * 1e6));
    }
  }
  PetscCall(VecDestroy(&natural));
  std::uint64_t checksum = 0;
  PetscCallMPI(MPI_Allreduce(&local_sum, &checksum, 1, MPI_UINT64_T, MPI_SUM, comm));
  CheckpointHeader complete = header;
  complete.vectors.clear();
  for (const auto &vector : vectors)
    complete.vectors.push_back(vector.first);
  complete.particles = rows;
  complete.cells = lattice.GlobalCellCount();
  checksum += HeaderChecksum(complete);
  // attributes (collective calls, same values on every rank)
  const int version = checkpoint_format_version;
  const double numbers[3] = {complete.time, complete.dt, complete.previous_time};
  const long long step = complete.step,
                  counts[2] = {(long long)complete.particles, (long long)complete.cells};
  PetscCall(WriteStringAttribute(file, "format", checkpoint_format_name));
  PetscCall(WriteNumberAttribute(file, "format_version", H5T_NATIVE_INT, &version, 1));
  PetscCall(WriteNumberAttribute(file, "time_dt_previous", H5T_NATIVE_DOUBLE, numbers, 3));
  PetscCall(WriteNumberAttribute(file, "step", H5T_NATIVE_LLONG, &step, 1));
  PetscCall(WriteNumberAttribute(file, "particles_cells", H5T_NATIVE_LLONG, counts, 2));
  const GlobalId frames = (GlobalId)complete.frame_times.size();
  PetscCall(WriteDoubleDataset(file, "frame_times", frames, 1, 0, rank == 0 ? frames : 0,
                               complete.frame_times.data()));
  const GlobalId scalars = (GlobalId)complete.integrator_scalars.size();
  PetscCall(WriteDoubleDataset(file, "integrator_scalars", scalars, 1, 0, rank == 0 ? scalars : 0,
                               complete.integrator_scalars.data()));
  for (auto &[name, values] : complete.OptionalScalars())
    if (!values->empty()) {
      const GlobalId count = (GlobalId)values->size();
      PetscCall(WriteDoubleDataset(file, name, count, 1, 0, rank == 0 ? count : 0, values->data()));
    }
  PetscCall(WriteStringAttribute(file, "options", complete.options));
  PetscCall(WriteStringAttribute(file, "integrator", complete.integrator));
  PetscCall(WriteStringAttribute(file, "vectors", names));
  PetscCall(WriteNumberAttribute(file, "checksum", H5T_NATIVE_UINT64, &checksum, 1));
  Hdf5CollectiveCall(file, H5Fflush(file, H5F_SCOPE_GLOBAL));
  Hdf5Call(H5Fclose(file));
  int ok = 1;
  if (rank == 0) {
    int descriptor = open(temporary.c_str(), O_RDONLY);
    if (descriptor >= 0) fsync(descriptor), close(descriptor);
    ok = std::rename(temporary.c_str(), path.c_str()) == 0;
    int directory_descriptor = open(directory.c_str(), O_RDONLY);
    if (directory_descriptor >= 0) fsync(directory_descriptor), close(directory_descriptor);
    // keep the newest `keep` checkpoints of this run
    if (ok) {
      own.erase(std::remove(own.begin(), own.end(), name), own.end());
      own.push_back(name);
      while (keep > 0 && (PetscInt)own.size() > keep) {
        std::remove((directory + "/" + own.front()).c_str());
        own.erase(own.begin());
      }
    }
  }
  PetscCallMPI(MPI_Bcast(&ok, 1, MPI_INT, 0, comm));
  PetscCheck(ok, comm, PETSC_ERR_FILE_WRITE, "cannot rename '%s' to '%s'", temporary.c_str(), path.c_str());
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode ReadCheckpointHeader(MPI_Comm comm, const std::string &path, CheckpointHeader &header) {
  PetscMPIInt rank;
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  std::string error;
  std::uint64_t checksum = 0;
  if (rank == 0) error = ReadHeaderOnRank0(path, header, checksum);
  PetscCall(BroadcastString(comm, error));
  PetscCheck(error.empty(), comm, PETSC_ERR_USER_INPUT, "%s", error.c_str());
  double numbers[3] = {header.time, header.dt, header.previous_time};
  long long integers[4] = {header.step, (long long)header.particles, (long long)header.cells,
                           (long long)header.frame_times.size()};
  PetscCallMPI(MPI_Bcast(numbers, 3, MPI_DOUBLE, 0, comm));
  PetscCallMPI(MPI_Bcast(integers, 4, MPI_LONG_LONG, 0, comm));
  header.time = numbers[0], header.dt = numbers[1], header.previous_time = numbers[2];
  header.step = (PetscInt)integers[0], header.particles = integers[1], header.cells = integers[2];
  header.frame_times.resize(integers[3]);
  PetscCallMPI(MPI_Bcast(header.frame_times.data(), (int)integers[3], MPI_DOUBLE, 0, comm));
  int scalars = (int)header.integrator_scalars.size();
  PetscCallMPI(MPI_Bcast(&scalars, 1, MPI_INT, 0, comm));
  header.integrator_scalars.resize(scalars);
  PetscCallMPI(MPI_Bcast(header.integrator_scalars.data(), scalars, MPI_DOUBLE, 0, comm));
  for (auto &[name, values] : header.OptionalScalars()) {
    int count = (int)values->size();
    PetscCallMPI(MPI_Bcast(&count, 1, MPI_INT, 0, comm));
    values->resize(count);
    PetscCallMPI(MPI_Bcast(values->data(), count, MPI_DOUBLE, 0, comm));
  }
  PetscCall(BroadcastString(comm, header.options));
  PetscCall(BroadcastString(comm, header.integrator));
  std::string names;
  for (size_t v = 0; v < header.vectors.size(); ++v)
    names += (v ? "," : "") + header.vectors[v];
  PetscCall(BroadcastString(comm, names));
  header.vectors = SplitNames(names);
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode ReadCheckpointVectors(const DistributedLattice &lattice, const std::string &path,
                                     const CheckpointHeader &header, std::map<std::string, Vec> &vectors) {
  PetscFunctionBeginUser;
  MPI_Comm comm = lattice.Comm();
  PetscCheck(header.particles == lattice.GlobalParticleCount() && header.cells == lattice.GlobalCellCount(),
             comm, PETSC_ERR_USER_INPUT,
             "'%s' holds %lld particles and %lld cells, this lattice has %lld and %lld", path.c_str(),
             (long long)header.particles, (long long)header.cells, (long long)lattice.GlobalParticleCount(),
             (long long)lattice.GlobalCellCount());
  DisableHdf5Errors();
  hid_t access = H5Pcreate(H5P_FILE_ACCESS);
  Hdf5Call(H5Pset_fapl_mpio(access, comm, MPI_INFO_NULL));
  hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, access);
  H5Pclose(access);
  int opened = file >= 0;
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &opened, 1, MPI_INT, MPI_MIN, comm));
  PetscCheck(opened, comm, PETSC_ERR_USER_INPUT, "cannot open the checkpoint '%s'", path.c_str());
  const GlobalId offset = lattice.NaturalOffset(), local = (GlobalId)lattice.NaturalIds().size();
  std::uint64_t local_sum = 0;
  int ok = 1;
  auto read = [&](const char *name, hid_t type, int columns, void *buffer) {
    hid_t dataset = H5Dopen2(file, name, H5P_DEFAULT);
    if (dataset < 0) return false;
    hid_t file_space = H5Dget_space(dataset);
    hsize_t dims[2] = {0, 0};
    const int rank = H5Sget_simple_extent_ndims(file_space);
    H5Sget_simple_extent_dims(file_space, dims, nullptr);
    bool good = rank == (columns > 1 ? 2 : 1) && dims[0] == (hsize_t)header.particles &&
                (columns == 1 || dims[1] == (hsize_t)columns);
    hsize_t start[2] = {(hsize_t)offset, 0}, count[2] = {(hsize_t)local, (hsize_t)columns};
    hid_t memory_space = H5Screate_simple(columns > 1 ? 2 : 1, count, nullptr);
    if (good) {
      if (local > 0)
        H5Sselect_hyperslab(file_space, H5S_SELECT_SET, start, nullptr, count, nullptr);
      else
        H5Sselect_none(file_space), H5Sselect_none(memory_space);
      hid_t transfer = H5Pcreate(H5P_DATASET_XFER);
      H5Pset_dxpl_mpio(transfer, H5FD_MPIO_COLLECTIVE);
      good = H5Dread(dataset, type, memory_space, file_space, transfer, buffer) >= 0;
      H5Pclose(transfer);
    }
    H5Sclose(memory_space);
    H5Sclose(file_space);
    H5Dclose(dataset);
    return good;
  };
  std::vector<std::int64_t> ids(local);
  ok = read("particle_id", H5T_NATIVE_INT64, 1, ids.data());
  for (GlobalId n = 0; ok && n < local; ++n) {
    ok = ids[n] == lattice.NaturalIds()[n];
    local_sum += Term(0, offset + n, (std::uint64_t)ids[n]);
  }
  int same_lattice = ok;
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &same_lattice, 1, MPI_INT, MPI_MIN, comm));
  if (!same_lattice) H5Fclose(file);
  PetscCheck(same_lattice, comm, PETSC_ERR_USER_INPUT,
             "'%s' does not belong to this lattice (particle ids differ) or is corrupted", path.c_str());
  Vec natural;
  PetscCall(lattice.CreateNaturalVector(&natural));
  for (size_t v = 0; v < header.vectors.size(); ++v) {
    PetscScalar *x;
    PetscCall(VecGetArray(natural, &x));
    int good = read(header.vectors[v].c_str(), H5T_NATIVE_DOUBLE, 3, x);
    for (GlobalId q = 0; good && q < 3 * local; ++q)
      local_sum += Term(1 + v, 3 * offset + q, Bits(x[q]));
    PetscCall(VecRestoreArray(natural, &x));
    PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &good, 1, MPI_INT, MPI_MIN, comm));
    if (!good) {
      H5Fclose(file);
      PetscCall(VecDestroy(&natural));
      SETERRQ(comm, PETSC_ERR_USER_INPUT,
              "cannot read dataset '%s' of '%s': the checkpoint is truncated or corrupted",
              header.vectors[v].c_str(), path.c_str());
    }
    Vec particles;
    PetscCall(lattice.CreateParticleVector(&particles));
    PetscCall(lattice.FromNatural(natural, particles));
    vectors[header.vectors[v]] = particles;
  }
  PetscCall(VecDestroy(&natural));
  H5Fclose(file);
  std::uint64_t checksum = 0, stored = 0;
  PetscCallMPI(MPI_Allreduce(&local_sum, &checksum, 1, MPI_UINT64_T, MPI_SUM, comm));
  checksum += HeaderChecksum(header);
  {
    PetscMPIInt rank;
    PetscCallMPI(MPI_Comm_rank(comm, &rank));
    if (rank == 0) {
      CheckpointHeader unused;
      ReadHeaderOnRank0(path, unused, stored);
    }
    PetscCallMPI(MPI_Bcast(&stored, 1, MPI_UINT64_T, 0, comm));
  }
  if (checksum != stored)
    for (auto &entry : vectors)
      PetscCall(VecDestroy(&entry.second));
  PetscCheck(checksum == stored, comm, PETSC_ERR_USER_INPUT,
             "'%s' is corrupted: its checksum does not match its data; restart from another checkpoint",
             path.c_str());
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
