#include "io/shell_word.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

namespace powderflow::io {
namespace {

// What /bin/sh makes of `printf %s WORD`: the word back, whole, when it is quoted right.
std::string through_sh(const std::string& word) {
  FILE* pipe = ::popen(("printf %s " + word).c_str(), "r");
  std::string out;
  char buf[256];
  while (std::size_t n = std::fread(buf, 1, sizeof buf, pipe)) out.append(buf, n);
  ::pclose(pipe);
  return out;
}

TEST(ShellWord, PlainWordsStayAsTheyAre) {
  for (const std::string w : {"run.h5", "/tmp/out/case_lubricant.number_ratio=300", "a-b_c+d@e%f:g,h"}) {
    EXPECT_EQ(shell_word(w), w);
  }
}

TEST(ShellWord, EveryOtherWordReachesTheShellAsOneWord) {
  for (const std::string w : {"/tmp/my runs/run.h5", "it's", "'", "a\"b", "$HOME", "`id`", "a;b", "*", "~",
                              "two\nlines", "tab\there", "\\", "!x", "", " "}) {
    EXPECT_NE(shell_word(w), w) << w;
    EXPECT_EQ(through_sh(shell_word(w)), w) << shell_word(w);
  }
  EXPECT_EQ(shell_word(std::filesystem::path("/a b/c")), "'/a b/c'");
}

}  // namespace
}  // namespace powderflow::io
