// Which receptions overlap something at their receiver (issue 23's air-time medium, air_medium.h): one
// pass over the frames in sweep order with O(1) work per reception and a fixed 48 B state per agent,
// no list of the frames on air.
//
// The rule (what the medium decides): frame g at receiver r is marked kOtherOverlap when another frame
// heard at r overlaps it, kOwnOverlap when a frame r sends overlaps it (half duplex); frames a before b
// in sweep order overlap when a.end_s > b.start_s. Only the receptions of the decided frames are
// marked; the others only mark. The sweep order is (start, sender), so its starts never decrease.
//
// Why O(1) suffices: (1) what g overlaps of the earlier frames at r is decided by the largest end among
// them (heard, and sent by r); (2) g is overlapped by a later frame heard at r exactly when the next
// reception at r starts before g ends (it starts first among the later ones), and that one, when its
// turn comes, marks its predecessor at r; the earlier receptions still on air then overlap that
// predecessor too (it started inside them), so they carry the mark already; (3) g is overlapped by a
// later frame r sends exactly when r's next frame in sweep order starts before g ends: known at g's turn,
// since every frame of the sweep is known before it begins.
#pragma once
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

namespace uwbsim::airtime {

enum : uint8_t { kOwnOverlap = 1, kOtherOverlap = 2 };

/// One frame of the sweep: when, who sent it, its receivers (agent ids < the sweep's agent count) and,
/// for a decided frame, where its receptions' marks go (mark[q] for rx[q]; null for the others).
struct SweepFrame {
  double start_s = 0, end_s = 0;
  int sender = 0;
  const uint32_t* rx = nullptr;
  uint32_t n_rx = 0;
  uint8_t* mark = nullptr;
};

class OverlapSweep {
 public:
  /// Ors kOwnOverlap / kOtherOverlap into the marks of the decided frames' receptions. `frames` in
  /// sweep order ((start_s, sender), ascending); agents are 0 .. n_agents - 1.
  void run(const std::vector<SweepFrame>& frames, size_t n_agents);

 private:
  static constexpr uint32_t kNone = std::numeric_limits<uint32_t>::max();
  struct Agent {  // at one agent, over the frames swept so far
    double heard_end_s;      // the largest end of the frames it heard (-inf: none)
    double last_end_s;       // the end of the last frame it heard
    double own_end_s;        // the largest end of the frames it sent
    double next_own_start_s; // the start of its next frame in sweep order (+inf: none)
    uint8_t* last_mark;      // the last frame it heard, if decided: that reception's mark
    uint32_t next_own;       // the sweep position of its next frame (kNone)
  };
  std::vector<Agent> at_;
  std::vector<uint32_t> next_same_;  // per sweep position: the same sender's next position (kNone)
};

}  // namespace uwbsim::airtime
