// Output directory checks and atomic small-file writes.
#include "io/output_directory.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>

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

namespace {

const char *lock_name = "/.mss-lock";

std::string HostName() {
  char host[256] = "";
  gethostname(host, sizeof(host) - 1);
  return host;
}

// Removes the temporary files (*.tmp) a killed run left in directory.
void RemoveTemporaries(const std::string &directory) {
  if (DIR *listing = opendir(directory.c_str())) {
    while (dirent *entry = readdir(listing)) {
      const std::string name = entry->d_name;
      if (name.size() > 4 && name.compare(name.size() - 4, 4, ".tmp") == 0)
        std::remove((directory + "/" + name).c_str());
    }
    closedir(listing);
  }
}

// A process that has ended but not been reaped yet.
bool IsZombie(long long pid) {
  std::FILE *file = std::fopen(("/proc/" + std::to_string(pid) + "/stat").c_str(), "r");
  if (!file) return false;
  char state = 0;
  const bool read = std::fscanf(file, "%*d (%*[^)]) %c", &state) == 1;
  std::fclose(file);
  return read && state == 'Z';
}

// Takes the directory's lock: empty on success, else why not.
std::string Lock(const std::string &directory) {
  const std::string path = directory + lock_name, mine = std::to_string(getpid()) + " " + HostName();
  for (int attempt = 0; attempt < 2; ++attempt) {
    const int descriptor = open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0644);
    if (descriptor >= 0) {
      const bool written = write(descriptor, mine.data(), mine.size()) == (ssize_t)mine.size();
      close(descriptor);
      if (!written) return "cannot write the lock '" + path + "'";
      RemoveTemporaries(directory);
      RemoveTemporaries(directory + "/frames");
      return "";
    }
    if (errno != EEXIST) return "cannot create the lock '" + path + "': " + std::strerror(errno);
    long long pid = 0;
    char host[256] = "";
    if (std::FILE *file = std::fopen(path.c_str(), "r")) {
      if (std::fscanf(file, "%lld %255s", &pid, host) < 1) pid = 0;
      std::fclose(file);
    }
    const bool alive = pid > 0 && kill((pid_t)pid, 0) == 0 && !IsZombie(pid);
    if (host == HostName() && !alive) { // stale: its run is gone
      std::remove(path.c_str());
      continue;
    }
    return "another mss run (pid " + std::to_string(pid) + " on " + (host[0] ? host : "an unknown host") +
           ") is writing into '" + directory +
           "': wait for it to end or choose another output_dir (if no such run " + "exists, remove '" + path +
           "')";
  }
  return "cannot take the lock '" + path + "'";
}

bool HoldsEarlierResults(const std::string &directory, std::string &name) {
  for (const char *result : {"summary.json", "final.h5", "frames.xdmf"})
    if (access((directory + "/" + result).c_str(), F_OK) == 0) {
      name = result;
      return true;
    }
  bool found = false;
  if (DIR *listing = opendir(directory.c_str())) {
    while (dirent *entry = readdir(listing)) {
      const std::string file = entry->d_name;
      if (file.rfind("checkpoint-", 0) == 0 && file.size() > 3 &&
          file.compare(file.size() - 3, 3, ".h5") == 0) {
        name = file;
        found = true;
        break;
      }
    }
    closedir(listing);
  }
  return found;
}

} // namespace

void ReleaseOutputDirectory(MPI_Comm comm, const std::string &directory, bool remove_if_empty) {
  PetscMPIInt rank = 0;
  MPI_Comm_rank(comm, &rank);
  if (rank != 0) return;
  std::remove((directory + lock_name).c_str());
  if (remove_if_empty) rmdir(directory.c_str()); // fails, as it should, unless the directory is empty
}

PetscErrorCode PrepareOutputDirectory(MPI_Comm comm, const std::string &directory, bool overwrite,
                                      bool *created) {
  PetscMPIInt rank;
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  std::string error;
  int made = 0;
  if (rank == 0) {
    made = access(directory.c_str(), F_OK) != 0;
    error = MakeDirectories(directory);
    if (error.empty()) {
      const std::string probe = directory + "/.mss-write-test";
      std::FILE *file = std::fopen(probe.c_str(), "w");
      if (!file)
        error = "cannot write in '" + directory + "': " + std::strerror(errno);
      else
        std::fclose(file), std::remove(probe.c_str());
    }
    std::string name;
    if (error.empty()) error = Lock(directory);
    if (error.empty() && !overwrite && HoldsEarlierResults(directory, name)) {
      error =
          "'" + directory + "/" + name +
          "' holds the results of an earlier run (checkpoints: its recovery points; mss restart continues "
          "from them): choose another output_dir or set -output_overwrite true";
      ReleaseOutputDirectory(MPI_COMM_SELF, directory);
    }
    if (!error.empty()) error = "output_dir: " + error;
  }
  int length = (int)error.size();
  PetscCallMPI(MPI_Bcast(&length, 1, MPI_INT, 0, comm));
  error.resize(length);
  PetscCallMPI(MPI_Bcast(error.data(), length, MPI_CHAR, 0, comm));
  PetscCallMPI(MPI_Bcast(&made, 1, MPI_INT, 0, comm));
  if (created) *created = made;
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
