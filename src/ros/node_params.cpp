#include "graspldm_ros/ros/node_params.h"

#include <sstream>
#include <utility>

namespace graspldm_ros::params {

namespace {

const char* typeName(const XmlRpc::XmlRpcValue& v) {
  switch (v.getType()) {
    case XmlRpc::XmlRpcValue::TypeBoolean:
      return "a bool";
    case XmlRpc::XmlRpcValue::TypeInt:
      return "an int";
    case XmlRpc::XmlRpcValue::TypeDouble:
      return "a double";
    case XmlRpc::XmlRpcValue::TypeString:
      return "a string";
    case XmlRpc::XmlRpcValue::TypeArray:
      return "a list";
    case XmlRpc::XmlRpcValue::TypeStruct:
      return "a map";
    default:
      return "another type";
  }
}

}  // namespace

ParamReader::ParamReader(const ros::NodeHandle& pnh) : ns_(pnh.getNamespace()) {
  // getParam of the namespace itself returns every parameter below it as one struct.
  if (!pnh.getParam(ns_, values_) || values_.getType() != XmlRpc::XmlRpcValue::TypeStruct) {
    values_ = XmlRpc::XmlRpcValue();
    values_.begin();  // an empty struct
  }
}

ParamReader::ParamReader(XmlRpc::XmlRpcValue values, std::string ns)
    : values_(std::move(values)), ns_(std::move(ns)) {}

std::string ParamReader::full(const std::string& name) const {
  return (ns_.empty() || ns_.back() == '/' ? ns_ : ns_ + "/") + name;
}

const XmlRpc::XmlRpcValue* ParamReader::find(const std::string& name) {
  known_.insert(name);
  const XmlRpc::XmlRpcValue* node = &values_;
  std::size_t start = 0;
  while (true) {
    const std::size_t slash = name.find('/', start);
    const std::string key = name.substr(start, slash == std::string::npos ? slash : slash - start);
    if (node->getType() != XmlRpc::XmlRpcValue::TypeStruct || !node->hasMember(key)) return nullptr;
    node = &(*const_cast<XmlRpc::XmlRpcValue*>(node))[key];
    if (slash == std::string::npos) return node;
    start = slash + 1;
  }
}

void ParamReader::wrongType(const std::string& name, const char* expected,
                            const XmlRpc::XmlRpcValue& got) const {
  std::string shown = got.toXml();
  if (got.getType() == XmlRpc::XmlRpcValue::TypeString) {
    shown = "'" + static_cast<std::string>(const_cast<XmlRpc::XmlRpcValue&>(got)) + "'";
  } else if (got.getType() == XmlRpc::XmlRpcValue::TypeBoolean) {
    shown = static_cast<bool>(const_cast<XmlRpc::XmlRpcValue&>(got)) ? "true" : "false";
  } else if (got.getType() == XmlRpc::XmlRpcValue::TypeInt) {
    shown = std::to_string(static_cast<int>(const_cast<XmlRpc::XmlRpcValue&>(got)));
  } else if (got.getType() == XmlRpc::XmlRpcValue::TypeDouble) {
    std::ostringstream s;
    s << static_cast<double>(const_cast<XmlRpc::XmlRpcValue&>(got));
    shown = s.str();
  }
  if (shown.size() > 60) shown = shown.substr(0, 57) + "...";
  throw ParamError("parameter " + full(name) + " must be " + expected + ", got " + typeName(got) +
                   " (" + shown + ")");
}

bool ParamReader::get(const std::string& name, bool& value) {
  const XmlRpc::XmlRpcValue* v = find(name);
  if (!v) return false;
  if (v->getType() != XmlRpc::XmlRpcValue::TypeBoolean)
    wrongType(name, "a bool (true / false)", *v);
  value = static_cast<bool>(*const_cast<XmlRpc::XmlRpcValue*>(v));
  return true;
}

bool ParamReader::get(const std::string& name, int& value) {
  const XmlRpc::XmlRpcValue* v = find(name);
  if (!v) return false;
  if (v->getType() != XmlRpc::XmlRpcValue::TypeInt) wrongType(name, "an int", *v);
  value = static_cast<int>(*const_cast<XmlRpc::XmlRpcValue*>(v));
  return true;
}

bool ParamReader::get(const std::string& name, double& value) {
  const XmlRpc::XmlRpcValue* v = find(name);
  if (!v) return false;
  auto& raw = *const_cast<XmlRpc::XmlRpcValue*>(v);
  if (v->getType() == XmlRpc::XmlRpcValue::TypeDouble) {
    value = static_cast<double>(raw);
  } else if (v->getType() == XmlRpc::XmlRpcValue::TypeInt) {
    value = static_cast<int>(raw);
  } else {
    wrongType(name, "a number", *v);
  }
  return true;
}

bool ParamReader::get(const std::string& name, std::string& value) {
  const XmlRpc::XmlRpcValue* v = find(name);
  if (!v) return false;
  if (v->getType() != XmlRpc::XmlRpcValue::TypeString) wrongType(name, "a string", *v);
  value = static_cast<std::string>(*const_cast<XmlRpc::XmlRpcValue*>(v));
  return true;
}

bool ParamReader::get(const std::string& name, std::vector<std::string>& value) {
  const XmlRpc::XmlRpcValue* v = find(name);
  if (!v) return false;
  auto& raw = *const_cast<XmlRpc::XmlRpcValue*>(v);
  if (v->getType() != XmlRpc::XmlRpcValue::TypeArray) wrongType(name, "a list of strings", *v);
  std::vector<std::string> out;
  for (int i = 0; i < raw.size(); ++i) {
    if (raw[i].getType() != XmlRpc::XmlRpcValue::TypeString) {
      wrongType(name + "[" + std::to_string(i) + "]", "a string", raw[i]);
    }
    out.push_back(static_cast<std::string>(raw[i]));
  }
  value = std::move(out);
  return true;
}

bool ParamReader::get(const std::string& name, std::vector<double>& value) {
  const XmlRpc::XmlRpcValue* v = find(name);
  if (!v) return false;
  auto& raw = *const_cast<XmlRpc::XmlRpcValue*>(v);
  if (v->getType() != XmlRpc::XmlRpcValue::TypeArray) wrongType(name, "a list of numbers", *v);
  std::vector<double> out;
  for (int i = 0; i < raw.size(); ++i) {
    if (raw[i].getType() == XmlRpc::XmlRpcValue::TypeDouble) {
      out.push_back(static_cast<double>(raw[i]));
    } else if (raw[i].getType() == XmlRpc::XmlRpcValue::TypeInt) {
      out.push_back(static_cast<int>(raw[i]));
    } else {
      wrongType(name + "[" + std::to_string(i) + "]", "a number", raw[i]);
    }
  }
  value = std::move(out);
  return true;
}

bool ParamReader::get(const std::string& name, XmlRpc::XmlRpcValue& value) {
  const XmlRpc::XmlRpcValue* v = find(name);
  if (!v) return false;
  value = *v;
  return true;
}

void ParamReader::allow(const std::vector<std::string>& names) {
  known_.insert(names.begin(), names.end());
}

void ParamReader::collect(const XmlRpc::XmlRpcValue& node, const std::string& prefix,
                          std::vector<std::string>& out) const {
  auto& raw = const_cast<XmlRpc::XmlRpcValue&>(node);
  for (auto it = raw.begin(); it != raw.end(); ++it) {
    const std::string name = prefix.empty() ? it->first : prefix + "/" + it->first;
    if (known_.count(name)) continue;  // a known name covers everything below it
    if (it->second.getType() == XmlRpc::XmlRpcValue::TypeStruct && it->second.size() > 0) {
      bool below = false;  // a struct is only walked when something below it is known
      for (const auto& k : known_) below = below || k.rfind(name + "/", 0) == 0;
      if (below) {
        collect(it->second, name, out);
        continue;
      }
    }
    out.push_back(name);
  }
}

std::vector<std::string> ParamReader::rejectUnknown() {
  bool allow_unknown = false;
  get("allow_unknown_parameters", allow_unknown);
  std::vector<std::string> unknown;
  if (values_.getType() == XmlRpc::XmlRpcValue::TypeStruct) collect(values_, "", unknown);
  if (unknown.empty() || allow_unknown) return unknown;
  std::string names, known;
  for (const auto& n : unknown) names += (names.empty() ? "" : ", ") + full(n);
  for (const auto& k : known_) {
    if (k != "allow_unknown_parameters") known += (known.empty() ? "" : ", ") + k;
  }
  throw ParamError(std::string(unknown.size() == 1 ? "unknown parameter " : "unknown parameters ") +
                   names + " (known: " + known +
                   "; set ~allow_unknown_parameters: true to only warn)");
}

}  // namespace graspldm_ros::params
