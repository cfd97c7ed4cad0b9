#pragma once
// Internal: a fixed set of worker threads that run the indices of one loop (not installed).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace pathopt::detail {

//! The threads an option asks for: 0 = one per core (std::thread::hardware_concurrency), else itself.
inline int thread_count(int requested) {
    if (requested > 0) return requested;
    return std::max(1u, std::thread::hardware_concurrency());
}

//! `threads - 1` workers plus the calling thread. run(n, fn) calls fn(i, worker) for every i in [0, n),
//! handing indices out in increasing order to whichever thread is free; `worker` in [0, size()) names
//! the thread (0 is the caller), so that per-thread scratch can be indexed by it. What fn computes must
//! not depend on which thread ran it. The first exception stops the hand-out and is rethrown by run().
//! With `poll`, the caller takes no index: it calls poll() every `interval` until the workers are done
//! (progress reports and Ctrl-C stay on the calling thread).
class ThreadPool {
public:
    explicit ThreadPool(int threads) : size_(std::max(1, threads)) {
        for (int w = 1; w < size_; ++w) workers_.emplace_back([this, w] { work(w); });
    }
    ~ThreadPool() {
        {
            std::lock_guard<std::mutex> lock(mutex_);
            quit_ = true;
        }
        wake_.notify_all();
        for (auto& t : workers_) t.join();
    }
    ThreadPool(const ThreadPool&) = delete;
    ThreadPool& operator=(const ThreadPool&) = delete;

    int size() const { return size_; }

    void run(int n, const std::function<void(int index, int worker)>& fn,
             const std::function<void()>& poll = {}, std::chrono::milliseconds interval = std::chrono::milliseconds(10)) {
        if (n <= 0) return;
        if (size_ == 1 || (!poll && n == 1)) {  // no worker (poll is then not called)
            for (int i = 0; i < n; ++i) fn(i, 0);
            return;
        }
        {
            std::lock_guard<std::mutex> lock(mutex_);
            job_ = &fn;
            n_ = n;
            next_.store(0);
            error_ = nullptr;
            busy_ = size_ - 1;
            ++generation_;
        }
        wake_.notify_all();
        if (!poll) take(0);
        std::unique_lock<std::mutex> lock(mutex_);
        if (poll) {
            while (!done_.wait_for(lock, interval, [this] { return busy_ == 0; })) {
                lock.unlock();
                try {
                    poll();
                } catch (...) {
                    lock.lock();
                    if (!error_) error_ = std::current_exception();
                    next_.store(n_);
                    continue;
                }
                lock.lock();
            }
        } else {
            done_.wait(lock, [this] { return busy_ == 0; });
        }
        job_ = nullptr;
        if (error_) std::rethrow_exception(error_);
    }

private:
    void take(int worker) {
        for (;;) {
            const int i = next_.fetch_add(1);
            if (i >= n_) return;
            try {
                (*job_)(i, worker);
            } catch (...) {
                std::lock_guard<std::mutex> lock(mutex_);
                if (!error_) error_ = std::current_exception();
                next_.store(n_);
            }
        }
    }
    void work(int worker) {
        unsigned long seen = 0;
        for (;;) {
            {
                std::unique_lock<std::mutex> lock(mutex_);
                wake_.wait(lock, [&] { return quit_ || generation_ != seen; });
                if (quit_) return;
                seen = generation_;
            }
            take(worker);
            {
                std::lock_guard<std::mutex> lock(mutex_);
                --busy_;
            }
            done_.notify_one();
        }
    }

    const int size_;
    std::vector<std::thread> workers_;
    std::mutex mutex_;
    std::condition_variable wake_, done_;
    const std::function<void(int, int)>* job_ = nullptr;
    int n_ = 0;
    std::atomic<int> next_{0};
    int busy_ = 0;
    unsigned long generation_ = 0;
    bool quit_ = false;
    std::exception_ptr error_;
};

}  // namespace pathopt::detail
