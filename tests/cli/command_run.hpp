#pragma once
// A shell command line run to its end: its exit code and its output (stdout and stderr together). Shared by the
// CLI's end-to-end tests.

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace sceneflow::test {

struct CommandRun {
  int code = -1;        ///< the exit code; -1 when the command did not exit normally
  std::string output;   ///< stdout and stderr together
};

inline CommandRun run_command(const std::string& command) {
  CommandRun result;
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return result;
  std::array<char, 4096> buffer{};
  std::size_t n = 0;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0) result.output.append(buffer.data(), n);
  const int status = pclose(pipe);
  result.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

}  // namespace sceneflow::test
