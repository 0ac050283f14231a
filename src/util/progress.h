// A progress line on stderr, shown only when stderr is a terminal. Thread-safe:
// workers call advance(); redraws are throttled.
#pragma once

#include <atomic>
#include <chrono>
#include <cstddef>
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
  std::chrono::steady_clock::time_point start, last_draw;
};

}  // namespace penumbra
