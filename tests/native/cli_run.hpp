#pragma once
// The built rilievo command line, run as a user runs it, for the tests that drive it.
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace rilievo::testing {

struct CliRun {
  int exit_code = -1;
  std::string stderr_text;
};

// Runs `rilievo ARGUMENTS`, its standard error going through the file `log` (removed after).
inline CliRun run_cli(const std::string& arguments, const std::filesystem::path& log) {
  const std::string command = std::string(RILIEVO_CLI) + " " + arguments + " 2>" + log.string();
  const int status = std::system(command.c_str());
  CliRun run;
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  {
    std::ifstream text(log);
    run.stderr_text.assign(std::istreambuf_iterator<char>(text), {});
  }
  std::filesystem::remove(log);
  return run;
}

}  // namespace rilievo::testing
