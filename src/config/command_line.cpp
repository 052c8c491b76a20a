#include "bldc/config/command_line.hpp"

#include <cstdio>
#include <exception>
#include <vector>

// GCC 12 reports a false -Wnull-dereference inside libstdc++ when it inlines CLI11's string
// splitting; CLI11 is not ours to fix.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wnull-dereference"
#include <CLI/CLI.hpp>
#pragma GCC diagnostic pop

namespace bldc::config {
namespace {

/// "unknown argument '--x'" or "unknown arguments '--x', 'y'".
std::string UnknownArguments(const std::vector<std::string>& args) {
  std::string text = args.size() == 1 ? "unknown argument " : "unknown arguments ";
  for (std::size_t k = 0; k < args.size(); ++k) {
    if (k > 0) text += ", ";
    text += "'" + args[k] + "'";
  }
  return text + " (--help lists the flags)";
}

/// CLI11's message on one line.
std::string OneLine(std::string text) {
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
  for (char& c : text) {
    if (c == '\n') c = ' ';
  }
  return text;
}

}  // namespace

std::optional<CommandLineExit> ParseCommandLine(CLI::App& app, int argc, const char* const* argv) {
  try {
    app.parse(argc, argv);
    return std::nullopt;
  } catch (const CLI::CallForAllHelp&) {
    return CommandLineExit{0, app.help("", CLI::AppFormatMode::All)};
  } catch (const CLI::CallForHelp&) {
    return CommandLineExit{0, app.help()};
  } catch (const CLI::ParseError& e) {
    // What CLI11 could not place (unknown flags, extra positionals) is the likelier mistake
    // than what it then found missing.
    const std::vector<std::string> unknown = app.remaining();
    if (!unknown.empty()) return CommandLineExit{2, UnknownArguments(unknown)};
    return CommandLineExit{2, OneLine(e.what())};
  }
}

int PrintCommandLineExit(const CommandLineExit& exit, std::string_view program) {
  if (exit.exit_code == 0) {
    std::fputs(exit.message.c_str(), stdout);
  } else {
    std::fprintf(stderr, "%.*s: %s\n", static_cast<int>(program.size()), program.data(),
                 exit.message.c_str());
  }
  return exit.exit_code;
}

int RunMain(std::string_view program, int (*run)(int, char**), int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%.*s: %s\n", static_cast<int>(program.size()), program.data(), e.what());
    return 1;
  }
}

}  // namespace bldc::config
