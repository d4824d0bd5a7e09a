#include "server/thread_pool.h"

#include <algorithm>
#include <atomic>
#include <memory>

namespace grasp::server {

ThreadPool::ThreadPool(int threads) {
  for (int i = 0; i < std::max(threads, 1); ++i) workers_.emplace_back([this] { Work(); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard lock(mutex_);
    closing_ = true;
  }
  wake_.notify_all();
  for (std::thread& t : workers_) t.join();
}

void ThreadPool::Submit(std::function<void()> task) {
  {
    std::lock_guard lock(mutex_);
    tasks_.push_back(std::move(task));
  }
  wake_.notify_one();
}

void ThreadPool::Work() {
  for (;;) {
    std::function<void()> task;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [this] { return closing_ || !tasks_.empty(); });
      if (tasks_.empty()) return;  // closing and drained
      task = std::move(tasks_.front());
      tasks_.pop_front();
    }
    task();
  }
}

int ThreadPool::ParallelFor(int n, const std::function<void(int)>& body,
                            const std::function<bool()>& stop) {
  if (n <= 0) return 0;
  struct Loop {
    int n;
    const std::function<void(int)>* body;
    const std::function<bool()>* stop;
    std::atomic<int> next{0};
    std::atomic<bool> stopped{false};
    std::atomic<int> ran{0};
    std::mutex mutex;
    std::condition_variable done;
    int finished = 0;  // claimed items that ran or were skipped, under mutex
  };
  auto loop = std::make_shared<Loop>();
  loop->n = n;
  loop->body = &body;
  loop->stop = &stop;
  // Every index is claimed exactly once; body and stop are touched only for a claimed index, and
  // the caller returns only when every index is finished, so late helpers never touch them.
  auto participate = [](const std::shared_ptr<Loop>& l) {
    for (int i = l->next.fetch_add(1); i < l->n; i = l->next.fetch_add(1)) {
      if (!l->stopped.load(std::memory_order_relaxed) && (*l->stop)()) l->stopped = true;
      if (!l->stopped.load(std::memory_order_relaxed)) {
        (*l->body)(i);
        l->ran.fetch_add(1);
      }
      std::lock_guard lock(l->mutex);
      if (++l->finished == l->n) l->done.notify_all();
    }
  };
  const int helpers = std::min(size(), n - 1);
  for (int h = 0; h < helpers; ++h) Submit([loop, participate] { participate(loop); });
  participate(loop);
  std::unique_lock lock(loop->mutex);
  loop->done.wait(lock, [&] { return loop->finished == loop->n; });
  return loop->ran.load();
}

}  // namespace grasp::server
