// Label maps from HDF5 and NIfTI files (see label_image.hpp).
#include "io/label_image.hpp"

#include "io/hdf5_call.hpp"

#include <nifti2_io.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <vector>

namespace mss {

namespace {

/// The image on the lattice's axes: voxel (i, j, k) at labels[i + n0 (j + n1 k)].
struct Voxels {
  std::array<GlobalId, 3> count = {0, 0, 0};
  std::vector<std::int64_t> labels;
};

std::string ReadHdf5Labels(const std::string &file, Voxels &voxels, LabelImage &image) {
  image.format = "hdf5";
  DisableHdf5Errors();
  if (H5Fis_hdf5(file.c_str()) <= 0)
    return "the label file '" + file + "' is neither an HDF5 file nor named .nii or .nii.gz";
  return ReadHdf5Volume(file, "labels", "label", voxels.count, voxels.labels);
}

/// Copies the image's values, converted to integers, into values (NIfTI order, i fastest).
std::string NiftiValues(const nifti_image &nim, const std::string &file, std::vector<std::int64_t> &values) {
  values.resize(nim.nvox);
  auto copy = [&](auto sample) -> std::string {
    using T = decltype(sample);
    const T *data = static_cast<const T *>(nim.data);
    for (int64_t n = 0; n < nim.nvox; ++n) {
      const double value = (double)data[n];
      if (!(value == std::floor(value)))
        return "the NIfTI file '" + file + "' holds the value " + std::to_string(value) +
               ": labels must be whole numbers";
      values[n] = (std::int64_t)data[n];
    }
    return "";
  };
  switch (nim.datatype) {
  case DT_UINT8:
    return copy(std::uint8_t{});
  case DT_INT8:
    return copy(std::int8_t{});
  case DT_UINT16:
    return copy(std::uint16_t{});
  case DT_INT16:
    return copy(std::int16_t{});
  case DT_UINT32:
    return copy(std::uint32_t{});
  case DT_INT32:
    return copy(std::int32_t{});
  case DT_UINT64:
    return copy(std::uint64_t{});
  case DT_INT64:
    return copy(std::int64_t{});
  case DT_FLOAT32:
    return copy(float{});
  case DT_FLOAT64:
    return copy(double{});
  default:
    return "the NIfTI file '" + file + "' has data type " + nifti_datatype_string(nim.datatype) +
           ": labels must be integers (uint8, int16, uint16, int32, ...) or whole-valued floats";
  }
}

/// Metres per unit of the header's spatial unit (unknown units: millimetres, the convention of
/// medical images).
double MetresPerUnit(int units) {
  switch (XYZT_TO_SPACE(units)) {
  case NIFTI_UNITS_METER:
    return 1.0;
  case NIFTI_UNITS_MICRON:
    return 1e-6;
  default:
    return 1e-3;
  }
}

/// The image axes the world's +x, +y, +z (RAS) follow most closely, from the header's sform
/// (or qform; or the voxel axes when it has neither).
void NiftiAxes(const nifti_image &nim, int axis[3], bool flip[3]) {
  for (int w = 0; w < 3; ++w)
    axis[w] = w, flip[w] = false;
  if (nim.sform_code <= 0 && nim.qform_code <= 0) return;
  const nifti_dmat44 &m = nim.sform_code > 0 ? nim.sto_xyz : nim.qto_xyz;
  int codes[3];
  nifti_dmat44_to_orientation(m, &codes[0], &codes[1], &codes[2]);
  for (int a = 0; a < 3; ++a) { // code 1..6: L2R, R2L, P2A, A2P, I2S, S2I
    if (codes[a] < 1 || codes[a] > 6) continue;
    const int w = (codes[a] - 1) / 2;
    axis[w] = a, flip[w] = codes[a] % 2 == 0;
  }
}

/// What is wrong with the image's shape, voxel sizes or scaling for a label map, or "".
std::string CheckNiftiHeader(const nifti_image &nim, const std::string &file) {
  const double dims[3] = {nim.dx, nim.dy, nim.dz};
  if (nim.nx < 1 || nim.ny < 1 || nim.nz < 1 || nim.nt > 1 || nim.nu > 1 || nim.nv > 1 || nim.nw > 1)
    return "the NIfTI file '" + file + "' has " + std::to_string(nim.ndim) +
           " dimensions: a label map is one 3-D volume";
  if (!(dims[0] > 0 && dims[1] > 0 && dims[2] > 0) || !std::isfinite(dims[0] * dims[1] * dims[2]))
    return "the NIfTI file '" + file + "' has voxel sizes " + std::to_string(dims[0]) + ", " +
           std::to_string(dims[1]) + ", " + std::to_string(dims[2]) + ": they must be > 0";
  if (nim.scl_slope != 0 && !(nim.scl_slope == 1 && nim.scl_inter == 0))
    return "the NIfTI file '" + file + "' scales its values (scl_slope " + std::to_string(nim.scl_slope) +
           "): a label map must store its labels unscaled";
  return "";
}

/// The image's values (NIfTI order) on the lattice's axes (NiftiAxes), with the voxel sizes in
/// metres, the axes and the world position of the lattice's corner.
void ReorientNifti(const nifti_image &nim, const std::vector<std::int64_t> &values, Voxels &voxels,
                   LabelImage &image) {
  int axis[3];
  bool flip[3];
  NiftiAxes(nim, axis, flip);
  const int64_t size[3] = {nim.nx, nim.ny, nim.nz};
  const double dims[3] = {nim.dx, nim.dy, nim.dz}, unit = MetresPerUnit(nim.xyz_units);
  image.axes.clear();
  for (int w = 0; w < 3; ++w) {
    voxels.count[w] = size[axis[w]];
    image.voxel_size[w] = unit * dims[axis[w]];
    image.axes += std::string(flip[w] ? "-" : "+") + "ijk"[axis[w]];
  }
  voxels.labels.assign(values.size(), 0);
  int64_t lattice[3], source[3];
  for (lattice[2] = 0; lattice[2] < voxels.count[2]; ++lattice[2])
    for (lattice[1] = 0; lattice[1] < voxels.count[1]; ++lattice[1])
      for (lattice[0] = 0; lattice[0] < voxels.count[0]; ++lattice[0]) {
        for (int w = 0; w < 3; ++w)
          source[axis[w]] = flip[w] ? voxels.count[w] - 1 - lattice[w] : lattice[w];
        voxels.labels[lattice[0] + voxels.count[0] * (lattice[1] + voxels.count[1] * lattice[2])] =
            values[source[0] + size[0] * (source[1] + size[1] * source[2])];
      }
  // World position of the lattice's corner: the outer corner of its first voxel.
  const bool has_affine = nim.sform_code > 0 || nim.qform_code > 0;
  const nifti_dmat44 &m = nim.sform_code > 0 ? nim.sto_xyz : nim.qto_xyz;
  double corner[3];
  for (int w = 0; w < 3; ++w)
    corner[axis[w]] = flip[w] ? voxels.count[w] - 0.5 : -0.5;
  for (int r = 0; r < 3; ++r)
    image.origin[r] =
        has_affine
            ? unit * (m.m[r][0] * corner[0] + m.m[r][1] * corner[1] + m.m[r][2] * corner[2] + m.m[r][3])
            : 0.0;
}

std::string ReadNiftiLabels(const std::string &file, Voxels &voxels, LabelImage &image) {
  nifti_set_debug_level(0);
  int header_version = 0; // 1 or 2, from the header's own size
  void *header = nifti_read_header(file.c_str(), &header_version, 0);
  if (!header || (header_version != 1 && header_version != 2)) {
    free(header);
    return "the label file '" + file + "' is not a NIfTI-1 or NIfTI-2 image (its header is not NIfTI's)";
  }
  free(header);
  image.format = header_version == 2 ? "nifti2" : "nifti1";
  nifti_image *nim = nifti_image_read(file.c_str(), 1);
  if (!nim || !nim->data) {
    if (nim) nifti_image_free(nim);
    return "cannot read the NIfTI file '" + file + "' (truncated or corrupted file?)";
  }
  std::vector<std::int64_t> values;
  std::string error = CheckNiftiHeader(*nim, file);
  if (error.empty()) error = NiftiValues(*nim, file, values);
  if (error.empty()) ReorientNifti(*nim, values, voxels, image);
  nifti_image_free(nim);
  return error;
}

std::string CheckLabelRange(const Voxels &voxels, const std::string &file) {
  for (const std::int64_t label : voxels.labels)
    if (label < 0 || label > 65535)
      return "the label file '" + file + "' holds the label " + std::to_string(label) +
             ": labels must be 0 (no cell) to 65535";
  return "";
}

/// The cells of the lattice (edge spacing) over the image, each with the label of the voxel that
/// holds its centre.
std::string Resample(const Voxels &voxels, const LabelImage &image, double spacing, const std::string &file,
                     std::array<GlobalId, 3> &cells, std::vector<CellLabel> &labels) {
  for (int w = 0; w < 3; ++w) {
    const double extent = voxels.count[w] * image.voxel_size[w];
    cells[w] = std::max<GlobalId>(1, (GlobalId)std::llround(extent / spacing));
    if ((double)cells[w] > 1e9)
      return "lattice_spacing " + std::to_string(spacing) + " cuts the image of '" + file +
             "' into too many cells: use a larger lattice_spacing";
  }
  labels.assign((size_t)cells[0] * cells[1] * cells[2], 0);
  std::vector<GlobalId> map[3];
  for (int w = 0; w < 3; ++w) {
    map[w].resize(cells[w]);
    for (GlobalId c = 0; c < cells[w]; ++c)
      map[w][c] =
          std::min<GlobalId>(voxels.count[w] - 1, (GlobalId)((c + 0.5) * spacing / image.voxel_size[w]));
  }
  for (GlobalId k = 0; k < cells[2]; ++k)
    for (GlobalId j = 0; j < cells[1]; ++j)
      for (GlobalId i = 0; i < cells[0]; ++i)
        labels[i + cells[0] * (j + cells[1] * k)] =
            (CellLabel)voxels.labels[map[0][i] + voxels.count[0] * (map[1][j] + voxels.count[1] * map[2][k])];
  return "";
}

/// Rank 0's part: the file to cells and labels.
std::string ReadLabels(const std::string &file, double spacing, std::array<GlobalId, 3> &cells,
                       std::vector<CellLabel> &labels, double &cell_spacing, LabelImage &image) {
  if (access(file.c_str(), R_OK) != 0)
    return "cannot read the label file '" + file + "': check lattice_labels";
  Voxels voxels;
  std::string error =
      IsNiftiFileName(file) ? ReadNiftiLabels(file, voxels, image) : ReadHdf5Labels(file, voxels, image);
  if (!error.empty()) return error;
  if (image.format == "hdf5") { // cells of lattice_spacing
    if (!(spacing > 0))
      return "lattice_labels '" + file +
             "' is an HDF5 label map, which has no voxel size: give lattice_spacing";
    image.voxel_size = {spacing, spacing, spacing};
  }
  if (!(error = CheckLabelRange(voxels, file)).empty()) return error;
  image.voxels = voxels.count;
  const double *size = image.voxel_size.data();
  const bool cubic =
      std::abs(size[0] - size[1]) <= 1e-6 * size[0] && std::abs(size[0] - size[2]) <= 1e-6 * size[0];
  if (!(spacing > 0)) {
    if (!cubic) {
      char text[400];
      std::snprintf(
          text, sizeof(text),
          "the voxels of '%s' are %.6g x %.6g x %.6g m, not cubes: give lattice_spacing to resample "
          "the image onto cubic cells",
          file.c_str(), size[0], size[1], size[2]);
      return text;
    }
    spacing = size[0];
  }
  cell_spacing = spacing;
  image.resampled = !(cubic && std::abs(spacing - size[0]) <= 1e-9 * spacing);
  if (!image.resampled) {
    cells = voxels.count;
    labels.resize(voxels.labels.size());
    for (size_t n = 0; n < labels.size(); ++n)
      labels[n] = (CellLabel)voxels.labels[n];
    return "";
  }
  return Resample(voxels, image, spacing, file, cells, labels);
}

} // namespace

std::string ReadHdf5Volume(const std::string &file, const char *dataset_name, const char *kind,
                           std::array<GlobalId, 3> &count, std::vector<std::int64_t> &values) {
  const std::string what = "the " + std::string(kind) + " file '" + file + "'";
  DisableHdf5Errors();
  if (H5Fis_hdf5(file.c_str()) <= 0) return what + " is not an HDF5 file";
  hid_t handle = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (handle < 0) return "cannot open " + what;
  const std::string dataset_text = "the dataset '" + std::string(dataset_name) + "' in '" + file + "'";
  std::string error;
  hid_t dataset = H5Dopen2(handle, dataset_name, H5P_DEFAULT);
  if (dataset < 0)
    error = what + " has no dataset '" + dataset_name + "'";
  else {
    hid_t space = H5Dget_space(dataset), type = H5Dget_type(dataset);
    hsize_t dims[3] = {0, 0, 0};
    if (H5Sget_simple_extent_ndims(space) != 3)
      error = dataset_text + " must be 3-D (nx, ny, nz)";
    else if (H5Tget_class(type) != H5T_INTEGER || H5Tget_size(type) > 2)
      error = dataset_text + " must hold uint8 or uint16 " + kind + " values";
    else {
      H5Sget_simple_extent_dims(space, dims, nullptr);
      std::vector<std::int64_t> ijk(dims[0] * dims[1] * dims[2]);
      if (H5Dread(dataset, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, ijk.data()) < 0)
        error = "cannot read " + dataset_text + " (truncated or corrupted file?)";
      else { // (i, j, k) with k fastest in the file -> lattice order with i fastest
        count = {(GlobalId)dims[0], (GlobalId)dims[1], (GlobalId)dims[2]};
        values.assign(ijk.size(), 0);
        for (hsize_t i = 0; i < dims[0]; ++i)
          for (hsize_t j = 0; j < dims[1]; ++j)
            for (hsize_t k = 0; k < dims[2]; ++k)
              values[i + dims[0] * (j + dims[1] * k)] = ijk[k + dims[2] * (j + dims[1] * i)];
      }
    }
    H5Tclose(type);
    H5Sclose(space);
    H5Dclose(dataset);
  }
  H5Fclose(handle);
  return error;
}

bool IsNiftiFileName(const std::string &file) {
  auto ends = [&](const char *suffix) {
    const size_t n = std::strlen(suffix);
    return file.size() >= n && file.compare(file.size() - n, n, suffix) == 0;
  };
  return ends(".nii") || ends(".nii.gz");
}

PetscErrorCode ReadLabelLattice(MPI_Comm comm, const std::string &file, double spacing, Lattice &lattice,
                                LabelImage &image) {
  PetscMPIInt rank;
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  std::array<GlobalId, 3> cells = {0, 0, 0};
  std::vector<CellLabel> labels;
  double cell_spacing = spacing;
  std::string error;
  if (rank == 0) error = ReadLabels(file, spacing, cells, labels, cell_spacing, image);
  int length = (int)error.size();
  PetscCallMPI(MPI_Bcast(&length, 1, MPI_INT, 0, comm));
  error.resize(length);
  PetscCallMPI(MPI_Bcast(error.data(), length, MPI_CHAR, 0, comm));
  PetscCheck(error.empty(), comm, PETSC_ERR_USER_INPUT, "%s", error.c_str());
  long long shape[3] = {cells[0], cells[1], cells[2]},
            voxels[3] = {image.voxels[0], image.voxels[1], image.voxels[2]};
  PetscCallMPI(MPI_Bcast(shape, 3, MPI_LONG_LONG, 0, comm));
  PetscCallMPI(MPI_Bcast(voxels, 3, MPI_LONG_LONG, 0, comm));
  PetscCallMPI(MPI_Bcast(&cell_spacing, 1, MPI_DOUBLE, 0, comm));
  double geometry[6] = {image.voxel_size[0], image.voxel_size[1], image.voxel_size[2],
                        image.origin[0],     image.origin[1],     image.origin[2]};
  PetscCallMPI(MPI_Bcast(geometry, 6, MPI_DOUBLE, 0, comm));
  char text[2][32] = {{0}, {0}};
  std::snprintf(text[0], sizeof(text[0]), "%s", image.format.c_str());
  std::snprintf(text[1], sizeof(text[1]), "%s", image.axes.c_str());
  PetscCallMPI(MPI_Bcast(text, sizeof(text), MPI_CHAR, 0, comm));
  int resampled = image.resampled;
  PetscCallMPI(MPI_Bcast(&resampled, 1, MPI_INT, 0, comm));
  image.format = text[0], image.axes = text[1], image.resampled = resampled;
  for (int d = 0; d < 3; ++d)
    image.voxels[d] = voxels[d], image.voxel_size[d] = geometry[d], image.origin[d] = geometry[3 + d];
  labels.resize((size_t)shape[0] * shape[1] * shape[2]);
  PetscCallMPI(MPI_Bcast(labels.data(), (int)labels.size(), MPI_UINT16_T, 0, comm));
  lattice = Lattice::Labeled({(GlobalId)shape[0], (GlobalId)shape[1], (GlobalId)shape[2]}, cell_spacing,
                             std::move(labels));
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
