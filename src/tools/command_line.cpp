#include "omni_topo_slam/tools/command_line.h"

#include <iostream>

namespace omni_topo_slam_tools
{
namespace
{
/// Width of the option column in --help.
constexpr unsigned kLineLength = 100;
}  // namespace

CommandLine::CommandLine(std::string tool, std::string synopsis, std::string description)
  : tool_(std::move(tool))
  , synopsis_(std::move(synopsis))
  , description_(std::move(description))
  , options_("options", kLineLength, kLineLength / 2)
{
  options_.add_options()("help,h", "print this text and exit");
}

void CommandLine::printHelp(std::ostream& os) const
{
  os << "usage: " << tool_ << " " << synopsis_ << "\n\n" << description_ << "\n\n" << options_;
  if (!epilogue_.empty())
    os << "\n" << epilogue_ << "\n";
}

int CommandLine::run(int argc, char** argv, const std::function<int(const po::variables_map&)>& body) const
{
  po::variables_map vm;
  try
  {
    // The default style but no guessing of abbreviations: --ba is not --bag.
    const int style = po::command_line_style::default_style & ~po::command_line_style::allow_guessing;
    po::store(po::command_line_parser(argc, argv).options(options_).style(style).run(), vm);
    if (vm.count("help"))
    {
      printHelp(std::cout);
      return kExitOk;
    }
    po::notify(vm);
  }
  catch (const po::error& e)
  {
    std::cerr << tool_ << ": " << e.what() << "\n(run " << tool_ << " --help for the usage)\n";
    return kExitUsageError;
  }
  try
  {
    return body(vm);
  }
  catch (const UsageError& e)
  {
    std::cerr << tool_ << ": " << e.what() << "\n(run " << tool_ << " --help for the usage)\n";
    return kExitUsageError;
  }
  catch (const std::exception& e)
  {
    std::cerr << "\n" << tool_ << ": error: " << e.what() << "\n";
    return kExitRuntimeError;
  }
}

bool given(const po::variables_map& vm, const std::string& name)
{
  const auto it = vm.find(name);
  return it != vm.end() && !it->second.defaulted();
}

}  // namespace omni_topo_slam_tools
