#include "safeprio/engine/batch/candidate_queue.hpp"

#include <algorithm>

namespace safeprio::engine {

std::size_t CandidateQueue::take(std::vector<Item*>& items, std::size_t max) {
  std::lock_guard lock(mutex_);
  const std::size_t n = std::min(max, waiting_.size());
  items.insert(items.end(), waiting_.begin(), waiting_.begin() + static_cast<std::ptrdiff_t>(n));
  waiting_.erase(waiting_.begin(), waiting_.begin() + static_cast<std::ptrdiff_t>(n));
  return n;
}

void CandidateQueue::wait_for_work() {
  std::unique_lock lock(mutex_);
  remote_.wait(lock, [&] { return closed_ || !waiting_.empty(); });
}

void CandidateQueue::finish(const std::vector<Item*>& items) {
  {
    std::lock_guard lock(mutex_);
    for (Item* item : items) --*item->pending;
  }
  changed_.notify_all();
}

void CandidateQueue::close() {
  {
    std::lock_guard lock(mutex_);
    closed_ = true;
  }
  remote_.notify_all();
}

bool CandidateQueue::closed() const {
  std::lock_guard lock(mutex_);
  return closed_;
}

void CandidateQueue::push(std::vector<Item>& items) {
  {
    std::lock_guard lock(mutex_);
    for (Item& item : items) waiting_.push_back(&item);
  }
  remote_.notify_all();
  changed_.notify_all();
}

void CandidateQueue::work(const int& pending, int local_slots, const std::function<void(Item&)>& run, bool wait) {
  std::unique_lock lock(mutex_);
  while (pending > 0) {
    if (local_busy_ < local_slots && !waiting_.empty()) {
      // Another batch's candidate keeps this slot busy while our own are away.
      auto it = std::find_if(waiting_.begin(), waiting_.end(), [&](const Item* i) { return i->pending == &pending; });
      if (it == waiting_.end()) it = waiting_.begin();
      Item* item = *it;
      waiting_.erase(it);
      ++local_busy_;
      lock.unlock();
      try {
        run(*item);
      } catch (...) {
        item->error = std::current_exception();
      }
      lock.lock();
      --local_busy_;
      --*item->pending;
      changed_.notify_all();
      continue;
    }
    if (!wait) return;
    changed_.wait(lock);
  }
}

}  // namespace safeprio::engine
