// A file of the io layer that includes a header of the simulation layer above it: this must not
// compile (CTest layering.upward_include expects the preprocessor to reject the include).
#include "simulation/force_model.hpp"
