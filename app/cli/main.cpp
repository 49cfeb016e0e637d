// monoscope-cli: batch front end to the Monoscope core. See `monoscope-cli --help`.
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <new>

#include "cli.h"
#include "monoscope/error.h"

using namespace monoscope::cli;

static void printCommands(std::ostream& os) {
  os << "usage: monoscope-cli COMMAND [options]\n\ncommands:\n";
  for (const auto& [name, c] : commands()) os << "  " << name << std::string(12 - std::min<size_t>(11, name.size()), ' ') << c.summary << "\n";
  os << "\n'monoscope-cli COMMAND --help' describes a command.\n";
}

// Output that could not be written to stdout (a full disk, a closed pipe, /dev/full) is an
// error: flushes both streams and reports the system's reason.
static bool stdoutFailed(std::string* why) {
  std::cout.flush();
  errno = 0;
  if (!std::cout || std::fflush(stdout) != 0 || std::ferror(stdout)) {
    *why = errno ? std::strerror(errno) : "write error";
    return true;
  }
  return false;
}

static int finish(const Command& cmd, int status) {
  std::string why;
  if (stdoutFailed(&why)) {
    std::cerr << "monoscope-cli " << cmd.name << ": error: cannot write to standard output: "
              << why << "\n";
    return status ? status : 1;
  }
  return status;
}

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty()) {
    printCommands(std::cerr);
    return 2;
  }
  if (args[0] == "--version" || args[0] == "-v") {
    std::cout << "monoscope-cli " << MONOSCOPE_VERSION << "\n";
    return 0;
  }
  if (args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
    printCommands(std::cout);
    return 0;
  }
  auto it = commands().find(args[0]);
  if (it == commands().end()) {
    std::cerr << "monoscope-cli: unknown command '" << args[0] << "'\n";
    printCommands(std::cerr);
    return 2;
  }
  const Command& cmd = it->second;
  std::vector<std::string> rest(args.begin() + 1, args.end());
  for (const auto& a : rest)
    if (a == "--help" || a == "-h") {
      printHelp(cmd, std::cout);
      return finish(cmd, 0);
    }
  try {
    Args parsed = parseArgs(cmd.options, rest);
    if (parsed.positionals().size() < cmd.minPositionals ||
        parsed.positionals().size() > cmd.maxPositionals)
      throw UsageError("wrong number of arguments");
    return finish(cmd, cmd.run(parsed));
  } catch (const UsageError& e) {
    std::cerr << "monoscope-cli " << cmd.name << ": " << e.what() << "\nusage: " << cmd.usage
              << "\n(see 'monoscope-cli " << cmd.name << " --help')\n";
    return 2;
  } catch (const monoscope::Error& e) {
    std::cerr << "monoscope-cli " << cmd.name << ": error: " << e.what() << "\n";
    return 1;
  } catch (const std::filesystem::filesystem_error& e) {
    // A folder or file the command was given cannot be created, read or removed.
    std::cerr << "monoscope-cli " << cmd.name << ": error: " << e.path1().string() << ": "
              << e.code().message() << "\n";
    return 1;
  } catch (const std::bad_alloc&) {
    std::cerr << "monoscope-cli " << cmd.name << ": error: out of memory\n";
    return 1;
  } catch (const std::exception& e) {
    // Bad input is reported as monoscope::Error above; this is a bug.
    std::cerr << "monoscope-cli " << cmd.name << ": internal error (please report): " << e.what()
              << "\n";
    return 1;
  }
}
