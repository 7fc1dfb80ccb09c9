#pragma once
// The built rilievo command line, run as a user runs it, for the tests that drive it.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace rilievo::testing {

// A fresh folder of this test process's own under the test temporary folder: suites run side by
// side on one machine (two checkouts, or the sanitizer build beside the main one) never share one.
inline std::filesystem::path scratch_folder(const std::string& name) {
  const std::filesystem::path folder =
      std::filesystem::path(::testing::TempDir()) / ("rilievo_" + std::to_string(getpid()) + "_" + name);
  std::filesystem::remove_all(folder);
  std::filesystem::create_directories(folder);
  return folder;
}

struct CliRun {
  int exit_code = -1;
  std::string stderr_text;
  double peak_mb = 0.0;  // the largest resident memory the command reached
};

// Runs `rilievo ARGUMENTS` through the shell, its standard error going through the file `log`
// (removed after); `environment` ("NAME=value ...") is set for it alone.
inline CliRun run_cli(const std::string& arguments, const std::filesystem::path& log,
                      const std::string& environment = "") {
  const std::string command =
      (environment.empty() ? "" : "env " + environment + " ") + RILIEVO_CLI + " " + arguments + " 2>" + log.string();
  CliRun run;
  const pid_t child = fork();
  if (child == 0) {
    execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  int status = 0;
  rusage usage{};
  // The shell's usage includes the command it waited for: its peak is the command's.
  if (child > 0 && wait4(child, &status, 0, &usage) == child) {
    run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    run.peak_mb = static_cast<double>(usage.ru_maxrss) / 1024.0;
  }
  {
    std::ifstream text(log);
    run.stderr_text.assign(std::istreambuf_iterator<char>(text), {});
  }
  std::filesystem::remove(log);
  return run;
}

}  // namespace rilievo::testing
