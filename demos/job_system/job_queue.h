// JobQueue: a game-style job system, as a host engine would have one (the example's stand-in for it).
// A FIFO of std::function jobs run by the host's own threads; a thread that waits for its jobs runs
// queued ones meanwhile (runOne), as Box2D's finishTask or Jolt's JobSystem barriers let it.
#pragma once

#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace cleave::example {

class JobQueue {
 public:
  explicit JobQueue(int workers) {
    for (int i = 0; i < workers; ++i) threads_.emplace_back([this] { workerLoop(); });
  }
  ~JobQueue() {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    for (std::thread& t : threads_) t.join();
  }
  JobQueue(const JobQueue&) = delete;
  JobQueue& operator=(const JobQueue&) = delete;

  int workerCount() const { return static_cast<int>(threads_.size()); }
  void push(std::function<void()> job) {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      jobs_.push_back(std::move(job));
    }
    wake_.notify_one();
  }
  // Runs one queued job on the calling thread; false when the queue was empty.
  bool runOne() {
    std::function<void()> job;
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      if (jobs_.empty()) return false;
      job = std::move(jobs_.front());
      jobs_.pop_front();
    }
    job();
    return true;
  }

 private:
  void workerLoop() {
    for (;;) {
      std::function<void()> job;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [this] { return stop_ || !jobs_.empty(); });
        if (jobs_.empty()) return;  // stopping, nothing left
        job = std::move(jobs_.front());
        jobs_.pop_front();
      }
      job();
    }
  }

  std::vector<std::thread> threads_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::function<void()>> jobs_;
  bool stop_ = false;
};

}  // namespace cleave::example
