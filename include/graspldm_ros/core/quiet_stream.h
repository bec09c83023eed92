// A write-only stream for libraries that insist on printing (qhull writes diagnostics such as
// QH6154 "initial simplex is flat" and help text to its error stream): a library must not print,
// so it goes to /dev/null. One stream for the process, opened on first use; stdio streams lock
// internally and nothing is ever read back, so callers on any thread may share it.
#pragma once

#include <cstdio>

namespace graspldm_ros::core {

inline FILE* quietStream() {
  static FILE* const stream = [] {
    FILE* f = std::fopen("/dev/null", "w");
    if (!f) f = std::tmpfile();
    return f;
  }();
  return stream;
}

}  // namespace graspldm_ros::core
