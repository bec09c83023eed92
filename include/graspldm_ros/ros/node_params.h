// Strict reading of a node's private (~) parameters: a parameter of the wrong type, or one the
// node does not know (a typo), is an error at start-up that names it, instead of a silent
// fallback to the default.
//
//   graspldm_ros::params::ParamReader params(pnh);
//   params.get("threads", threads);          // optional: keeps `threads` when ~threads is unset
//   params.require("model", model_dir);      // must be set
//   params.rejectUnknown();                  // after every get: ~thread (typo) → ParamError
//
// The whole ~ namespace is fetched once, so the checks run on a plain XmlRpc value and are
// unit-tested without a ROS master.
#pragma once

#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <ros/node_handle.h>
#include <xmlrpcpp/XmlRpcValue.h>

namespace graspldm_ros::params {

/// A parameter that is missing, of the wrong type or unknown; the message names it.
class ParamError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class ParamReader {
 public:
  /// Everything under pnh's namespace (an empty struct when nothing is set).
  explicit ParamReader(const ros::NodeHandle& pnh);
  /// `values`: the namespace's parameters as one struct; `ns` names it in messages ("/generator").
  ParamReader(XmlRpc::XmlRpcValue values, std::string ns);

  /// ~name (may hold '/' for nested keys) into `value` when it is set; keeps `value` otherwise.
  /// Returns whether it was set. Throws ParamError for a value of another type: an int is
  /// accepted for a double, nothing else is converted (use_critic: "no" is an error, not true).
  bool get(const std::string& name, bool& value);
  bool get(const std::string& name, int& value);
  bool get(const std::string& name, double& value);
  bool get(const std::string& name, std::string& value);
  bool get(const std::string& name, std::vector<std::string>& value);
  bool get(const std::string& name, std::vector<double>& value);
  /// The raw value (for structured parameters the caller parses itself); marks it known.
  bool get(const std::string& name, XmlRpc::XmlRpcValue& value);

  /// NodeHandle::param's shape: `value = fallback`, then get.
  template <typename T, typename D>
  void param(const std::string& name, T& value, const D& fallback) {
    value = fallback;
    get(name, value);
  }
  template <typename T>
  T param(const std::string& name, const T& fallback) {
    T value = fallback;
    get(name, value);
    return value;
  }

  /// As get, but a missing parameter throws ParamError with `what` (what the value means).
  template <typename T>
  void require(const std::string& name, T& value, const std::string& what) {
    if (!get(name, value)) throw ParamError(full(name) + " is not set (" + what + ")");
  }

  /// Declares parameters the node accepts but reads elsewhere (or only conditionally).
  void allow(const std::vector<std::string>& names);

  /// Throws ParamError listing every parameter under the namespace that no get / allow named,
  /// with the known names, e.g. "unknown parameter /generator/num_grasp (known: ...)". With
  /// ~allow_unknown_parameters: true it only returns the names, for a warning.
  std::vector<std::string> rejectUnknown();

  const std::string& ns() const { return ns_; }

 private:
  const XmlRpc::XmlRpcValue* find(const std::string& name);
  std::string full(const std::string& name) const;
  [[noreturn]] void wrongType(const std::string& name, const char* expected,
                              const XmlRpc::XmlRpcValue& got) const;
  void collect(const XmlRpc::XmlRpcValue& node, const std::string& prefix,
               std::vector<std::string>& out) const;

  XmlRpc::XmlRpcValue values_;
  std::string ns_;
  std::set<std::string> known_;
};

}  // namespace graspldm_ros::params
