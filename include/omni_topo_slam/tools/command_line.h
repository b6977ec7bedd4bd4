/**
 * @file command_line.h
 * @brief The command line shared by the package's tools (Boost.Program_options): `--opt value`
 * and `--opt=value`, typed values (an integer option refuses "2.5"), no abbreviations, one form
 * of `--help`, and one way to fail: a usage error exits 2 with a hint to --help, a runtime error
 * exits 1 naming the problem.
 */
#pragma once

#include <functional>
#include <ostream>
#include <stdexcept>
#include <string>

#include <boost/program_options.hpp>

namespace omni_topo_slam_tools
{
namespace po = boost::program_options;

/// Exit status of a tool: success, a runtime error (unreadable file ...), a usage error.
constexpr int kExitOk = 0;
constexpr int kExitRuntimeError = 1;
constexpr int kExitUsageError = 2;

/** @brief A bad command line found after parsing (a missing or conflicting option): exit 2. */
struct UsageError : std::runtime_error
{
  using std::runtime_error::runtime_error;
};

/** @brief A tool's options, its help text and its run. */
class CommandLine
{
public:
  /**
   * @param tool the executable's name, as printed in messages
   * @param synopsis the argument part of the usage line ("--bag FILE [options]")
   * @param description what the tool does, a few lines (printed after the usage line)
   */
  CommandLine(std::string tool, std::string synopsis, std::string description);

  /** @brief The options, to add to: `cli.options().add_options()("bag", po::value(&bag), "...")`. */
  po::options_description& options() { return options_; }
  /** @brief Text printed after the options in --help (exit codes, formats ...). */
  void setEpilogue(std::string text) { epilogue_ = std::move(text); }

  /** @brief The --help text: usage line, description, options, epilogue. */
  void printHelp(std::ostream& os) const;

  /**
   * @brief Parses `argv` (--help prints the help and returns 0), then calls `body` with the
   * parsed values. Returns the exit status: `body`'s, kExitUsageError for a bad command line or a
   * UsageError thrown by `body`, kExitRuntimeError for any other exception (printed as
   * "tool: error: ...").
   */
  int run(int argc, char** argv, const std::function<int(const po::variables_map&)>& body) const;

private:
  std::string tool_;
  std::string synopsis_;
  std::string description_;
  std::string epilogue_;
  po::options_description options_;
};

/** @brief True if `vm` holds `name` given on the command line (not only its default). */
bool given(const po::variables_map& vm, const std::string& name);

}  // namespace omni_topo_slam_tools
