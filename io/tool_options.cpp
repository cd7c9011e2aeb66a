// Scene options of the rigid tools: `tools NAME,...` and `tool_NAME_*` (shape, size, motion,
// friction, penalty stiffness), with one error naming the option for each bad value.
#include "common/options.hpp"
#include "io/scene.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <sstream>

namespace mss {

namespace {

struct ToolOptionReader {
  PetscOptionItems *PetscOptionsObject;
  MPI_Comm comm;
  std::string prefix; ///< "-tool_NAME_"

  std::string Name(const char *option) const { return prefix + option; }

  PetscErrorCode Real(const char *option, const char *help, double &value, bool *given = nullptr) const {
    PetscBool set;
    PetscFunctionBeginUser;
    const std::string name = Name(option);
    PetscCall(PetscOptionsReal(name.c_str(), help, nullptr, value, &value, &set));
    PetscCheck(!set || std::isfinite(value), comm, PETSC_ERR_USER_INPUT,
               "%s = %s is invalid: it must be finite", name.c_str() + 1, ValueText(value).c_str());
    if (given) *given = set;
    PetscFunctionReturn(PETSC_SUCCESS);
  }

  PetscErrorCode Vector(const char *option, const char *help, Eigen::Vector3d &vector, bool *given) const {
    PetscBool set;
    PetscFunctionBeginUser;
    const std::string name = Name(option);
    PetscCall(PetscOptionsHasName(nullptr, nullptr, name.c_str(), &set));
    PetscCall(ReadVectorOption(PetscOptionsObject, name.c_str(), help, vector));
    *given = set;
    PetscFunctionReturn(PETSC_SUCCESS);
  }

