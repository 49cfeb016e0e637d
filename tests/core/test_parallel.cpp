// parallelFor (parallel.h): every item runs once at every thread count, results do not depend
// on the thread count, nested and concurrent calls finish, and an exception reaches the caller.
#include <atomic>
#include <cstdint>
#include <stdexcept>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "monoscope/parallel.h"
#include "monoscope/rng.h"

using namespace monoscope;

namespace {

std::vector<std::uint64_t> draws(std::size_t n, int threads) {
  std::vector<std::uint64_t> out(n);
  parallelFor(n, threads, [&](std::size_t i) {
    Rng r = Rng(7).split(i);
    std::uint64_t x = 0;
    for (int k = 0; k < 100; ++k) x ^= r.nextU64();
    out[i] = x;
  });
  return out;
}

TEST(ParallelFor, EveryItemRunsExactlyOnceAtEveryThreadCount) {
  for (int threads : {0, 1, 2, 3, 8}) {
    for (std::size_t n : {0, 1, 2, 7, 1000}) {
      std::vector<std::atomic<int>> hits(n);
      parallelFor(n, threads, [&](std::size_t i) { ++hits[i]; });
      for (std::size_t i = 0; i < n; ++i) EXPECT_EQ(hits[i].load(), 1) << n << " " << threads;
    }
  }
}

TEST(ParallelFor, ResultDoesNotDependOnTheThreadCount) {
  const auto one = draws(5000, 1);
  EXPECT_EQ(draws(5000, 2), one);
  EXPECT_EQ(draws(5000, 4), one);
}

TEST(ParallelFor, OneThreadRunsInOrderOnTheCaller) {
  std::vector<std::size_t> order;
  const auto caller = std::this_thread::get_id();
  parallelFor(50, 1, [&](std::size_t i) {
    EXPECT_EQ(std::this_thread::get_id(), caller);
    order.push_back(i);
  });
  ASSERT_EQ(order.size(), 50u);
  for (std::size_t i = 0; i < order.size(); ++i) EXPECT_EQ(order[i], i);
}

TEST(ParallelFor, NestedCallsFinish) {
  std::atomic<long> sum{0};
  parallelFor(8, 2, [&](std::size_t i) {
    parallelFor(100, 2, [&](std::size_t j) { sum += static_cast<long>(i * 100 + j); });
  });
  EXPECT_EQ(sum.load(), 799L * 800L / 2L);
}

TEST(ParallelFor, ConcurrentCallersShareThePool) {
  std::vector<std::vector<std::uint64_t>> results(4);
  std::vector<std::thread> callers;
  for (int c = 0; c < 4; ++c)
    callers.emplace_back([&results, c] { results[static_cast<std::size_t>(c)] = draws(3000, 3); });
  for (auto& t : callers) t.join();
  const auto ref = draws(3000, 1);
  for (const auto& r : results) EXPECT_EQ(r, ref);
}

TEST(ParallelFor, TheFirstExceptionReachesTheCallerAndThePoolGoesOn) {
  EXPECT_THROW(parallelFor(1000, 2,
                           [](std::size_t i) {
                             if (i == 10) throw std::runtime_error("item 10");
                           }),
               std::runtime_error);
  EXPECT_EQ(draws(100, 2), draws(100, 1));
}

}  // namespace
