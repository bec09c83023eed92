// Text that goes back to a service caller: bounded in length and valid UTF-8 (a ROS string
// from a request may hold any bytes, and an echoed frame name or path could be megabytes), so a
// reply never grows with the request or breaks a client's decoder.
#pragma once

#include <algorithm>
#include <cstddef>
#include <string>

namespace graspldm_ros::conversions {

/// `text` with invalid UTF-8 bytes and control characters (other than newline and tab) replaced
/// by '?', cut at a character boundary to at most `max_bytes` bytes, with " [N bytes cut]"
/// appended when it was cut.
inline std::string replyText(const std::string& text, std::size_t max_bytes = 1000) {
  std::string out;
  out.reserve(std::min(text.size(), max_bytes));
  std::size_t i = 0;
  while (i < text.size()) {
    const auto c = static_cast<unsigned char>(text[i]);
    std::size_t length = c < 0x80           ? 1
                         : (c >> 5) == 0x6  ? 2
                         : (c >> 4) == 0xE  ? 3
                         : (c >> 3) == 0x1E ? 4
                                            : 0;
    bool valid = length > 0 && i + length <= text.size() && !(length == 2 && c < 0xC2);
    for (std::size_t k = 1; valid && k < length; ++k) {
      valid = (static_cast<unsigned char>(text[i + k]) >> 6) == 0x2;
    }
    if (!valid) length = 1;
    if (out.size() + length > max_bytes) break;
    if (!valid || (c < 0x20 && c != '\n' && c != '\t') || c == 0x7F) {
      out += '?';
    } else {
      out.append(text, i, length);
    }
    i += length;
  }
  if (i < text.size()) out += " [" + std::to_string(text.size() - i) + " bytes cut]";
  return out;
}

}  // namespace graspldm_ros::conversions
