// Small yaml-cpp helpers shared by the parts that read YAML configs (trial protocol, pick
// execution, declutter): load a file or string and read optional keys, throwing the caller's
// error type with one message format, "<prefix> <where>: <what>", e.g.
// "trial protocol config/x.yaml: bad value for 'time_step': ...".
#pragma once

#include <string>

#include <yaml-cpp/yaml.h>

namespace graspldm_ros::core::yaml {

/// Throws Error(prefix + " " + where + ": " + what).
template <typename Error>
[[noreturn]] void fail(const std::string& prefix, const std::string& where, const std::string& what) {
  throw Error(prefix + " " + where + ": " + what);
}

/// `out = node[key]` when the key is present (absent: `out` keeps its default); a value of the
/// wrong type throws Error naming the key.
template <typename Error, typename T>
void readOptional(const YAML::Node& node, const char* key, T& out, const std::string& prefix,
                  const std::string& where) {
  const YAML::Node v = node[key];
  if (!v) return;
  try {
    out = v.as<T>();
  } catch (const YAML::Exception& e) {
    fail<Error>(prefix, where, std::string("bad value for '") + key + "': " + e.what());
  }
}

/// YAML::LoadFile with parse errors turned into Error naming the file.
template <typename Error>
YAML::Node loadFile(const std::string& path, const std::string& prefix) {
  try {
    return YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    fail<Error>(prefix, path, e.what());
  }
}

/// YAML::Load of a string; errors name it "(string)".
template <typename Error>
YAML::Node loadString(const std::string& yaml, const std::string& prefix) {
  try {
    return YAML::Load(yaml);
  } catch (const YAML::Exception& e) {
    fail<Error>(prefix, "(string)", e.what());
  }
}

}  // namespace graspldm_ros::core::yaml
