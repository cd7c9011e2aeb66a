// Scene options of the topology changes: resections (`removes NAME,...`, `remove_NAME_*`) and
// tearing (`material_tear_strain`); cutting tools are `tool_NAME_cuts` (io/tool_options.cpp).
#include "common/options.hpp"
#include "io/scene.hpp"

#include <cctype>
#include <cmath>

namespace mss {

namespace {

enum class RemovalShapeKind { sphere, box };
const char *const removal_shape_values[] = {"sphere", "box", "RemovalShapeKind", "", nullptr};

PetscErrorCode ReadRemoval(PetscOptionItems *PetscOptionsObject, MPI_Comm comm, ProblemKind problem,
                           Scene::Removal &removal) {
  PetscFunctionBeginUser;
  const std::string prefix = "-remove_" + removal.name + "_";
  const char *name = prefix.c_str() + 1;
  PetscBool given;
  PetscCall(PetscOptionsReal((prefix + "time").c_str(),
                             "simulated time (s) at which the cells are removed (static: the load fraction)",
                             nullptr, removal.time, &removal.time, &given));
  PetscCheck(given, comm, PETSC_ERR_USER_INPUT, "%stime is missing: give the time (s) of the removal", name);
  PetscCheck(std::isfinite(removal.time) && removal.time >= 0, comm, PETSC_ERR_USER_INPUT,
             "%stime = %s is invalid: it must be a finite time >= 0 (s)", name,
             ValueText(removal.time).c_str());
  PetscCheck(problem == ProblemKind::dynamic || removal.time <= 1, comm, PETSC_ERR_USER_INPUT,
             "%stime = %s is invalid for problem static: it is the load fraction after whose load step the "
             "cells are removed, from 0 to 1",
             name, ValueText(removal.time).c_str());
  RemovalShapeKind kind = RemovalShapeKind::sphere;
  PetscCall(ReadEnumOption(PetscOptionsObject, (prefix + "shape").c_str(), "sphere or box",
                           removal_shape_values, kind));
  PetscCall(PetscOptionsHasName(nullptr, nullptr, (prefix + "position").c_str(), &given));
  PetscCheck(given, comm, PETSC_ERR_USER_INPUT, "%sposition is missing: give the region's centre x,y,z (m)",
             name);
  PetscCall(ReadVectorOption(PetscOptionsObject, (prefix + "position").c_str(), "centre x,y,z (m)",
                             removal.center));
  PetscCheck(removal.center.allFinite(), comm, PETSC_ERR_USER_INPUT, "%sposition must be finite", name);
  if (kind == RemovalShapeKind::sphere) {
    removal.region.kind = ToolShapeKind::sphere;
    PetscCall(PetscOptionsReal((prefix + "radius").c_str(), "sphere radius (m)", nullptr,
                               removal.region.radius, &removal.region.radius, &given));
    PetscCheck(given && std::isfinite(removal.region.radius) && removal.region.radius > 0, comm,
               PETSC_ERR_USER_INPUT, "%sradius is %s: a sphere needs a radius > 0 (m)", name,
               given ? "invalid" : "missing");
  } else {
    removal.region.kind = ToolShapeKind::box;
    PetscCall(PetscOptionsHasName(nullptr, nullptr, (prefix + "half_extents").c_str(), &given));
    PetscCall(ReadVectorOption(PetscOptionsObject, (prefix + "half_extents").c_str(),
                               "half extents a,b,c (m)", removal.region.half_extents));
    PetscCheck(given && removal.region.half_extents.allFinite() &&
                   (removal.region.half_extents.array() > 0).all(),
               comm, PETSC_ERR_USER_INPUT, "%shalf_extents is %s: a box needs three half extents > 0 (m)",
               name, given ? "invalid" : "missing");
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace

bool Scene::ChangesTopology() const {
  bool cutting = false;
  for (const ToolDescription &tool : tools)
    cutting = cutting || tool.cuts;
  return cutting || !removals.empty() || tear_strain > 0;
}

PetscErrorCode ReadTopologyOptions(PetscOptionItems *PetscOptionsObject, MPI_Comm comm, Scene &scene) {
  PetscFunctionBeginUser;
  std::vector<std::string> names;
  PetscCall(ReadNameListOption(PetscOptionsObject, comm, "-removes",
                               "names of the scene's resections NAME,NAME", "removal", names));
  for (const std::string &name : names) {
    Scene::Removal removal;
    removal.name = name;
    PetscCall(ReadRemoval(PetscOptionsObject, comm, scene.problem, removal));
    scene.removals.push_back(removal);
  }
  PetscBool given;
  PetscCall(PetscOptionsReal("-material_tear_strain",
                             "faces separate where the strain across them exceeds this (0: no tearing)",
                             nullptr, scene.tear_strain, &scene.tear_strain, &given));
  PetscCheck(!given || (std::isfinite(scene.tear_strain) && scene.tear_strain > 0), comm,
             PETSC_ERR_USER_INPUT, "material_tear_strain = %s is invalid: it must be a strain > 0 (e.g. 0.3)",
             ValueText(scene.tear_strain).c_str());
  PetscCall(ReadSwitchOption(PetscOptionsObject, "-topology_in_place",
                             "apply separations (cuts, tears) in place where the run allows it, instead of "
                             "setting the system up anew",
                             scene.topology_in_place));
  // the cell multigrid's coarse lattice has one particle per lattice point
  PetscCheck(!scene.ChangesTopology() || scene.linear_solver != LinearSolverKind::cell_multigrid, comm,
             PETSC_ERR_USER_INPUT,
             "linear_solver cell_multigrid does not apply to a scene whose topology changes (cuts, tearing, "
             "resection): use linear_solver gamg or direct");
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
