#include "util/output_folder.h"

#include <fcntl.h>
#include <stdio.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>
#include <system_error>

#include "util/error.h"

namespace penumbra {
namespace fs = std::filesystem;

namespace {

constexpr int kHeldSignals[] = {SIGINT, SIGTERM, SIGHUP};

// The signal that arrived while a folder was being written (0: none). Set
// by the handler, which only stores it: async-signal-safe.
volatile std::sig_atomic_t pending_signal = 0;
struct sigaction previous_actions[3];

extern "C" void hold_signal(int signal) { pending_signal = signal; }

void hold_signals() {
  pending_signal = 0;
  struct sigaction action {};
  action.sa_handler = hold_signal;
  sigemptyset(&action.sa_mask);
  for (int k = 0; k < 3; ++k) sigaction(kHeldSignals[k], &action, &previous_actions[k]);
}

// Puts the previous handlers back and delivers a held signal to them (the
// default action ends the process as the signal would have).
void release_signals() {
  for (int k = 0; k < 3; ++k) sigaction(kHeldSignals[k], &previous_actions[k], nullptr);
  if (pending_signal != 0) std::raise(pending_signal);
}

std::string temporary_prefix(const fs::path& target) {
  std::string prefix(1, '.');
  prefix.append(target.filename().string());
  prefix.append(".penumbra-");
  return prefix;
}

// Temporary folders beside `target` left by runs that no longer exist.
void remove_stale_temporaries(const fs::path& target) {
  const std::string prefix = temporary_prefix(target);
  std::error_code ec;
  for (fs::directory_iterator it(target.parent_path(), ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.rfind(prefix, 0) != 0) continue;
    const long pid = std::strtol(name.c_str() + prefix.size(), nullptr, 10);
    if (pid <= 0 || pid == long(::getpid())) continue;
    if (::kill(pid_t(pid), 0) == -1 && errno == ESRCH) {
      std::error_code ignored;
      fs::remove_all(it->path(), ignored);
    }
  }
}

}  // namespace

OutputFolder::OutputFolder(const fs::path& out, const char* marker) {
  std::error_code ec;
  if (fs::symlink_status(out, ec).type() == fs::file_type::symlink) {
    target = fs::canonical(out, ec);  // replace the folder it names, not the link
    if (ec) throw InputError(out.string(), "cannot resolve the folder's link: " + ec.message());
  } else {
    target = fs::absolute(out).lexically_normal();
  }
  ec.clear();
  if (target.filename().empty()) target = target.parent_path();  // "out/"
  if (target == target.root_path() || target.filename() == "..")
    throw InputError(out.string(), "not a folder that can be replaced (give a folder by its name)");
  if (fs::exists(target, ec)) {
    if (!fs::is_directory(target, ec)) throw InputError(out.string(), "exists and is not a folder");
    const bool ours = fs::exists(target / marker, ec);
    if (!ours && !fs::is_empty(target, ec))
      throw InputError(out.string(), std::string("exists and holds other files (no ") + marker +
                                         "): the result replaces the whole folder, so give a new "
                                         "or an empty one");
  }
  fs::create_directories(target.parent_path());
  remove_stale_temporaries(target);
  hold_signals();
  static std::atomic<unsigned> serial{0};
  std::string name = temporary_prefix(target);
  name.append(std::to_string(::getpid())).append("-").append(std::to_string(serial++)).append(".tmp");
  temporary = target.parent_path() / name;
  if (!fs::create_directory(temporary, ec) || ec) {
    release_signals();
    throw std::runtime_error(temporary.string() + ": cannot create the temporary folder: " +
                             (ec ? ec.message() : std::string("it exists")));
  }
}

void OutputFolder::commit() {
  const std::string from = temporary.string(), to = target.string();
  // A new folder: rename, unless one appeared meanwhile.
  if (::renameat2(AT_FDCWD, from.c_str(), AT_FDCWD, to.c_str(), RENAME_NOREPLACE) == 0) {
    committed = true;
    return;
  }
  if (errno != EEXIST && errno != ENOTEMPTY && errno != EINVAL)
    throw std::runtime_error(to + ": cannot move the result into place: " + std::strerror(errno));
  // An old result: swap it with the new one in one step, then remove it.
  if (::renameat2(AT_FDCWD, from.c_str(), AT_FDCWD, to.c_str(), RENAME_EXCHANGE) == 0) {
    committed = true;
    std::error_code ignored;
    fs::remove_all(temporary, ignored);  // the old result, now at the temporary name
    return;
  }
  if (errno != EINVAL && errno != ENOSYS)
    throw std::runtime_error(to + ": cannot move the result into place: " + std::strerror(errno));
  // No exchange on this file system: the old result out of the way first.
  const fs::path old = fs::path(from + ".old");
  std::error_code ec;
  fs::rename(target, old, ec);
  if (ec && fs::exists(target))
    throw std::runtime_error(to + ": cannot move the old result away: " + ec.message());
  fs::rename(temporary, target, ec);
  if (ec) {
    std::error_code ignored;
    fs::rename(old, target, ignored);  // put the old result back
    throw std::runtime_error(to + ": cannot move the result into place: " + ec.message());
  }
  committed = true;
  fs::remove_all(old, ec);
}

OutputFolder::~OutputFolder() {
  if (!committed) {
    std::error_code ignored;
    fs::remove_all(temporary, ignored);
  }
  release_signals();
}

}  // namespace penumbra
