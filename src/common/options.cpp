// The option readers shared by every component.
#include "common/options.hpp"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>

namespace mss {

std::string ValueText(double value) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.6g", value);
  return text;
}

PetscErrorCode ReadSwitchOption(PetscOptionItems *PetscOptionsObject, const char *name, const char *help,
                                bool &value) {
  char text[64] = "";
  PetscBool given, result = value ? PETSC_TRUE : PETSC_FALSE;
  PetscFunctionBeginUser;
  PetscCall(PetscOptionsGetString(PetscOptionsObject->options, PetscOptionsObject->prefix, name, text,
                                  sizeof(text), &given));
  if (given && text[0]) {
    const bool yes = !strcasecmp(text, "true") || !std::strcmp(text, "1") || !strcasecmp(text, "yes");
    const bool no = !strcasecmp(text, "false") || !std::strcmp(text, "0") || !strcasecmp(text, "no");
    PetscCheck(yes || no, PetscOptionsObject->comm, PETSC_ERR_USER_INPUT, "%s %s: give true or false",
               name + 1, text);
  }
  PetscCall(PetscOptionsBool(name, help, nullptr, result, &result, nullptr));
  value = result;
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode ReadVectorOption(PetscOptionItems *PetscOptionsObject, const char *name, const char *help,
                                Eigen::Vector3d &vector) {
  PetscReal values[3] = {vector.x(), vector.y(), vector.z()};
  PetscInt count = 3;
  PetscBool given;
  PetscFunctionBeginUser;
  PetscCall(PetscOptionsRealArray(name, help, nullptr, values, &count, &given));
  PetscCheck(!given || count == 3, PetscOptionsObject->comm, PETSC_ERR_USER_INPUT,
             "%s needs three comma-separated numbers x,y,z (got %d)", name + 1, (int)count);
  for (int d = 0; d < 3; ++d)
    PetscCheck(std::isfinite(values[d]), PetscOptionsObject->comm, PETSC_ERR_USER_INPUT, "%s must be finite",
               name + 1);
  vector = Eigen::Vector3d(values[0], values[1], values[2]);
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode ReadEnumOption(PetscOptionItems *PetscOptionsObject, const char *name, const char *help,
                              const char *const *values, PetscEnum &value) {
  PetscFunctionBeginUser;
  PetscCall(PetscOptionsEnum(name, help, nullptr, values, value, &value, nullptr));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode ReadNameListOption(PetscOptionItems *PetscOptionsObject, MPI_Comm comm, const char *list,
                                  const char *help, const char *item, std::vector<std::string> &names) {
  PetscFunctionBeginUser;
  char *given_names[16];
  PetscInt count = 16;
  PetscBool given;
  PetscCall(PetscOptionsStringArray(list, help, nullptr, given_names, &count, &given));
  names.clear();
  PetscCheck(!given || count <= 15, comm, PETSC_ERR_USER_INPUT, "%s lists more than 15 names", list + 1);
  for (PetscInt n = 0; given && n < count; ++n) {
    const std::string name = given_names[n];
    PetscCall(PetscFree(given_names[n]));
    bool valid = !name.empty();
    for (char c : name)
      valid = valid && (std::islower((unsigned char)c) || std::isdigit((unsigned char)c) || c == '_');
    PetscCheck(valid, comm, PETSC_ERR_USER_INPUT,
               "%s: '%s' is not a %s name: use lower-case letters, digits and '_'", list + 1, name.c_str(),
               item);
    for (const std::string &other : names)
      PetscCheck(other != name, comm, PETSC_ERR_USER_INPUT, "%s names '%s' twice", list + 1, name.c_str());
    names.push_back(name);
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

std::string QuoteOptionValues(const std::string &options) {
  std::istringstream words(options);
  std::string word, quoted, value;
  auto flush = [&]() {
    if (value.empty()) return;
    quoted += value.find(' ') == std::string::npos ? " " + value : " \"" + value + "\"";
    value.clear();
  };
  while (words >> word) {
    const bool name =
        word.size() > 1 && word[0] == '-' && (std::isalpha((unsigned char)word[1]) || word[1] == '_');
    if (name) {
      flush();
      quoted += (quoted.empty() ? "" : " ") + word;
    } else
      value += (value.empty() ? "" : " ") + word;
  }
  flush();
  return quoted;
}

} // namespace mss
