// Test harness: several uwb_peer_twr_t instances, each on its own fake
// DW1000, joined in the fake air. Each agent runs its interrupt handler a
// fixed latency after its IRQ line rises and its timer at the first FreeRTOS
// tick (1 ms) at or after the engine's deadline, like the deck task on the
// Crazyflie; reading its estimate may take time (the Kalman mutex).
#pragma once

#include <climits>
#include <cmath>
#include <functional>
#include <memory>
#include <vector>

#include "fake_air.hpp"

extern "C" {
#include "uwb_peer_twr.h"
}

namespace fake {

constexpr uint64_t kIrqLatencyUs = 150;  // EXTI -> task -> SPI read on the real deck

// Firmware with authenticated frames (issue 24). The fakes also build against
// an older firmware tree (scripts/regressions_vs_old.sh), whose engine has no key.
#if __has_include("uwb_auth.h")
#define FAKE_SWARM_AUTH 1
#endif

#ifdef FAKE_SWARM_AUTH
// The swarm key of the fake swarms (uwb_auth.h): bytes 0x10 .. 0x1f.
inline std::vector<uint8_t> TestSwarmKeyBytes() {
  std::vector<uint8_t> b(UWB_AUTH_KEY_BYTES);
  for (unsigned i = 0; i < UWB_AUTH_KEY_BYTES; i++) b[i] = static_cast<uint8_t>(0x10u + i);
  return b;
}
inline uwb_auth_key_t TestSwarmKey() {
  uwb_auth_key_t k;
  uwb_auth_key_from_bytes(&k, TestSwarmKeyBytes().data());
  return k;
}
#endif

struct SimAgent : Actor {
  dwDevice_t dev{};
  uwb_peer_twr_t twr{};
  uwb_peer_twr_config_t cfg{};
  uwb_pos_estimate_t est{};
  float z_m = 0.5f;
  bool has_estimate = true;
  std::vector<distanceMeasurement_t> fused;
  int64_t irq_due = INT64_MAX;
  bool started = false;
  uint64_t tick_us = 1000;          // timer granularity (0: exact deadlines)
  uint64_t estimate_wait_us = 0;    // time get_estimate blocks (Kalman mutex held)
  uwb_pw_link_t pw{};               // pairwise factors (scheme 4)
#ifdef UWB_PROTOCOL_BROADCAST
  uwb_sr_t sr{};                    // broadcast table (cfg.protocol = UWB_PROTOCOL_BROADCAST)
#endif
#ifdef FAKE_SWARM_AUTH
  uwb_auth_key_t key = TestSwarmKey();  // swarm key given at Start (an attacker's test may change it)
#endif
  // The frame-counter reservation the deck driver keeps in persistent storage
  // (uwb_auth.h): a (re)start begins at it and reserves the next block before
  // using it, so a rebooted agent's counters never repeat. persist = false:
  // an agent that forgets it (starts at 1 again after a reboot).
  uint32_t stored_ctr = 1;
  bool persist = true;
  // Optional own filter (a test's fake Kalman): where the estimate comes from
  // and where fused measurements go, instead of `est` / `fused` alone.
  std::function<bool(uwb_pos_estimate_t *, float *)> estimate_fn;
  std::function<void(const distanceMeasurement_t &)> on_fused;
  // The estimator's queue (upstream: 20 entries, dropped silently when full):
  // queue_full (if set) says it is full now; drops are counted here.
  std::function<bool()> queue_full;
  uint32_t queue_drops = 0;
  // Pairwise own halves with the anchor relative to the estimate (rel) and
  // absolute (abs); if set, takes them instead of on_fused (e.g. to apply
  // them later, as upstream's next filter iteration does).
  std::function<void(const distanceMeasurement_t &rel, const distanceMeasurement_t &abs)> on_pairwise;

