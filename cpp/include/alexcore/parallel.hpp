// work(0) .. work(n - 1), work(0) on the calling thread and the others on
// threads of their own; the first exception a worker threw is rethrown once
// all have finished.
#pragma once

#include <algorithm>
#include <exception>
#include <functional>
#include <thread>
#include <vector>

namespace alexcore {

inline void parallel_for(int n, const std::function<void(int)>& work) {
  std::vector<std::exception_ptr> errors(std::max(n, 1));
  auto guarded = [&](int w) {
    try {
      work(w);
    } catch (...) {
      errors[w] = std::current_exception();
    }
  };
  std::vector<std::thread> threads;
  for (int w = 1; w < n; ++w) threads.emplace_back(guarded, w);
  guarded(0);
  for (auto& t : threads) t.join();
  for (auto& e : errors)
    if (e) std::rethrow_exception(e);
}

}  // namespace alexcore
