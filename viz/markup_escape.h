// Text for XML and HTML attributes and content (ParaView collections, XDMF,
// the sweep report): & < > " become entities.
#pragma once

#include <string>
#include <string_view>

namespace powderflow::viz {

inline std::string escape_markup(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (const char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

}  // namespace powderflow::viz