  static bool GetEstimate(void *ctx, uwb_pos_estimate_t *e, float *z) {
    auto *a = static_cast<SimAgent *>(ctx);
    if (a->estimate_wait_us > 0) {
      Air::Get().AdvanceAirOnly(Air::Get().NowTicks() + UsToTicks(a->estimate_wait_us));
    }
    if (a->estimate_fn) return a->estimate_fn(e, z);
    *e = a->est;
    *z = a->z_m;
    return a->has_estimate;
  }
  static void Enqueue(void *ctx, const distanceMeasurement_t *m) {
    auto *a = static_cast<SimAgent *>(ctx);
    if (a->queue_full && a->queue_full()) {  // upstream drops it; the caller is not told
      a->queue_drops++;
      return;
    }
    a->fused.push_back(*m);
    if (a->on_fused) a->on_fused(*m);
  }
  static bool EnqueuePairwise(void *ctx, const distanceMeasurement_t *rel, const distanceMeasurement_t *abs) {
    auto *a = static_cast<SimAgent *>(ctx);
    if (a->queue_full && a->queue_full()) {
      a->queue_drops++;
      return false;
    }
    if (!a->on_pairwise) {
      a->fused.push_back(*abs);
      if (a->on_fused) a->on_fused(*abs);  // applied at once: relative and absolute agree
      return true;
    }
    a->fused.push_back(*abs);
    a->on_pairwise(*rel, *abs);
    return true;
  }
#if defined(UWB_PEER_TWR_OPS_HAS_DISTANCE_SCALED)
  // Scheme ci: the distance and the covariance scale the estimator applies after it (1 / omega).
  std::vector<float> fused_cov_scale;
  static void EnqueueScaled(void *ctx, const distanceMeasurement_t *m, float cov_scale) {
    auto *a = static_cast<SimAgent *>(ctx);
    if (a->queue_full && a->queue_full()) {
      a->queue_drops++;
      return;
    }
    a->fused.push_back(*m);
    a->fused_cov_scale.push_back(cov_scale);
    if (a->on_fused) a->on_fused(*m);
  }
#endif
  static const uwb_peer_twr_ops_t *Ops() {
#if defined(UWB_PEER_TWR_OPS_HAS_DISTANCE_SCALED)  // the fake filter is 2-D: no whole-filter snapshot
    static const uwb_peer_twr_ops_t ops{&SimAgent::GetEstimate, &SimAgent::Enqueue, &SimAgent::EnqueuePairwise,
                                        nullptr, nullptr, &SimAgent::EnqueueScaled};
#elif defined(UWB_PEER_TWR_OPS_HAS_KALMAN)  // the fake filter is 2-D: no whole-filter snapshot, the distance hand-off
    static const uwb_peer_twr_ops_t ops{&SimAgent::GetEstimate, &SimAgent::Enqueue, &SimAgent::EnqueuePairwise,
                                        nullptr, nullptr};
#elif defined(UWB_PEER_TWR_OPS_HAS_ENQUEUE_PAIRWISE)
    static const uwb_peer_twr_ops_t ops{&SimAgent::GetEstimate, &SimAgent::Enqueue, &SimAgent::EnqueuePairwise};
#else  // an engine before the pairwise hook (scripts/regressions_vs_old.sh): every half through Enqueue
    static const uwb_peer_twr_ops_t ops{&SimAgent::GetEstimate, &SimAgent::Enqueue};
#endif
    return &ops;
  }

  void Start() {
#ifdef UWB_PROTOCOL_BROADCAST
    uwb_peer_twr_init_ex(&twr, &dev, Ops(), this, &cfg, Air::Get().NowUs(), &pw, &sr);
#else  // an engine before the broadcast protocol (scripts/regressions_vs_old.sh)
    uwb_peer_twr_init_pw(&twr, &dev, Ops(), this, &cfg, Air::Get().NowUs(), &pw);
#endif
#ifdef FAKE_SWARM_AUTH
    const uint32_t start = persist ? stored_ctr : 1u;
    stored_ctr = start + UWB_AUTH_CTR_RESERVE;  // written before the block is used
    uwb_peer_twr_set_auth(&twr, &key, start, stored_ctr, Air::Get().NowUs());
#endif
    started = true;
  }
  void SetConfig() { uwb_peer_twr_set_config(&twr, &cfg, Air::Get().NowUs()); }

