// DIR/history.csv: one row of named numbers per frame (time, volume, energies, face reactions
// and displacements, ...), written by rank 0. The columns are fixed by the first row.
#pragma once

#include "common/petsc_compat.hpp"

#include <string>
#include <vector>

namespace mss {

class HistoryFile {
public:
  /// Collective; nothing is written until the first row.
  PetscErrorCode Setup(MPI_Comm comm, const std::string &directory, const std::vector<std::string> &columns);
  /// Appends a row (one value per column; the header goes first). Collective.
  PetscErrorCode Append(const std::vector<double> &values);
  /// After a restart: keeps the header and the first `rows` rows, later rows are redone.
  PetscErrorCode ContinueAfter(size_t rows);
  bool IsSetUp() const { return comm_ != MPI_COMM_NULL; }

private:
  MPI_Comm comm_ = MPI_COMM_NULL;
  std::string path_, directory_;
  std::vector<std::string> columns_;
  size_t rows_ = 0;
};

} // namespace mss
