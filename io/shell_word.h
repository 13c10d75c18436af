// A path or value as one word of a /bin/sh command line: the commands powderflow prints for
// the user to run next (and the tests' own commands) must survive a folder name with a space
// or a quote. Words of only [A-Za-z0-9_./=,:+@%-] stay as they are, so the usual output reads
// unchanged.
#pragma once

#include <filesystem>
#include <string>

namespace powderflow::io {

inline std::string shell_word(const std::string& word) {
  const bool plain = !word.empty() && word.find_first_not_of(
                                          "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
                                          "0123456789_./=,:+@%-") == std::string::npos;
  if (plain) return word;
  std::string out = "'";
  for (const char c : word) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

inline std::string shell_word(const std::filesystem::path& p) { return shell_word(p.string()); }
inline std::string shell_word(const char* word) { return shell_word(std::string(word)); }

}  // namespace powderflow::io