  int64_t NextTicks() const override {
    if (!started) return INT64_MAX;
    uint64_t due_us = uwb_peer_twr_next_deadline_us(&twr);
    if (tick_us > 0) due_us = (due_us + tick_us - 1) / tick_us * tick_us;
    const int64_t t = UsToTicks(due_us);
    return irq_due < t ? irq_due : t;
  }
  void Run(int64_t now) override {
    const uint64_t now_us = TicksToUs(now);
#ifdef FAKE_SWARM_AUTH
    if (twr.auth.tx.next + UWB_AUTH_CTR_RESERVE / 2u >= twr.auth.tx.limit) {  // as the driver extends it
      stored_ctr = twr.auth.tx.limit + UWB_AUTH_CTR_RESERVE;
      uwb_peer_twr_extend_ctr(&twr, stored_ctr);
    }
#endif
    if (irq_due <= now) {
      irq_due = INT64_MAX;
      uwb_peer_twr_handle_interrupt(&twr, now_us);
      if (Air::Get().IrqPending(&dev)) irq_due = now + UsToTicks(kIrqLatencyUs);
    } else {
      uwb_peer_twr_on_timer(&twr, now_us);
    }
  }
};

class Swarm {
 public:
  // n agents on a circle of radius_m around the origin, all on channel 5.
  Swarm(int n, uwb_scheme_t scheme, float rate_hz, double radius_m = 3.0, uint64_t seed = 1) {
    Air &air = Air::Get();
    air.Reset(seed);
    for (int i = 0; i < n; i++) {
      auto a = std::make_unique<SimAgent>();
      dwInit(&a->dev, nullptr);
      dwSetChannel(&a->dev, CHANNEL_5);
      RadioConfig &rc = air.Config(&a->dev);
      const double th = 2.0 * 3.14159265358979 * i / n;
      rc.x_m = radius_m * std::cos(th);
      rc.y_m = radius_m * std::sin(th);
      a->est = uwb_pos_estimate_t{static_cast<float>(rc.x_m), static_cast<float>(rc.y_m), 0.01f, 0.0f, 0.01f};
      a->cfg = uwb_peer_twr_config_t{};  // members by name: later trees add fields (protocol, period)
      a->cfg.enabled = 1;
      a->cfg.scheme = static_cast<uint8_t>(scheme);
      a->cfg.agent_id = static_cast<uint8_t>(i);
      a->cfg.n_agents = static_cast<uint8_t>(n);
      a->cfg.rate_hz = rate_hz;
      a->cfg.sigma_twr_m = 0.16f;
      a->cfg.antenna_delay_ticks = kDefaultAntennaDelayTicks;
      air.AddActor(a.get());
      agents_.push_back(std::move(a));
    }
    air.on_irq = [this](dwDevice_t *dev) { OnIrq(dev); };
  }
  ~Swarm() {
    Air::Get().ClearActors();
    Air::Get().on_irq = nullptr;
  }
  SimAgent &operator[](int i) { return *agents_[static_cast<size_t>(i)]; }
  int size() const { return static_cast<int>(agents_.size()); }
  void StartAll() {
    for (auto &a : agents_) a->Start();
  }
  void RunForMs(double ms) { Air::Get().RunUntil(Air::Get().NowTicks() + UsToTicks(static_cast<uint64_t>(ms * 1000))); }
  // Devices not in the swarm (the deck-B driver) get their IRQ here.
  std::function<void(dwDevice_t *)> foreign_irq;

 private:
  void OnIrq(dwDevice_t *dev) {
    for (auto &a : agents_) {
      if (&a->dev == dev) {
        const int64_t due = Air::Get().NowTicks() + UsToTicks(kIrqLatencyUs);
        if (due < a->irq_due) a->irq_due = due;
        return;
      }
    }
    if (foreign_irq) foreign_irq(dev);
  }
  std::vector<std::unique_ptr<SimAgent>> agents_;
};

}  // namespace fake
