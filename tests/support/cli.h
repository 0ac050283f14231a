// Running the penumbra binary from tests: a scratch folder per test, the
// command's exit code and its captured stdout and stderr.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace penumbra::test {

struct RunResult {
  int code = -1;
  std::string err, out;
};

// An empty folder under the system's temporary directory, named by `prefix`,
// `name` and this process's id, so that two runs of the suite on one
// machine do not share it (emptied first if it exists).
inline std::filesystem::path scratch(const std::string& prefix, const std::string& name) {
  std::filesystem::path p =
      std::filesystem::temp_directory_path() / (prefix + name + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p;
}

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Runs `binary args` with stdout and stderr captured into files of `dir`.
inline RunResult run_cli(const std::string& binary, const std::string& args,
                         const std::filesystem::path& dir) {
  std::filesystem::path err = dir / "stderr.txt", out = dir / "stdout.txt";
  std::string cmd = binary + " " + args + " > " + out.string() + " 2> " + err.string();
  int status = std::system(cmd.c_str());
  RunResult r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.err = slurp(err);
  r.out = slurp(out);
  return r;
}

}  // namespace penumbra::test
