// Names of the faces and face conditions.
#include "lattice/faces.hpp"

namespace mss {

const char *FaceName(int face) {
  static const char *names[face_count] = {"x0", "x1", "y0", "y1", "z0", "z1"};
  return names[face];
}

const char *FaceKindName(FaceKind kind) {
  static const char *names[] = {"free", "fixed", "roller", "plate"};
  return names[(int)kind];
}

} // namespace mss
