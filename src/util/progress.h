// A progress line on stderr, shown only when stderr is a terminal. Thread-safe:
// workers call advance(); redraws are throttled.
#pragma once

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <string>

namespace penumbra {

class Progress {
 public:
  Progress(std::string label, std::size_t total);
  ~Progress();
  void advance(std::size_t n = 1);
  void finish();

 private:
  void draw(std::size_t done);
  std::string label;
  std::size_t total;
  bool enabled;
  bool finished = false;
  std::atomic<std::size_t> done{0};
  std::mutex mutex;
  std::chrono::steady_clock::time_point start;
  // When the line was last drawn, in nanoseconds after `start`: read by
  // every worker's advance() outside the lock, so atomic.
  std::atomic<std::int64_t> last_draw_ns{0};
};

}  // namespace penumbra
