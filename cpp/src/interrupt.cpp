#include "alexcore/interrupt.hpp"

#include <atomic>
#include <chrono>
#include <thread>

namespace alexcore {

namespace {
std::atomic<bool> stop_requested{false};
std::function<bool()> poll_fn;
std::thread::id poll_thread;
// A poll takes Python's GIL: every 20 ms keeps it off the residual's cost and
// still stops well within the second a user waits.
constexpr std::chrono::milliseconds kPollInterval{20};
std::chrono::steady_clock::time_point last_poll;  // touched by poll_thread only
}  // namespace

void set_interrupt_poll(std::function<bool()> poll) {
  poll_fn = std::move(poll);
  poll_thread = std::this_thread::get_id();
}

void check_interrupt() {
  if (stop_requested.load(std::memory_order_relaxed)) throw Interrupted();
  if (!poll_fn || std::this_thread::get_id() != poll_thread) return;
  const auto now = std::chrono::steady_clock::now();
  if (now - last_poll < kPollInterval) return;
  last_poll = now;
  if (poll_fn()) {
    request_interrupt();
    throw Interrupted();
  }
}

void request_interrupt() { stop_requested.store(true, std::memory_order_relaxed); }

void clear_interrupt() { stop_requested.store(false, std::memory_order_relaxed); }

}  // namespace alexcore
