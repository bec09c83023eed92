// Strict reading of the project's YAML configs (trial protocol, pick execution, declutter, object
// library, dataset, model, training and critic configs), header-only on top of yaml-cpp.
//
// A parser wraps each mapping in a `Map` and asks it for the keys it knows. Asking records the
// key as known, present or not; `finish()` then rejects every key of the mapping (and of the
// sections and list items read from it) that nobody asked for, with the closest known key:
//
//   trial protocol config/x.yaml:12: unknown key 'world.time_stpe' (did you mean 'time_step'?)
//
// Values are converted strictly, and errors name the file, the key path and the line:
//
//   declutter config config/tools/declutter.yaml:5: 'rounds' must be an integer, got 'ten'
//
// How strict the conversions are:
//   * integers: decimal digits with an optional sign ("12", "-3"); "1.5", "12x", "0x10", "ten"
//     fail, so does a value outside the target type (and a negative one for an unsigned type);
//   * numbers (double): anything yaml-cpp reads as a double ("1", "1.0e-3", ".inf"); "ten" fails;
//   * booleans: the YAML 1.1 words yaml-cpp accepts (true/false, yes/no, on/off, y/n in any
//     case); "1" and "0" fail;
//   * strings: any scalar (so `method: no` is the string "no"); a map, a list or an empty value
//     fails;
//   * lists (std::vector<T>): a YAML list whose items follow the rules above;
//   * a map or a list where a scalar is expected, and a scalar where a map is expected, fail.
// A missing or unreadable file is an error naming the path; an empty file is an empty map.
// Maps whose keys are free by design (provenance, per-family counts) are read with `value()`,
// which marks the key known and leaves its content to the caller.
#pragma once

#include <algorithm>
#include <cctype>
#include <charconv>
#include <limits>
#include <memory>
#include <set>
#include <string>
#include <system_error>
#include <type_traits>
#include <vector>

#include <yaml-cpp/yaml.h>

