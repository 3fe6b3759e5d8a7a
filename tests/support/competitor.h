// Competitor: a thread that keeps a core busy from construction to destruction, as a game's other work
// does; tests run threaded steps beside it to show the results do not depend on the interleaving.
#pragma once

#include <atomic>
#include <thread>

namespace cleave::test {

class Competitor {
 public:
  Competitor()
      : thread_([this] {
          volatile double x = 1;
          while (!stop_.load(std::memory_order_relaxed))
            for (int i = 0; i < 1000; ++i) x = x * 0.9999999 + 1e-9;  // tends to 0.01: never overflows
        }) {}
  ~Competitor() {
    stop_.store(true);
    thread_.join();
  }
  Competitor(const Competitor&) = delete;
  Competitor& operator=(const Competitor&) = delete;

 private:
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace cleave::test
