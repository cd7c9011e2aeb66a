// Scene file checks with libyaml's event parser.
#include "io/scene_file.hpp"

#include <yaml.h>

#include <cstdio>
#include <set>
#include <vector>

namespace mss {

namespace {

constexpr int maximum_depth = 20;    ///< PETSc's YAML reader fails beyond about 25 levels
constexpr int maximum_options = 400; ///< PETSc's options database holds 512 options in all

struct Block {
  bool mapping = true;
  bool expect_key = true;
  std::set<std::string> keys;
};

std::string At(const std::string &file, const yaml_mark_t &mark) {
  return "scene file '" + file + "', line " + std::to_string(mark.line + 1) + ": ";
}

// One event of the file into the block stack; empty or the problem.
std::string Visit(const std::string &file, const yaml_event_t &event, std::vector<Block> &blocks,
                  int &options) {
  const auto value_done = [&]() {
    if (!blocks.empty() && blocks.back().mapping) blocks.back().expect_key = true;
  };
  switch (event.type) {
  case YAML_MAPPING_START_EVENT:
  case YAML_SEQUENCE_START_EVENT:
    if (!blocks.empty() && blocks.back().mapping && blocks.back().expect_key)
      return At(file, event.start_mark) + "a key must be a plain name, not a block";
    if ((int)blocks.size() >= maximum_depth)
      return At(file, event.start_mark) + "options nested deeper than " + std::to_string(maximum_depth) +
             " levels: flatten the file";
    blocks.push_back(Block{event.type == YAML_MAPPING_START_EVENT, true, {}});
    return "";
  case YAML_MAPPING_END_EVENT:
  case YAML_SEQUENCE_END_EVENT:
    blocks.pop_back();
    value_done();
    return "";
  case YAML_SCALAR_EVENT: {
    if (blocks.empty()) return At(file, event.start_mark) + "a scene is a block of key: value options";
    Block &block = blocks.back();
    const std::string text((const char *)event.data.scalar.value, event.data.scalar.length);
    if (block.mapping && block.expect_key) {
      if (!block.keys.insert(text).second)
        return At(file, event.start_mark) + "the key '" + text +
               "' appears twice in the same block (the later one would win): remove one";
      block.expect_key = false;
      return "";
    }
    if (++options > maximum_options)
      return At(file, event.start_mark) + "more than " + std::to_string(maximum_options) +
             " options: split the scene or give some on the command line";
    value_done();
    return "";
  }
  default:
    return "";
  }
}

} // namespace

std::string SceneFileProblem(const std::string &file) {
  std::FILE *stream = std::fopen(file.c_str(), "rb");
  if (!stream) return "cannot read the scene file '" + file + "': check the path";
  yaml_parser_t parser;
  yaml_parser_initialize(&parser);
  yaml_parser_set_input_file(&parser, stream);
  std::vector<Block> blocks;
  int options = 0;
  std::string problem;
  for (bool done = false; !done && problem.empty();) {
    yaml_event_t event;
    if (!yaml_parser_parse(&parser, &event)) {
      problem = At(file, parser.problem_mark) +
                "not valid YAML: " + (parser.problem ? parser.problem : "error") +
                " (scene files are indented with spaces, no tabs)";
      break;
    }
    problem = Visit(file, event, blocks, options);
    done = event.type == YAML_STREAM_END_EVENT;
    yaml_event_delete(&event);
  }
  yaml_parser_delete(&parser);
  std::fclose(stream);
  return problem;
}

} // namespace mss
