// Per-label materials: material_label_L_E, _nu, _density, _A, _volume_correction (see scene.hpp).
#include "io/scene.hpp"

#include "common/options.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <set>

namespace mss {

namespace {

constexpr const char *label_prefix = "-material_label_";

/// The labels L of the options -material_label_L_... in the database, increasing.
PetscErrorCode LabelsWithOptions(MPI_Comm comm, std::set<long> &labels) {
  char *all = nullptr;
  PetscFunctionBeginUser;
  PetscCall(PetscOptionsGetAll(nullptr, &all));
  const size_t prefix = std::strlen(label_prefix);
  for (const char *p = std::strstr(all, label_prefix); p; p = std::strstr(p + 1, label_prefix)) {
    if (p != all && p[-1] != ' ') continue; // a value that happens to hold the text
    char *end = nullptr;
    const long label = std::strtol(p + prefix, &end, 10);
    const int name_length = (int)std::strcspn(p + 1, " ");
    PetscCheck(end != p + prefix && *end == '_' && label >= 1 && label <= 65535, comm, PETSC_ERR_USER_INPUT,
               "option %.*s: the label must be a whole number from 1 to 65535, as in material_label_2_E",
               std::min(name_length, 80), p + 1);
    labels.insert(label);
  }
  PetscCall(PetscFree(all));
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace

PetscErrorCode ReadLabelMaterialOptions(PetscOptionItems *PetscOptionsObject, MPI_Comm comm, Scene &scene) {
  std::set<long> labels;
  PetscFunctionBeginUser;
  PetscCall(LabelsWithOptions(comm, labels));
  scene.label_materials.clear();
  for (const long label : labels) {
    Scene::LabelMaterial entry;
    entry.label = (CellLabel)label;
    Material &material = entry.material;
    material = scene.material;
    char name[96];
    auto option = [&](const char *key) {
      std::snprintf(name, sizeof(name), "%s%ld_%s", label_prefix, label, key);
      return name;
    };
    PetscCall(PetscOptionsReal(option("E"), "Young's modulus of the label's cells (Pa)", nullptr,
                               material.young_modulus, &material.young_modulus, nullptr));
    PetscCall(PetscOptionsReal(option("nu"), "Poisson's ratio of the label's cells", nullptr,
                               material.poisson_ratio, &material.poisson_ratio, nullptr));
    PetscCall(PetscOptionsReal(option("density"), "density of the label's cells (kg/m^3)", nullptr,
                               material.density, &material.density, nullptr));
    PetscCall(PetscOptionsReal(option("A"), "stiffness ratio A of the label's cells", nullptr,
                               material.stiffness_ratio, &material.stiffness_ratio, nullptr));
    PetscCall(ReadSwitchOption(PetscOptionsObject, option("volume_correction"),
                               "volume correction of the label's cells", material.volume_correction));
    const std::string error = ValidateMaterial(material);
    PetscCheck(error.empty(), comm, PETSC_ERR_USER_INPUT, "label %ld (material_label_%ld_*): %s", label,
               label, error.c_str());
    scene.label_materials.push_back(entry);
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode ResolveLabelMaterials(MPI_Comm comm, const Scene &scene, const Lattice &lattice,
                                     std::vector<Material> &materials) {
  PetscMPIInt rank;
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  const std::vector<CellLabel> &present = lattice.Labels();
  materials.assign(present.size(), scene.material);
  const bool own = !scene.label_materials.empty();
  for (size_t n = 0; n < present.size(); ++n) {
    const auto found =
        std::find_if(scene.label_materials.begin(), scene.label_materials.end(),
                     [&](const Scene::LabelMaterial &entry) { return entry.label == present[n]; });
    PetscCheck(!own || found != scene.label_materials.end(), comm, PETSC_ERR_USER_INPUT,
               "label %d is in the lattice (%lld cells) but has no material: give material_label_%d_E (and "
               "_nu, _density as needed; the values not given are material_*'s)",
               (int)present[n], (long long)lattice.LabelCellCounts()[n], (int)present[n]);
    if (found != scene.label_materials.end()) materials[n] = found->material;
  }
  for (const Scene::LabelMaterial &entry : scene.label_materials)
    if (!std::binary_search(present.begin(), present.end(), entry.label) && rank == 0)
      std::fprintf(stderr,
                   "mss: warning: material_label_%d_* is given but no cell of the lattice has label %d\n",
                   (int)entry.label, (int)entry.label);
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
