// A multi-threaded batch loader with prefetch. Worker threads build whole batches ahead of the
// consumer (at most `prefetch` ahead); batches come out in order. The order of an epoch is a
// seeded permutation, and each sample's randomness is derived from (seed, epoch, sample index),
// so the batches are the same for any worker count. A distributed run takes every world-th
// item of the (padded) order, as torch's DistributedSampler does. Starting an epoch at batch k
// resumes exactly where a checkpoint left off.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "core/config/fields.h"
#include "core/runtime/stopwatch.h"

namespace dul {

struct LoaderOptions {
  int64_t batch_size = 8;
  int workers = 2;
  int prefetch = 4;
  bool shuffle = true;
  bool drop_last = true;
  template <class V>
  void visit(V& v) {
    v("batch_size", batch_size, "samples per batch (per rank in distributed runs)");
    v("workers", workers, "loader threads");
    v("prefetch", prefetch, "batches prepared ahead of the training step");
    v("shuffle", shuffle, "shuffle the order every epoch (seeded)");
    v("drop_last", drop_last, "drop the last, incomplete batch of an epoch");
  }
  void validate() const {
    require(batch_size >= 1, "batch_size", "must be >= 1, got {}", batch_size);
    require(workers >= 1, "workers", "must be >= 1, got {}", workers);
    require(prefetch >= 1, "prefetch", "must be >= 1, got {}", prefetch);
  }
};

// The sample indices of one epoch for one rank.
std::vector<size_t> epoch_order(size_t n, uint64_t seed, int64_t epoch, bool shuffle, int rank, int world);

template <class Batch>
class BatchLoader {
 public:
  // Builds a batch from sample indices; the epoch lets it derive per-sample seeds.
  using Make = std::function<Batch(const std::vector<size_t>& indices, int64_t epoch)>;

  BatchLoader(size_t n, LoaderOptions o, uint64_t seed, Make make, int rank = 0, int world = 1)
      : n_(n), o_(o), seed_(seed), make_(std::move(make)), rank_(rank), world_(world) {}
  ~BatchLoader() { stop(); }
  BatchLoader(const BatchLoader&) = delete;
  BatchLoader& operator=(const BatchLoader&) = delete;

  int64_t batches_per_epoch() const {
    const int64_t per_rank = static_cast<int64_t>((n_ + world_ - 1) / world_);
    return o_.drop_last ? per_rank / o_.batch_size : (per_rank + o_.batch_size - 1) / o_.batch_size;
  }

  void start_epoch(int64_t epoch, int64_t first_batch = 0) {
    stop();
    order_ = epoch_order(n_, seed_, epoch, o_.shuffle, rank_, world_);
    epoch_ = epoch;
    total_ = batches_per_epoch();
    next_make_ = first_batch;
    next_take_ = first_batch;
    ready_.clear();
    error_ = nullptr;
    stopping_ = false;
    for (int w = 0; w < o_.workers; ++w) workers_.emplace_back([this] { work(); });
  }

  // The next batch of the epoch, or nullopt at its end. Rethrows a worker's exception.
  std::optional<Batch> next() {
    const auto t0 = std::chrono::steady_clock::now();
    std::unique_lock<std::mutex> lock(mu_);
    if (next_take_ >= total_) return std::nullopt;
    cv_.wait(lock, [&] { return error_ || ready_.count(next_take_); });
    wait_s_ += seconds_since(t0);
    if (error_) std::rethrow_exception(error_);
    Batch b = std::move(ready_.at(next_take_));
    ready_.erase(next_take_);
    ++next_take_;
    cv_.notify_all();
    return b;
  }

  int64_t epoch() const { return epoch_; }
  int64_t position() const { return next_take_; }  // batches taken so far in this epoch
  double wait_seconds() const { return wait_s_; }

 private:
  void work() {
    while (true) {
      int64_t b;
      {
        std::unique_lock<std::mutex> lock(mu_);
        cv_.wait(lock,
                 [&] { return stopping_ || error_ || next_make_ >= total_ || next_make_ < next_take_ + o_.prefetch; });
        if (stopping_ || error_ || next_make_ >= total_) return;
        b = next_make_++;
      }
      try {
        const size_t begin = static_cast<size_t>(b * o_.batch_size);
        const size_t end = std::min(order_.size(), begin + static_cast<size_t>(o_.batch_size));
        std::vector<size_t> idx(order_.begin() + static_cast<long>(begin), order_.begin() + static_cast<long>(end));
        Batch batch = make_(idx, epoch_);
        std::lock_guard<std::mutex> lock(mu_);
        ready_.emplace(b, std::move(batch));
      } catch (...) {
        std::lock_guard<std::mutex> lock(mu_);
        if (!error_) error_ = std::current_exception();
      }
      cv_.notify_all();
    }
  }

  void stop() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      stopping_ = true;
    }
    cv_.notify_all();
    for (auto& t : workers_) t.join();
    workers_.clear();
  }

  size_t n_;
  LoaderOptions o_;
  uint64_t seed_;
  Make make_;
  int rank_, world_;
  std::vector<size_t> order_;
  int64_t epoch_ = 0, total_ = 0, next_make_ = 0, next_take_ = 0;
  std::map<int64_t, Batch> ready_;
  std::exception_ptr error_;
  bool stopping_ = false;
  double wait_s_ = 0;
  std::mutex mu_;
  std::condition_variable cv_;
  std::vector<std::thread> workers_;
};

}  // namespace dul
