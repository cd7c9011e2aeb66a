// Output directory checks and atomic small-file writes.
#include "io/output_directory.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sys/stat.h>
#include <unistd.h>

namespace mss {

static std::string MakeDirectories(const std::string &directory) {
  std::string path;
  for (size_t position = 0; position != std::string::npos;) {
    position = directory.find('/', position + 1);
    path = directory.substr(0, position);
    if (path.empty()) continue;
    struct stat info;
    if (stat(path.c_str(), &info) == 0) {
      if (!S_ISDIR(info.st_mode)) return "'" + path + "' exists and is not a directory";
      continue;
    }
    if (mkdir(path.c_str(), 0755) != 0 && errno != EEXIST)
      return "cannot create '" + path + "': " + std::strerror(errno);
  }
  return "";
}

PetscErrorCode PrepareOutputDirectory(MPI_Comm comm, const std::string &directory, bool overwrite) {
  PetscMPIInt rank;
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  std::string error;
  if (rank == 0) {
    error = MakeDirectories(directory);
    if (error.empty()) {
      const std::string probe = directory + "/.mss-write-test";
      std::FILE *file = std::fopen(probe.c_str(), "w");
      if (!file)
        error = "cannot write in '" + directory + "': " + std::strerror(errno);
      else
        std::fclose(file), std::remove(probe.c_str());
    }
    if (error.empty() && !overwrite)
      for (const char *name : {"summary.json", "final.h5", "frames.xdmf"})
        if (access((directory + "/" + name).c_str(), F_OK) == 0) {
          error = "'" + directory + "/" + name +
                  "' holds the results of an earlier run: choose another output_dir or set -output_overwrite "
                  "true";
          break;
        }
    if (!error.empty()) error = "output_dir: " + error;
  }
  int length = (int)error.size();
  PetscCallMPI(MPI_Bcast(&length, 1, MPI_INT, 0, comm));
  error.resize(length);
  PetscCallMPI(MPI_Bcast(error.data(), length, MPI_CHAR, 0, comm));
  PetscCheck(error.empty(), comm, PETSC_ERR_USER_INPUT, "%s", error.c_str());
  PetscFunctionReturn(PETSC_SUCCESS);
}

bool WriteFileAtomically(const std::string &directory, const std::string &name, const std::string &text) {
  const std::string final_path = directory + "/" + name, temporary = final_path + ".tmp";
  {
    std::ofstream stream(temporary, std::ios::trunc);
    if (!stream) return false;
    stream << text;
    stream.flush();
    if (!stream) return false;
  }
  return std::rename(temporary.c_str(), final_path.c_str()) == 0;
}

} // namespace mss
