// Topology of one cubic (hexahedral) element of the lattice: the numbering of its 8 corner
// particles, its 28 springs and the sides of each corner along each axis. Pure data, no MPI.
#pragma once

#include "model/simd_namespace.hpp"

#include <array>

namespace mss {
inline namespace MSS_SIMD_NAMESPACE {

/// Number of corner particles of a cubic element; corner a = i + 2 j + 4 k with i, j, k in {0, 1}.
constexpr int corner_count = 8;
/// Number of springs of a cubic element: 12 edges, 12 face diagonals, 4 inner diagonals.
constexpr int element_spring_count = 28;

/// The three kinds of springs. Their rest lengths are l, l sqrt(2), l sqrt(3).
enum class SpringKind { edge = 0, face_diagonal = 1, inner_diagonal = 2 };

struct ElementSpring {
  int first;
  int second;
  SpringKind kind;
};

/// All springs of one element, listed by kind.
constexpr std::array<ElementSpring, element_spring_count> element_springs = {{
    // edges along i
    {0, 1, SpringKind::edge},
    {2, 3, SpringKind::edge},
    {4, 5, SpringKind::edge},
    {6, 7, SpringKind::edge},
    // edges along j
    {0, 2, SpringKind::edge},
    {1, 3, SpringKind::edge},
    {4, 6, SpringKind::edge},
    {5, 7, SpringKind::edge},
    // edges along k
    {0, 4, SpringKind::edge},
    {1, 5, SpringKind::edge},
    {2, 6, SpringKind::edge},
    {3, 7, SpringKind::edge},
    // face diagonals: faces k = 0, k = 1, j = 0, j = 1, i = 0, i = 1
    {0, 3, SpringKind::face_diagonal},
    {1, 2, SpringKind::face_diagonal},
    {4, 7, SpringKind::face_diagonal},
    {5, 6, SpringKind::face_diagonal},
    {0, 5, SpringKind::face_diagonal},
    {1, 4, SpringKind::face_diagonal},
    {2, 7, SpringKind::face_diagonal},
    {3, 6, SpringKind::face_diagonal},
    {0, 6, SpringKind::face_diagonal},
    {2, 4, SpringKind::face_diagonal},
    {1, 7, SpringKind::face_diagonal},
    {3, 5, SpringKind::face_diagonal},
    // inner diagonals
    {0, 7, SpringKind::inner_diagonal},
    {1, 6, SpringKind::inner_diagonal},
    {2, 5, SpringKind::inner_diagonal},
    {3, 4, SpringKind::inner_diagonal},
}};

/// Lattice offset (0 or 1) of corner a along axis (0 = i, 1 = j, 2 = k).
constexpr int CornerOffset(int corner, int axis) {
  return (corner >> axis) & 1;
}

/// Side of corner a along axis: -1 on the low side, +1 on the high side.
constexpr double CornerSide(int corner, int axis) {
  return CornerOffset(corner, axis) ? 1.0 : -1.0;
}

/// Whether cell offset `direction` (-1 or +1 along each axis, 0 for none) shares spring s: every
/// axis on which both corners of s lie on the same side is an axis along which the neighbour on
/// that side also contains s. Returns the neighbour's offset along `axis` (0 when the spring spans
/// the axis, else -1 or +1).
constexpr int SharingDirection(const ElementSpring &spring, int axis) {
  const int first = CornerOffset(spring.first, axis), second = CornerOffset(spring.second, axis);
  return first != second ? 0 : (first ? 1 : -1);
}

/// Whether an interior cell (all 26 neighbours exist) owns spring s, i.e. is the lowest-id cell
/// among those sharing it: true when every sharing neighbour lies on the high side (+1).
constexpr bool OwnedByInteriorCell(const ElementSpring &spring) {
  for (int axis = 0; axis < 3; ++axis)
    if (SharingDirection(spring, axis) < 0) return false;
  return true;
}

/// The axes (bit 0 = i, 1 = j, 2 = k) along which spring s is shared with a neighbour on the low
/// side. A cell owns such a spring only where that neighbour is missing: the springs a cell can
/// own are those whose low axes are among the axes on which it lacks a low neighbour (its low
/// faces). None for the springs an interior cell owns.
constexpr unsigned LowAxes(const ElementSpring &spring) {
  unsigned axes = 0;
  for (int axis = 0; axis < 3; ++axis)
    if (SharingDirection(spring, axis) < 0) axes |= 1u << axis;
  return axes;
}

/// Whether a cell whose low faces (as LowAxes) are `low_faces` can own spring s.
constexpr bool OwnableWithLowFaces(const ElementSpring &spring, unsigned low_faces) {
  return (LowAxes(spring) & ~low_faces) == 0;
}

/// Springs owned by an interior cell: 3 edges, 6 face diagonals, 4 inner diagonals. Together they
/// cover every spring of the bulk lattice exactly once (13 per particle).
constexpr int interior_spring_count = 13;
constexpr std::array<int, interior_spring_count> InteriorSprings() {
  std::array<int, interior_spring_count> springs{};
  int count = 0;
  for (int s = 0; s < element_spring_count; ++s)
    if (OwnedByInteriorCell(element_springs[s])) springs[count++] = s;
  return springs;
}
constexpr std::array<int, interior_spring_count> interior_springs = InteriorSprings();

} // namespace MSS_SIMD_NAMESPACE
} // namespace mss
