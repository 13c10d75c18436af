// One short demo trajectory per test program, made by the real binary.
#pragma once

#include <string>

namespace powderflow::reliability {

// Path of a finished short demo run (a few frames), made on first use.
const std::string& demo_trajectory();

}  // namespace powderflow::reliability
