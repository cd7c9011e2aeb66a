// Explicit stable time step: an upper bound of the largest eigenvalue of M^-1 K by the element
// eigenvalue inequality, lambda_max(K, M) <= max_e lambda_max(K_e, M_e), evaluated on the rest
// element (every element is identical at rest), so it costs one 24x24 eigenproblem whatever
// the lattice size and needs no global matrix.
#pragma once

#include "model/material.hpp"

#include <string>
#include <vector>

namespace mss {

/// Largest angular frequency bound omega_max = sqrt(max lambda(H_e, M_e)) of the rest element;
/// with_volume false leaves the volume correction's stiffness out (the springs' own bound, for a
/// method that treats the volume term implicitly) but keeps, for a cell pressure of magnitude
/// pressure, its geometric part pressure d2V, which such a method still treats explicitly.
double MaximumAngularFrequency(const ElementConstants &constants, bool with_volume = true,
                               double pressure = 0);

/// The largest of the materials' bounds (each element has its own material's constants, so the
/// element inequality takes the stiffest).
double MaximumAngularFrequency(const std::vector<ElementConstants> &materials, bool with_volume = true,
                               double pressure = 0);

/// Stability bound, in units of 1/omega_max, of an explicit TS type on the imaginary axis
/// (undamped oscillation): 2 for symplectic Euler and velocity Verlet, sqrt(3) for 3rd-order RK, 2 sqrt(2)
/// for RK4. Returns 0 for methods that are not stable there (forward Euler, RK2), which then need damping or
/// -force_dt.
double ExplicitStabilityBound(const std::string &ts_type, const std::string &subtype);

} // namespace mss
