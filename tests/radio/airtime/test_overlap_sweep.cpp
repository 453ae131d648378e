// The medium's overlap sweep (src/radio/airtime/overlap_sweep.h) against the rule it implements, by brute
// force over every pair of frames: random swarms with ties in start time, frames of any length (zero
// too), several frames per sender, decided and undecided frames.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

#include "radio/airtime/overlap_sweep.h"

namespace uwbsim::airtime {
namespace {

struct Frame {
  double start_s, end_s;
  int sender;
  std::vector<uint32_t> rx;
  bool decided;
};

// The rule: in sweep order, a before b overlap when a.end > b.start; a reception is kOtherOverlap when
// another frame its receiver hears overlaps it, kOwnOverlap when a frame its receiver sends does.
std::vector<std::vector<uint8_t>> brute(const std::vector<Frame>& f) {
  std::vector<std::vector<uint8_t>> m(f.size());
  for (size_t i = 0; i < f.size(); ++i) {
    m[i].assign(f[i].rx.size(), 0);
    if (!f[i].decided) continue;
    for (size_t q = 0; q < f[i].rx.size(); ++q) {
      const uint32_t r = f[i].rx[q];
      for (size_t j = 0; j < f.size(); ++j) {
        if (j == i) continue;
        const bool overlap = j < i ? f[j].end_s > f[i].start_s : f[i].end_s > f[j].start_s;
        if (!overlap) continue;
        if (f[j].sender == static_cast<int>(r)) m[i][q] |= kOwnOverlap;
        if (std::find(f[j].rx.begin(), f[j].rx.end(), r) != f[j].rx.end()) m[i][q] |= kOtherOverlap;
      }
    }
  }
  return m;
}

std::vector<Frame> random_frames(std::mt19937_64& g, int agents, int frames, double span_s, double max_len_s) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Frame> f;
  for (int i = 0; i < frames; ++i) {
    Frame x;
    // Starts on a coarse grid half of the time: ties in start between senders (and zero gaps).
    x.start_s = u(g) < 0.5 ? std::floor(u(g) * 20) * span_s / 20 : u(g) * span_s;
    const double len = u(g) < 0.1 ? 0.0 : u(g) * max_len_s;
    x.end_s = x.start_s + len;
    x.sender = static_cast<int>(g() % static_cast<uint64_t>(agents));
    for (int r = 0; r < agents; ++r)
      if (r != x.sender && u(g) < 0.6) x.rx.push_back(static_cast<uint32_t>(r));
    x.decided = u(g) < 0.7;
    f.push_back(x);
  }
  std::stable_sort(f.begin(), f.end(), [](const Frame& a, const Frame& b) {
    return a.start_s != b.start_s ? a.start_s < b.start_s : a.sender < b.sender;
  });
  return f;
}

TEST(OverlapSweep, MarksWhatEveryPairOfFramesSaysOnRandomSwarms) {
  std::mt19937_64 g(23);
  OverlapSweep sweep;  // reused: nothing may carry over from one run to the next
  int marked = 0, own = 0, other = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const int agents = 2 + static_cast<int>(g() % 9);
    const std::vector<Frame> f = random_frames(g, agents, 1 + static_cast<int>(g() % 40), 1e-3, trial % 2 ? 3e-4 : 2e-3);
    std::vector<std::vector<uint8_t>> got(f.size());
    std::vector<SweepFrame> in;
    for (size_t i = 0; i < f.size(); ++i) {
      got[i].assign(f[i].rx.size(), 0);
      in.push_back({f[i].start_s, f[i].end_s, f[i].sender, f[i].rx.data(), static_cast<uint32_t>(f[i].rx.size()),
                    f[i].decided ? got[i].data() : nullptr});
    }
    sweep.run(in, static_cast<size_t>(agents));
    const auto want = brute(f);
    for (size_t i = 0; i < f.size(); ++i) {
      ASSERT_EQ(got[i], want[i]) << "trial " << trial << " frame " << i;
      for (uint8_t m : want[i]) {
        marked += m != 0;
        own += (m & kOwnOverlap) != 0;
        other += (m & kOtherOverlap) != 0;
      }
    }
  }
  // The trials exercise both marks, alone and together, and clean receptions.
  EXPECT_GT(own, 100);
  EXPECT_GT(other, 100);
  EXPECT_GT(marked, 1000);
}

TEST(OverlapSweep, ALaterOwnFrameAndAnEarlierLongFrameMarkEveryReceptionStillOnAir) {
  // Agent 2 hears 0's long frame and then 1's short frame inside it; it starts sending inside both:
  // both receptions half duplex (not only the last), and both collided.
  std::vector<uint32_t> to2 = {2};
  std::vector<uint8_t> m0(1, 0), m1(1, 0);
  std::vector<SweepFrame> in = {{0.0, 10.0, 0, to2.data(), 1, m0.data()},
                                {1.0, 2.0, 1, to2.data(), 1, m1.data()},
                                {1.5, 3.0, 2, nullptr, 0, nullptr}};
  OverlapSweep sweep;
  sweep.run(in, 3);
  EXPECT_EQ(m0[0], kOwnOverlap | kOtherOverlap);
  EXPECT_EQ(m1[0], kOwnOverlap | kOtherOverlap);
  // A frame that ends as the next starts overlaps nothing; undecided frames mark but are not marked.
  std::vector<uint8_t> a(1, 0), b(1, 0);
  in = {{0.0, 1.0, 0, to2.data(), 1, a.data()}, {1.0, 2.0, 1, to2.data(), 1, b.data()}};
  sweep.run(in, 3);
  EXPECT_EQ(a[0], 0);
  EXPECT_EQ(b[0], 0);
  in = {{0.0, 1.5, 0, to2.data(), 1, nullptr}, {1.0, 2.0, 1, to2.data(), 1, b.data()}};
  sweep.run(in, 3);
  EXPECT_EQ(b[0], kOtherOverlap);
}

}  // namespace
}  // namespace uwbsim::airtime
