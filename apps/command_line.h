// The option parsing every subcommand shares: options, one positional name,
// --help printing the options (and a footer), then notify.
#pragma once

#include <boost/program_options.hpp>
#include <iostream>
#include <optional>
#include <string>

#include "apps/commands.h"

namespace powderflow::apps {

// Returns nullopt after printing the help for --help; otherwise the parsed,
// notified options. positional: the name given to bare arguments, max_count
// of them (-1: any number).
inline std::optional<boost::program_options::variables_map> parse_options(
    const Args& args, const boost::program_options::options_description& opts, const std::string& positional,
    int max_count, const std::string& help_footer = "") {
  namespace po = boost::program_options;
  po::positional_options_description pos;
  pos.add(positional.c_str(), max_count);
  po::variables_map vm;
  po::store(po::command_line_parser(args).options(opts).positional(pos).run(), vm);
  if (vm.count("help")) {
    std::cout << opts << "\n" << help_footer;
    return std::nullopt;
  }
  po::notify(vm);
  return vm;
}

}  // namespace powderflow::apps
