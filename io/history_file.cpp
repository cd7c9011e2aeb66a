// history.csv writing.
#include "io/history_file.hpp"

#include "io/output_directory.hpp"

#include <cstdio>

namespace mss {

PetscErrorCode HistoryFile::Setup(MPI_Comm comm, const std::string &directory,
                                  const std::vector<std::string> &columns) {
  PetscFunctionBeginUser;
  comm_ = comm;
  directory_ = directory;
  path_ = directory + "/history.csv";
  columns_ = columns;
  rows_ = 0;
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode HistoryFile::Append(const std::vector<double> &values) {
  PetscMPIInt rank;
  PetscFunctionBeginUser;
  PetscCheck(values.size() == columns_.size(), comm_, PETSC_ERR_PLIB,
             "history row of %d values for %d columns", (int)values.size(), (int)columns_.size());
  PetscCallMPI(MPI_Comm_rank(comm_, &rank));
  if (rank == 0) {
    std::FILE *file = std::fopen(path_.c_str(), rows_ == 0 ? "w" : "a");
    if (file) {
      if (rows_ == 0)
        for (size_t c = 0; c < columns_.size(); ++c)
          std::fprintf(file, "%s%s", c ? "," : "", columns_[c].c_str());
      if (rows_ == 0) std::fprintf(file, "\n");
      for (size_t c = 0; c < values.size(); ++c)
        std::fprintf(file, "%s%.17g", c ? "," : "", values[c]);
      std::fprintf(file, "\n");
      std::fclose(file);
    }
  }
  ++rows_;
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode HistoryFile::ContinueAfter(size_t rows) {
  PetscMPIInt rank;
  PetscFunctionBeginUser;
  rows_ = rows;
  PetscCallMPI(MPI_Comm_rank(comm_, &rank));
  if (rank == 0) { // keep the header and one row per frame already written
    std::FILE *file = std::fopen(path_.c_str(), "r");
    std::string kept;
    if (file) {
      char line[1 << 14];
      size_t read = 0;
      while (read <= rows && std::fgets(line, sizeof(line), file))
        kept += line, ++read;
      std::fclose(file);
    }
    if (!kept.empty()) WriteFileAtomically(directory_, "history.csv", kept);
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
