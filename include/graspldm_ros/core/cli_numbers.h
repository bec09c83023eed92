// Numbers and files given on a tool's command line (src/tools/*.cpp), checked strictly: the
// whole value must be the number ("12x", "ten", "" and "1.5" for an integer fail), it must lie
// in the option's range, and the error names the option and the value:
//
//   declutter: --rounds: expected an integer, got 'ten'
//   evaluate_acronym: --jobs: must be at least 1, got '-3'
//
// Errors are cli::BadValue (a std::invalid_argument), which every tool reports with its usage
// and a non-zero exit status. Header-only.
#pragma once

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

namespace graspldm_ros::core::cli {

/// A command-line value its option does not take.
class BadValue : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

namespace detail {

inline std::string number(long long v) { return std::to_string(v); }
inline std::string number(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

template <typename T>
void checkRange(const std::string& option, const std::string& value, T v, T min, T max) {
  if (v < min)
    throw BadValue(option + ": must be at least " + number(min) + ", got '" + value + "'");
  if (v > max)
    throw BadValue(option + ": must be at most " + number(max) + ", got '" + value + "'");
}

}  // namespace detail

/// The integer `value` of `option`, in [min, max]; throws BadValue otherwise.
inline long long parseInteger(const std::string& option, const std::string& value,
                              long long min = std::numeric_limits<long long>::min(),
                              long long max = std::numeric_limits<long long>::max()) {
  const char* begin = value.c_str();
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(begin, &end, 10);
  // strtoll skips leading blanks: " 5" is not accepted either.
  if (value.empty() || std::isspace(static_cast<unsigned char>(value[0])) || *end != '\0') {
    throw BadValue(option + ": expected an integer, got '" + value + "'");
  }
  if (errno == ERANGE) throw BadValue(option + ": out of range, got '" + value + "'");
  detail::checkRange(option, value, v, min, max);
  return v;
}

/// An int option (the usual case), in [min, max].
inline int parseInt(const std::string& option, const std::string& value,
                    int min = std::numeric_limits<int>::min(),
                    int max = std::numeric_limits<int>::max()) {
  return static_cast<int>(parseInteger(option, value, min, max));
}

/// A non-negative 64-bit option (seeds): digits only.
inline std::uint64_t parseUint64(const std::string& option, const std::string& value) {
  if (value.empty() || value.find_first_not_of("0123456789") != std::string::npos) {
    throw BadValue(option + ": expected a non-negative integer, got '" + value + "'");
  }
  errno = 0;
  const unsigned long long v = std::strtoull(value.c_str(), nullptr, 10);
  if (errno == ERANGE) throw BadValue(option + ": out of range, got '" + value + "'");
  return v;
}

/// A finite number option, in [min, max].
inline double parseDouble(const std::string& option, const std::string& value,
                          double min = -std::numeric_limits<double>::max(),
                          double max = std::numeric_limits<double>::max()) {
  const char* begin = value.c_str();
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(begin, &end);
  if (value.empty() || std::isspace(static_cast<unsigned char>(value[0])) || *end != '\0' ||
      !std::isfinite(v)) {
    throw BadValue(option + ": expected a number, got '" + value + "'");
  }
  if (errno == ERANGE && std::abs(v) > 1.0)
    throw BadValue(option + ": out of range, got '" + value + "'");
  detail::checkRange(option, value, v, min, max);
  return v;
}

/// `path` of `option` when it names an existing file; throws BadValue naming both otherwise.
inline const std::string& requireFile(const std::string& option, const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw BadValue(option + ": no such file '" + path + "'");
  }
  return path;
}

}  // namespace graspldm_ros::core::cli
