#include "util/progress.h"

#include <unistd.h>

#include <cstdio>

namespace penumbra {

Progress::Progress(std::string label_, std::size_t total_)
    : label(std::move(label_)), total(total_), enabled(::isatty(STDERR_FILENO) == 1) {
  start = std::chrono::steady_clock::now();
}

Progress::~Progress() { finish(); }

void Progress::advance(std::size_t n) {
  std::size_t now_done = done.fetch_add(n) + n;
  if (!enabled) return;
  const std::int64_t now =
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - start).count();
  if (now - last_draw_ns.load(std::memory_order_relaxed) < 200'000'000) return;
  std::unique_lock lock(mutex, std::try_to_lock);
  if (!lock.owns_lock()) return;
  last_draw_ns.store(now, std::memory_order_relaxed);
  draw(now_done);
}

void Progress::draw(std::size_t d) {
  double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  double pct = total ? 100.0 * double(d) / double(total) : 100.0;
  std::fprintf(stderr, "\r%s: %zu/%zu (%.0f%%) %.1fs", label.c_str(), d, total, pct, seconds);
  std::fflush(stderr);
}

void Progress::finish() {
  if (finished) return;
  finished = true;
  if (!enabled) return;
  std::lock_guard lock(mutex);
  draw(done.load());
  std::fprintf(stderr, "\n");
}

}  // namespace penumbra
