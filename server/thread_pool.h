#pragma once
/// @file
/// A fixed pool of worker threads, and a parallel loop in which the calling thread takes part, so
/// that a task running on the pool may itself run a parallel loop without deadlock.

#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace grasp::server {

class ThreadPool {
 public:
  /// @param threads number of workers, >= 1.
  explicit ThreadPool(int threads);
  /// Finishes the queued tasks, then joins the workers.
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int size() const { return static_cast<int>(workers_.size()); }

  /// Queues a task.
  void Submit(std::function<void()> task);

  /// Runs body(i) for every i in [0, n) on the calling thread and the workers, and returns when
  /// all are done. `stop` is asked before each item; once it returns true the remaining items are
  /// skipped. Returns how many items ran.
  int ParallelFor(int n, const std::function<void(int)>& body, const std::function<bool()>& stop);

 private:
  void Work();

  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::function<void()>> tasks_;
  bool closing_ = false;
  std::vector<std::thread> workers_;
};

}  // namespace grasp::server