namespace graspldm_ros::core::yaml {

/// Where a config came from, for error messages: "<prefix> <file>:<line>: <what>".
struct Source {
  std::string prefix;  ///< the kind of config, e.g. "trial protocol"
  std::string file;    ///< its path, or "(string)" for text parsed from memory
};

/// 1-based line of a node, 0 when it has none (a node built in memory).
inline int lineOf(const YAML::Node& node) {
  if (!node.IsDefined()) return 0;
  const YAML::Mark mark = node.Mark();
  return mark.is_null() ? 0 : mark.line + 1;
}

/// "<prefix> <file>[:<line>]: <what>".
inline std::string message(const Source& source, int line, const std::string& what) {
  std::string out = source.prefix.empty() ? source.file : source.prefix + " " + source.file;
  if (line > 0) out += ":" + std::to_string(line);
  return out + ": " + what;
}

/// Throws Error(message(source, line, what)).
template <typename Error>
[[noreturn]] void raise(const Source& source, int line, const std::string& what) {
  throw Error(message(source, line, what));
}

/// Edit distance (insertions, deletions, substitutions and swaps of two neighbouring
/// characters, each 1), case-sensitive.
inline std::size_t editDistance(const std::string& a, const std::string& b) {
  const std::size_t n = a.size(), m = b.size();
  std::vector<std::vector<std::size_t>> d(n + 1, std::vector<std::size_t>(m + 1));
  for (std::size_t i = 0; i <= n; ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= m; ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= n; ++i) {
    for (std::size_t j = 1; j <= m; ++j) {
      d[i][j] = std::min(
          {d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  }
  return d[n][m];
}

/// The known key nearest to `key`, if it is near enough to be a typo (at most a third of the
/// longer name's characters differ, at least one allowed); "" otherwise.
inline std::string closestKey(const std::string& key, const std::set<std::string>& known) {
  std::string best;
  std::size_t best_distance = std::numeric_limits<std::size_t>::max();
  for (const std::string& candidate : known) {
    const std::size_t d = editDistance(key, candidate);
    const std::size_t allowed =
        std::max<std::size_t>(1, std::max(key.size(), candidate.size()) / 3);
    if (d <= allowed && d < best_distance) {
      best = candidate;
      best_distance = d;
    }
  }
  return best;
}

/// How a node that is not what was expected looks in a message.
inline std::string describe(const YAML::Node& node) {
  if (!node.IsDefined() || node.IsNull()) return "nothing";
  if (node.IsMap()) return "a map";
  if (node.IsSequence()) return "a list";
  return "'" + node.Scalar() + "'";
}

namespace detail {

template <typename T>
struct IsVector : std::false_type {};
template <typename T, typename A>
struct IsVector<std::vector<T, A>> : std::true_type {};

/// Converts a scalar node; returns "" or what was wrong ("must be an integer, got 'ten'").
template <typename T>
std::string convert(const YAML::Node& node, T& out) {
  if constexpr (IsVector<T>::value) {
    (void)out;
    static_assert(!IsVector<T>::value, "lists are converted by Map::convertValue");
    return "";
  } else if constexpr (std::is_same_v<T, bool>) {
    if (node.IsScalar()) {
      try {
        out = node.as<bool>();
        return "";
      } catch (const YAML::Exception&) {
      }
    }
    return "must be true or false, got " + describe(node);
  } else if constexpr (std::is_integral_v<T>) {
    if (node.IsScalar()) {
      const std::string& text = node.Scalar();
      const char* begin = text.data();
      const char* end = begin + text.size();
      if (begin != end && *begin == '+') ++begin;
      const bool digits = begin != end && (std::isdigit(static_cast<unsigned char>(*begin)) ||
                                           (*begin == '-' && std::is_signed_v<T>));
      T value{};
      const auto [ptr, ec] = std::from_chars(begin, end, value);
      if (digits && ec == std::errc() && ptr == end) {
        out = value;
        return "";
      }
      if (digits && ec == std::errc::result_out_of_range) {
        return "is out of range (" + std::to_string(std::numeric_limits<T>::min()) + " to " +
               std::to_string(std::numeric_limits<T>::max()) + "), got '" + text + "'";
      }
    }
    return std::string("must be ") +
           (std::is_signed_v<T> ? "an integer" : "a non-negative integer") + ", got " +
           describe(node);
  } else if constexpr (std::is_floating_point_v<T>) {
    if (node.IsScalar()) {
      try {
        out = node.as<T>();
        return "";
      } catch (const YAML::Exception&) {
      }
    }
    return "must be a number, got " + describe(node);
  } else if constexpr (std::is_same_v<T, std::string>) {
    if (node.IsScalar()) {
      out = node.Scalar();
      return "";
    }
    return "must be a string, got " + describe(node);
  } else {
    static_assert(std::is_same_v<T, void>,
                  "core::yaml::Map reads bool, integers, numbers, strings "
                  "and std::vector of them");
  }
}

}  // namespace detail

/// A YAML mapping read strictly (see the top of this file). Copies share what has been asked
/// for, so a parser may pass a Map around; the sections and list items read from a Map are
/// checked by its finish().
template <typename Error>
class Map {
 public:
  /// `node` must be a map, or absent / null (an empty map). `path` is its key path in the
  /// document ("" at the top level, "layers.vae" below).
  Map(const YAML::Node& node, Source source, std::string path = "")
      : state_(std::make_shared<State>(State{
            node.IsDefined() ? node : YAML::Node(), std::move(source), std::move(path), {}, {}})) {
    if (!state_->node.IsNull() && !state_->node.IsMap()) {
      raise<Error>(
          state_->source, lineOf(node),
          (state_->path.empty() ? std::string("the top level") : "'" + state_->path + "'") +
              " must be a map, got " + describe(node));
    }
  }

  /// The top-level map of a file; a missing or unreadable file or invalid YAML throws Error
  /// naming the path.
  static Map loadFile(const std::string& path, const std::string& prefix) {
    const Source source{prefix, path};
    YAML::Node root;
    try {
      root = YAML::LoadFile(path);
    } catch (const YAML::BadFile&) {
      raise<Error>(source, 0, "cannot read the file (missing or unreadable)");
    } catch (const YAML::Exception& e) {
      raise<Error>(source, e.mark.is_null() ? 0 : e.mark.line + 1, "not valid YAML: " + e.msg);
    }
    return Map(root, source);
  }

  /// The top-level map of YAML text; errors name it `name` ("(string)" by default).
  static Map loadString(const std::string& text, const std::string& prefix,
                        const std::string& name = "(string)") {
    const Source source{prefix, name};
    YAML::Node root;
    try {
      root = YAML::Load(text);
    } catch (const YAML::Exception& e) {
      raise<Error>(source, e.mark.is_null() ? 0 : e.mark.line + 1, "not valid YAML: " + e.msg);
    }
    return Map(root, source);
  }

  const YAML::Node& node() const { return state_->node; }
  const Source& source() const { return state_->source; }
  /// True for an absent or null node and an empty map.
  bool empty() const { return state_->node.size() == 0; }
  /// "key" at the top level, "section.key" below.
  std::string path(const std::string& key) const {
    return state_->path.empty() ? key : state_->path + "." + key;
  }

  /// Whether `key` is present; marks it known.
  bool has(const std::string& key) { return lookup(key).IsDefined(); }

  /// `out = value of key` when present (otherwise `out` keeps its value); marks the key known.
  /// A value of the wrong type throws Error naming the file, the key path and the line.
  template <typename T>
  bool read(const std::string& key, T& out) {
    const YAML::Node v = lookup(key);
    if (!v.IsDefined()) return false;
    convertValue(v, path(key), out);
    return true;
  }

  /// The value of a key that must be present.
  template <typename T>
  T get(const std::string& key) {
    T out{};
    if (read(key, out)) return out;
    std::string what = "missing key '" + path(key) + "'";
    if (state_->node.IsMap()) {
      for (const auto& entry : state_->node) {
        if (!entry.first.IsScalar() || state_->known.count(entry.first.Scalar())) continue;
        if (!closestKey(entry.first.Scalar(), {key}).empty()) {
          what += " ('" + entry.first.Scalar() + "' a typo of it?)";
          break;
        }
      }
    }
    failHere(what);
  }

  /// The raw node of `key` (undefined when absent); marks the key known and leaves its content
  /// to the caller (maps with free keys, values of several shapes).
  YAML::Node value(const std::string& key) { return lookup(key); }

  /// The map under `key` (absent: an empty map), checked by this map's finish().
  Map section(const std::string& key) {
    const YAML::Node v = lookup(key);
    for (const auto& c : state_->children)
      if (c->path == path(key)) return Map(c);
    Map child(v, state_->source, path(key));
    state_->children.push_back(child.state_);
    return child;
  }

  /// The section `key` when present, otherwise this map itself (configs that may leave their
  /// sections out and write the keys at the top level).
  Map sectionOr(const std::string& key) { return has(key) ? section(key) : *this; }

  /// The items of the list under `key` (absent: none), each a map checked by finish().
  std::vector<Map> list(const std::string& key) {
    const YAML::Node v = lookup(key);
    std::vector<Map> items;
    if (!v.IsDefined() || v.IsNull()) return items;
    if (!v.IsSequence()) failNode(v, "'" + path(key) + "' must be a list, got " + describe(v));
    for (std::size_t i = 0; i < v.size(); ++i) {
      Map item(v[i], state_->source, path(key) + "[" + std::to_string(i) + "]");
      state_->children.push_back(item.state_);
      items.push_back(item);
    }
    return items;
  }

  /// A node of this document (a key's value, a list item) converted like read() does;
  /// `key_path` names it in errors.
  template <typename T>
  void convertValue(const YAML::Node& node, const std::string& key_path, T& out) const {
    if constexpr (detail::IsVector<T>::value) {
      if (!node.IsSequence())
        failNode(node, "'" + key_path + "' must be a list, got " + describe(node));
      T values;
      for (std::size_t i = 0; i < node.size(); ++i) {
        typename T::value_type item{};
        convertValue(node[i], key_path + "[" + std::to_string(i) + "]", item);
        values.push_back(std::move(item));
      }
      out = std::move(values);
    } else {
      const std::string what = detail::convert(node, out);
      if (!what.empty()) failNode(node, "'" + key_path + "' " + what);
    }
  }

  /// Throws Error for the first unknown key (in document order) of this map and of every
  /// section and list item read from it, with the closest known key.
  void finish() const {
    std::vector<std::pair<int, std::string>> unknown;
    collectUnknown(*state_, unknown);
    if (unknown.empty()) return;
    std::stable_sort(unknown.begin(), unknown.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    std::string what = unknown.front().second;
    if (unknown.size() > 1) {
      what += " (" + std::to_string(unknown.size() - 1) + " more: ";
      for (std::size_t i = 1; i < unknown.size(); ++i) {
        const std::string& m = unknown[i].second;
        const auto open = m.find('\''), close = m.find('\'', open + 1);
        what += (i > 1 ? ", " : "") + m.substr(open + 1, close - open - 1);
      }
      what += ")";
    }
    raise<Error>(state_->source, unknown.front().first, what);
  }

  /// Throws Error "<prefix> <file>:<line of key's value>: '<path>' <what>".
  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    const YAML::Node& node = state_->node;
    const YAML::Node v = node.IsMap() ? node[key] : YAML::Node(YAML::NodeType::Undefined);
    failNode(v.IsDefined() ? v : state_->node, "'" + path(key) + "' " + what);
  }
  /// Throws Error naming the line of this map (or of `at`) and `what` as it is.
  [[noreturn]] void failHere(const std::string& what) const { failNode(state_->node, what); }
  [[noreturn]] void failNode(const YAML::Node& at, const std::string& what) const {
    raise<Error>(state_->source, lineOf(at), what);
  }

 private:
  struct State {
    YAML::Node node;
    Source source;
    std::string path;
    std::set<std::string> known;
    std::vector<std::shared_ptr<State>> children;
  };

  YAML::Node lookup(const std::string& key) {
    state_->known.insert(key);
    if (!state_->node.IsDefined() || !state_->node.IsMap())
      return YAML::Node(YAML::NodeType::Undefined);
    // A const lookup: operator[] on a non-const node would add the key.
    const YAML::Node& node = state_->node;
    const YAML::Node v = node[key];
    // A missing key gives yaml-cpp's "zombie" node, on which most calls throw; hand out a plain
    // undefined node instead.
    return v.IsDefined() ? v : YAML::Node(YAML::NodeType::Undefined);
  }

  static void collectUnknown(const State& s, std::vector<std::pair<int, std::string>>& out) {
    if (s.node.IsDefined() && s.node.IsMap()) {
      for (const auto& entry : s.node) {
        const std::string key =
            entry.first.IsScalar() ? entry.first.Scalar() : describe(entry.first);
        if (s.known.count(key)) continue;
        const std::string full = s.path.empty() ? key : s.path + "." + key;
        std::string what = "unknown key '" + full + "'";
        const std::string near = closestKey(key, s.known);
        if (!near.empty()) what += " (did you mean '" + near + "'?)";
        out.emplace_back(lineOf(entry.first), what);
      }
    }
    for (const auto& child : s.children) collectUnknown(*child, out);
  }

  explicit Map(std::shared_ptr<State> state) : state_(std::move(state)) {}

  std::shared_ptr<State> state_;
};

}  // namespace graspldm_ros::core::yaml
