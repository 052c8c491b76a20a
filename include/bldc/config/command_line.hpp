#pragma once
/// How every program ends a command line it cannot use: one way, so that each refuses bad input
/// alike. --help prints the help and exits 0; an unknown argument, a missing or bad value exits
/// 2 with one line naming the argument.

#include <optional>
#include <string>
#include <string_view>

namespace CLI {
class App;
}  // namespace CLI

namespace bldc::config {

/// Why the program stops after parsing its command line.
struct CommandLineExit {
  int exit_code = 0;    ///< 0 after --help, 2 after bad input
  std::string message;  ///< the help (exit 0), or one line naming the argument (exit 2)
};

/// Parses argv into `app`. Start-up only; never throws. std::nullopt: parsed, the program goes
/// on. Otherwise its exit: an unknown argument is named even when a required one is missing as
/// well (CLI11 reports the missing one first, which hides a typo); the message of an error is
/// one line.
std::optional<CommandLineExit> ParseCommandLine(CLI::App& app, int argc, const char* const* argv);

/// Prints `exit` as a program named `program` does (the help on stdout; "PROGRAM: MESSAGE" on
/// stderr) and returns its exit code.
int PrintCommandLineExit(const CommandLineExit& exit, std::string_view program);

/// A program's main: returns run(argc, argv). Nothing escapes it: an exception run lets through
/// (a set-up failure, std::bad_alloc) is one line "PROGRAM: what" on stderr and exit code 1,
/// not std::terminate.
int RunMain(std::string_view program, int (*run)(int, char**), int argc, char** argv);

}  // namespace bldc::config
