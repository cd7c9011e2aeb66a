// The six faces of the lattice's bounding box and what a boundary condition does on each: the
// vocabulary of boundary conditions shared by the scene reader, the solvers and the output.
#pragma once

#include <Eigen/Dense>

namespace mss {

/// The six faces of the bounding box, in this order.
enum Face { face_x0 = 0, face_x1, face_y0, face_y1, face_z0, face_z1, face_count };
const char *FaceName(int face);
/// Axis normal to a face (0, 1, 2) and whether it is the high side.
inline int FaceAxis(int face) {
  return face / 2;
}
inline bool FaceIsHigh(int face) {
  return face % 2 == 1;
}

/// What a face does. free: nothing; fixed: u = 0; roller: normal displacement prescribed,
/// tangential motion free; plate: the whole displacement vector prescribed.
enum class FaceKind { free, fixed, roller, plate };
const char *FaceKindName(FaceKind kind);

struct FaceCondition {
  FaceKind kind = FaceKind::free;
  Eigen::Vector3d displacement = Eigen::Vector3d::Zero(); ///< prescribed displacement (metres)
  double ramp = 0; ///< seconds (dynamic) over which the displacement grows from 0; 0: at once
};

} // namespace mss
