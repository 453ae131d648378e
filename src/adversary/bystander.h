// The bystander of adversary = replay | forge (src/adversary/adversary.h, docs/security.md): a radio
// that is no member of the swarm. It hears every v1 Final on air; replay resends the Finals of the
// agents of adversary_agents to their destination adversary_delay_s later, forge sends Finals in
// their name without the swarm key. Called by the radio medium between epochs (src/engine/world.cpp),
// on one thread, in (tick, sender) order: its buffer and its stream are deterministic.
#pragma once
#include <cstdint>
#include <deque>
#include <functional>
#include <vector>

#include "../radio/peer_link.h"
#include "../radio/twr_measurement.h"
#include "uwbsim/rng.h"
#include "uwbsim/scenario.h"

namespace uwbsim {

class Bystander {
 public:
  explicit Bystander(const Scenario& s);
  /// A Final `d` (on air as `frame`) that d.sender sent to `dest`: recorded when replay targets d.sender.
  void overhear(const Scenario& s, int dest, const TwrDelivery& d, const PeerFrame& frame);
  /// The frames it sends with delivery ticks in [t0, t1), in tick order: emit(victim, delivery, frame).
  /// `estimate(j, x, y)` is what agent j broadcast last (forge: the impersonated and the victim's).
  using Emit = std::function<void(int victim, const TwrDelivery& d, const PeerFrame& frame)>;
  using Estimate = std::function<void(int agent, double& x_m, double& y_m)>;
  void inject(const Scenario& s, int64_t t0, int64_t t1, const Estimate& estimate, const Emit& emit);

 private:
  struct Captured {
    int dest;
    TwrDelivery d;
    PeerFrame frame;
  };
  std::deque<Captured> captured_;  // in delivery order
  std::vector<int64_t> next_tick_;  // per victim: the earliest tick of its next injected frame
  Rng rng_;
  int impersonate_ = 0;  // forge: round-robin over adversary_agents
  uint8_t seq_ = 0;
};

}  // namespace uwbsim