  // A unit vector (non-zero, then normalized).
  PetscErrorCode Direction(const char *option, const char *help, Eigen::Vector3d &vector) const {
    bool given;
    PetscFunctionBeginUser;
    PetscCall(Vector(option, help, vector, &given));
    PetscCheck(vector.norm() > 0, comm, PETSC_ERR_USER_INPUT, "%s must be a non-zero vector x,y,z",
               Name(option).c_str() + 1);
    vector.normalize();
    PetscFunctionReturn(PETSC_SUCCESS);
  }
};

// "t0 x y z; t1 x y z; ..." with increasing times.
PetscErrorCode ParsePath(MPI_Comm comm, const std::string &name, const std::string &text,
                         ToolMotion &motion) {
  PetscFunctionBeginUser;
  std::stringstream points(text);
  std::string point;
  while (std::getline(points, point, ';')) {
    if (point.find_first_not_of(" \t,") == std::string::npos) continue;
    std::replace(point.begin(), point.end(), ',', ' '); // "t,x,y,z" too
    std::istringstream values(point);
    double t;
    Eigen::Vector3d x;
    std::string rest;
    const bool read = (bool)(values >> t >> x[0] >> x[1] >> x[2]) && !(values >> rest);
    PetscCheck(
        read && std::isfinite(t) && x.allFinite(), comm, PETSC_ERR_USER_INPUT,
        "%s: '%s' is not a point 't x y z' or 't,x,y,z' (four finite numbers; points separated by ';')",
        name.c_str(), point.c_str());
    PetscCheck(motion.path_times.empty() || t > motion.path_times.back(), comm, PETSC_ERR_USER_INPUT,
               "%s: the times must increase (%s after %s)", name.c_str(), ValueText(t).c_str(),
               ValueText(motion.path_times.back()).c_str());
    motion.path_times.push_back(t);
    motion.path_points.push_back(x);
  }
  PetscCheck(!motion.path_times.empty(), comm, PETSC_ERR_USER_INPUT,
             "%s is empty: give points \"t0 x y z; t1 x y z; ...\"", name.c_str());
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode ReadShape(const ToolOptionReader &r, ToolShape &shape) {
  PetscFunctionBeginUser;
  PetscOptionItems *PetscOptionsObject = r.PetscOptionsObject;
  bool given;
  PetscCall(ReadEnumOption(PetscOptionsObject, r.Name("shape").c_str(), "sphere, capsule, box or plane",
                           tool_shape_values, shape.kind));
  const bool round = shape.kind == ToolShapeKind::sphere || shape.kind == ToolShapeKind::capsule;
  if (round) {
    PetscCall(r.Real("radius", "radius (m) of a sphere or capsule", shape.radius, &given));
    PetscCheck(given && shape.radius > 0, r.comm, PETSC_ERR_USER_INPUT,
               "%sradius is %s: a %s needs a radius > 0", r.prefix.c_str() + 1, given ? "invalid" : "missing",
               tool_shape_values[(int)shape.kind]);
  }
  if (shape.kind == ToolShapeKind::capsule) {
    PetscCall(r.Real("length", "length (m) of the capsule's axis segment", shape.length, &given));
    PetscCheck(given && shape.length >= 0, r.comm, PETSC_ERR_USER_INPUT,
               "%slength is %s: a capsule needs the length >= 0 of its axis segment", r.prefix.c_str() + 1,
               given ? "invalid" : "missing");
    PetscCall(r.Direction("axis", "capsule axis ax,ay,az", shape.axis));
  }
  if (shape.kind == ToolShapeKind::box) {
    PetscCall(r.Vector("half_extents", "box half extents a,b,c (m)", shape.half_extents, &given));
    PetscCheck(given && (shape.half_extents.array() > 0).all(), r.comm, PETSC_ERR_USER_INPUT,
               "%shalf_extents is %s: a box needs three half extents > 0", r.prefix.c_str() + 1,
               given ? "invalid" : "missing");
  }
  if (shape.kind == ToolShapeKind::plane)
    PetscCall(r.Direction("normal", "plane normal nx,ny,nz, out of the tool", shape.normal));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode ReadMotion(const ToolOptionReader &r, ProblemKind problem, ToolMotion &motion) {
  PetscFunctionBeginUser;
  PetscOptionItems *PetscOptionsObject = r.PetscOptionsObject;
  bool given[4] = {false, false, false, false}, position_given;
  PetscCall(
      r.Vector("position", "starting centre x,y,z (m); a point of a plane", motion.start, &position_given));
  PetscCall(r.Vector("velocity", "dynamic: constant velocity vx,vy,vz (m/s)", motion.velocity, &given[0]));
  PetscCall(r.Vector("displacement", "displacement dx,dy,dz (m) over the load steps (static) or the ramp",
                     motion.displacement, &given[1]));
  PetscCall(r.Real("ramp", "dynamic displacement: time (s) over which it grows linearly", motion.ramp));
  PetscCheck(motion.ramp >= 0, r.comm, PETSC_ERR_USER_INPUT, "%sramp must be >= 0", r.prefix.c_str() + 1);
  char text[PETSC_MAX_PATH_LEN * 4];
  PetscBool set;
  PetscCall(PetscOptionsString(r.Name("path").c_str(),
                               "dynamic: piecewise linear path \"t0 x y z; t1 x y z\"", nullptr, "", text,
                               sizeof(text), &set));
  given[2] = set;
  if (set) PetscCall(ParsePath(r.comm, r.Name("path").substr(1), text, motion));
  PetscCall(PetscOptionsString(r.Name("input").c_str(), "live target positions from this Unix socket path",
                               nullptr, "", text, sizeof(text), &set));
  given[3] = set;
  if (set) motion.input = text;
  PetscCall(r.Real("input_rate", "live input: samples per simulated second", motion.input_rate));
  PetscCheck(motion.input_rate > 0, r.comm, PETSC_ERR_USER_INPUT, "%sinput_rate must be > 0",
             r.prefix.c_str() + 1);
  PetscCall(ReadSwitchOption(PetscOptionsObject, r.Name("input_wait").c_str(),
                             "live input: wait for a target at every sample (false: use the latest)",
                             motion.input_wait));
  PetscCall(r.Real("input_timeout", "live input: wall seconds to wait for the client", motion.input_timeout));
  PetscCheck(motion.input_timeout > 0, r.comm, PETSC_ERR_USER_INPUT, "%sinput_timeout must be > 0",
             r.prefix.c_str() + 1);
  const int kinds = (int)given[0] + (int)given[1] + (int)given[2] + (int)given[3];
  PetscCheck(kinds <= 1, r.comm, PETSC_ERR_USER_INPUT,
             "%s has more than one motion: give one of velocity, displacement, path, input",
             r.prefix.c_str() + 1);
  const ToolMotionKind chosen[] = {ToolMotionKind::velocity, ToolMotionKind::displacement,
                                   ToolMotionKind::path, ToolMotionKind::input};
  for (int n = 0; n < 4; ++n)
    if (given[n]) motion.kind = chosen[n];
  if (motion.kind == ToolMotionKind::path) motion.start = motion.path_points.front();
  PetscCheck(position_given || motion.kind == ToolMotionKind::path, r.comm, PETSC_ERR_USER_INPUT,
             "%sposition is missing: give the tool's centre x,y,z", r.prefix.c_str() + 1);
  PetscCheck(!position_given || motion.kind != ToolMotionKind::path, r.comm, PETSC_ERR_USER_INPUT,
             "%sposition and %spath are both given: the path's first point is where the tool starts",
             r.prefix.c_str() + 1, r.prefix.c_str() + 1);
  PetscCheck(problem == ProblemKind::dynamic || motion.kind == ToolMotionKind::fixed ||
                 motion.kind == ToolMotionKind::displacement,
             r.comm, PETSC_ERR_USER_INPUT,
             "%s%s applies to dynamic problems: use %sdisplacement with problem static", r.prefix.c_str() + 1,
             ToolMotionName(motion.kind), r.prefix.c_str() + 1);
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode ReadTool(PetscOptionItems *PetscOptionsObject, MPI_Comm comm, ProblemKind problem,
                        ToolDescription &tool) {
  PetscFunctionBeginUser;
  const ToolOptionReader r{PetscOptionsObject, comm, "-tool_" + tool.name + "_"};
  PetscCall(ReadShape(r, tool.shape));
  PetscCall(ReadMotion(r, problem, tool.motion));
  PetscCall(r.Real("friction", "Coulomb friction coefficient mu >= 0", tool.friction));
  PetscCheck(tool.friction >= 0, comm, PETSC_ERR_USER_INPUT,
             "tool_%s_friction = %s is invalid: it must be >= 0", tool.name.c_str(),
             ValueText(tool.friction).c_str());
  PetscCall(ReadSwitchOption(PetscOptionsObject, r.Name("cuts").c_str(),
                             "a capsule's axis segment cuts the lattice along the faces it sweeps through",
                             tool.cuts));
  PetscCheck(!tool.cuts || tool.shape.kind == ToolShapeKind::capsule, comm, PETSC_ERR_USER_INPUT,
             "tool_%s_cuts needs tool_%s_shape capsule (its axis segment is the blade)", tool.name.c_str(),
             tool.name.c_str());
  PetscCheck(!tool.cuts || problem == ProblemKind::dynamic, comm, PETSC_ERR_USER_INPUT,
             "tool_%s_cuts applies to dynamic problems: set problem dynamic", tool.name.c_str());
  PetscCall(r.Real("stiffness", "penalty stiffness (N/m); default 10 E h / (1 - nu^2)", tool.stiffness));
  PetscCheck(tool.stiffness >= 0, comm, PETSC_ERR_USER_INPUT,
             "tool_%s_stiffness = %s is invalid: it must be > 0 (or 0 for the default)", tool.name.c_str(),
             ValueText(tool.stiffness).c_str());
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace

PetscErrorCode ReadToolOptions(PetscOptionItems *PetscOptionsObject, MPI_Comm comm, Scene &scene) {
  PetscFunctionBeginUser;
  std::vector<std::string> names;
  PetscCall(ReadNameListOption(PetscOptionsObject, comm, "-tools",
                               "names of the scene's rigid tools NAME,NAME", "tool", names));
  for (const std::string &name : names) {
    ToolDescription tool;
    tool.name = name;
    PetscCall(ReadTool(PetscOptionsObject, comm, scene.problem, tool));
    scene.tools.push_back(tool);
  }
  PetscCall(ReadSwitchOption(PetscOptionsObject, "-realtime",
                             "dynamic: pace simulated time to the wall clock and report the lag",
                             scene.realtime));
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
