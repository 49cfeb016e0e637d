// The persistent pool behind parallelFor (parallel.h).
#include "monoscope/parallel.h"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace monoscope {

namespace {

// One parallelFor call: its items and the workers it still accepts.
struct Loop {
  const std::function<void(std::size_t)>* f = nullptr;
  std::size_t n = 0;
  std::atomic<std::size_t> next{0};
  int open = 0;    // workers that may still join (pool mutex)
  int active = 0;  // workers inside the loop (pool mutex)
  std::mutex errorMutex;
  std::exception_ptr error;

  void run() {
    for (std::size_t i = next.fetch_add(1); i < n; i = next.fetch_add(1)) {
      try {
        (*f)(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(errorMutex);
        if (!error) error = std::current_exception();
        next.store(n);
      }
    }
  }
};

class Pool {
 public:
  ~Pool() {
    {
      std::lock_guard<std::mutex> lock(m_);
      stop_ = true;
    }
    wake_.notify_all();
    for (auto& t : threads_) t.join();
  }

  void run(Loop& loop, int helpers) {
    {
      std::lock_guard<std::mutex> lock(m_);
      while (static_cast<int>(threads_.size()) < helpers) threads_.emplace_back([this] { work(); });
      loop.open = helpers;
      loops_.push_back(&loop);
    }
    if (helpers == 1)
      wake_.notify_one();
    else
      wake_.notify_all();
    loop.run();
    std::unique_lock<std::mutex> lock(m_);
    // No new worker may join once the caller has seen every item claimed.
    if (loop.open > 0) loops_.erase(std::find(loops_.begin(), loops_.end(), &loop));
    loop.open = 0;
    done_.wait(lock, [&] { return loop.active == 0; });
  }

 private:
  void work() {
    std::unique_lock<std::mutex> lock(m_);
    for (;;) {
      wake_.wait(lock, [this] { return stop_ || !loops_.empty(); });
      if (stop_) return;
      Loop* loop = loops_.front();
      if (--loop->open == 0) loops_.pop_front();
      ++loop->active;
      lock.unlock();
      loop->run();
      lock.lock();
      if (--loop->active == 0) done_.notify_all();
    }
  }

  std::mutex m_;
  std::condition_variable wake_, done_;
  std::deque<Loop*> loops_;  // loops that accept workers, oldest first
  std::vector<std::thread> threads_;
  bool stop_ = false;
};

Pool& pool() {
  static Pool p;
  return p;
}

}  // namespace

void parallelFor(std::size_t n, int threads, const std::function<void(std::size_t)>& f) {
  const std::size_t helpers =
      threads <= 1 || n <= 1 ? 0 : std::min<std::size_t>(static_cast<std::size_t>(threads), n) - 1;
  if (helpers == 0) {
    for (std::size_t i = 0; i < n; ++i) f(i);
    return;
  }
  Loop loop;
  loop.f = &f;
  loop.n = n;
  pool().run(loop, static_cast<int>(helpers));
  if (loop.error) std::rethrow_exception(loop.error);
}

}  // namespace monoscope
