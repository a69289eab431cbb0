#include "sceneflow/train/batch_loader.hpp"

#include <chrono>

#include "sceneflow/core/error.hpp"

namespace sceneflow::train {

BatchLoader::BatchLoader(const ExampleSource& source, const ObjectiveConfig& objective, std::int64_t batch_size,
                         std::uint64_t seed, std::int64_t first_step, std::int64_t last_step, std::int64_t workers,
                         std::int64_t slot_begin, std::int64_t slot_end)
    : source_(source),
      objective_(objective),
      batch_size_(batch_size),
      slot_begin_(slot_begin),
      slot_end_(slot_end < 0 ? batch_size : slot_end),
      seed_(seed),
      last_step_(last_step),
      ahead_(std::max<std::int64_t>(1, workers) + 1),
      next_claim_(first_step),
      next_take_(first_step) {
  for (std::int64_t i = 0; i < std::max<std::int64_t>(1, workers); ++i) threads_.emplace_back([this] { work(); });
}

BatchLoader::~BatchLoader() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  changed_.notify_all();
  for (auto& t : threads_) t.join();
}

void BatchLoader::work() {
  while (true) {
    std::int64_t step = 0;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      changed_.wait(lock, [this] { return stop_ || (next_claim_ <= last_step_ && next_claim_ < next_take_ + ahead_); });
      if (stop_) return;
      step = next_claim_++;
    }
    Batch batch;
    std::exception_ptr error;
    try {
      const std::vector<SlotPlan> plan = training_plan(step, batch_size_, source_.dataset(), seed_, objective_);
      if (slot_begin_ == 0 && slot_end_ == batch_size_) {
        batch = source_.batch(plan, step);
      } else {
        const BatchShard shard = shard_of(plan, source_.dataset(), slot_begin_, slot_end_);
        batch = source_.batch(shard.slots, step);
        batch.slot_share = shard.slot_share;
        batch.labeled_share = shard.labeled_share;
        batch.global_labeled = shard.global_labeled;
      }
    } catch (...) {
      error = std::current_exception();
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (error) {
        failed_[step] = error;
      } else {
        ready_[step] = std::move(batch);
      }
    }
    changed_.notify_all();
  }
}

Batch BatchLoader::next() {
  const auto started = std::chrono::steady_clock::now();
  std::unique_lock<std::mutex> lock(mutex_);
  if (next_take_ > last_step_) throw core::Error("batch loader: no batch after step " + std::to_string(last_step_));
  const std::int64_t step = next_take_;
  changed_.wait(lock, [&] { return ready_.count(step) > 0 || failed_.count(step) > 0; });
  wait_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  if (const auto it = failed_.find(step); it != failed_.end()) std::rethrow_exception(it->second);
  Batch batch = std::move(ready_.at(step));
  ready_.erase(step);
  ++next_take_;
  lock.unlock();
  changed_.notify_all();
  return batch;
}

}  // namespace sceneflow::train
