// Fake DW1000 "air": implements the libdw1000 API subset of
// fakes/include/libdw1000.h for many radios at once, joined by synthetic
// times of flight from their positions, with per-radio clock offset and
// drift, delayed transmission (low 9 bits ignored, like the chip),
// collisions, seeded packet loss and corruption, and powered-off radios.
// Time is the air's integer DW tick count; MCU time (usecTimestamp) derives
// from it, so the whole host run is deterministic.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <queue>
#include <random>
#include <vector>

extern "C" {
#include "libdw1000.h"
}

namespace fake {

constexpr double kTicksPerUs = 63897.6;
constexpr double kMetersPerTick = 0.00469176397861579;
constexpr uint64_t kMask40 = 0xFFFFFFFFFFull;
constexpr uint32_t kDefaultAntennaDelayTicks = 32872;

inline int64_t UsToTicks(uint64_t us) { return static_cast<int64_t>(static_cast<double>(us) * kTicksPerUs + 0.999999); }
inline uint64_t TicksToUs(int64_t t) { return static_cast<uint64_t>(static_cast<double>(t) / kTicksPerUs); }

struct RadioConfig {
  double x_m = 0, y_m = 0;
  double clock_ppm = 0;             // drift of this radio's DW clock
  uint64_t clock_offset_ticks = 0;  // its 40-bit clock reading at air time 0
  double rx_drop_prob = 0;          // incoming frames silently lost
  double rx_corrupt_prob = 0;       // incoming frames delivered with one flipped bit (CRC-bad)
  bool powered = true;              // false: neither sends nor receives
  uint32_t antenna_delay_ticks = kDefaultAntennaDelayTicks;  // path delay added on reception
};

struct RadioStats {
  uint32_t tx_frames = 0, rx_frames = 0, rx_failed = 0, missed_not_listening = 0, late_tx = 0, collisions = 0;
};

// Something besides the air that wants to run at a given time (a protocol
// instance's timer or interrupt handler).
class Actor {
 public:
  virtual ~Actor() = default;
  virtual int64_t NextTicks() const = 0;  // INT64_MAX if nothing scheduled
  virtual void Run(int64_t now_ticks) = 0;
};

class Air {
 public:
  static Air &Get();
  void Reset(uint64_t seed);

  void Attach(dwDevice_t *dev);  // also done by dwInit
  RadioConfig &Config(dwDevice_t *dev);
  const RadioStats &Stats(dwDevice_t *dev);
  bool IrqPending(dwDevice_t *dev);
  int64_t IrqSinceTicks(dwDevice_t *dev);  // when the IRQ line went high
  uint64_t LocalClock(dwDevice_t *dev, int64_t air_ticks);

  int64_t NowTicks() const { return now_; }
  uint64_t NowUs() const { return TicksToUs(now_); }
  void AddActor(Actor *a) { actors_.push_back(a); }
  void ClearActors() { actors_.clear(); }
  // Called whenever a radio's IRQ line goes high (the deck driver's EXTI).
  std::function<void(dwDevice_t *)> on_irq;

  // Process air events and actors up to t_end; returns early (at the time of
  // the event) once stop() is true after an event.
  void RunUntil(int64_t t_end, const std::function<bool()> &stop = nullptr);
  uint32_t TotalFrames() const { return total_frames_; }

  // libdw1000 entry points (called from the extern "C" shims)
  struct Radio;
  Radio *R(dwDevice_t *dev);
  void StartTransmit(Radio *r);
  void Idle(Radio *r);

 private:
  struct Event {
    int64_t t;
    uint64_t seq;
    int kind;
    Radio *radio;
    uint64_t epoch;
    std::shared_ptr<std::vector<uint8_t>> data;
    int64_t end;
    uint64_t rx_stamp;
  };
  struct Later {
    bool operator()(const Event &a, const Event &b) const { return a.t != b.t ? a.t > b.t : a.seq > b.seq; }
  };
  void Push(Event e);
  void Process(const Event &e);
  void RaiseIrq(Radio *r);

  int64_t now_ = 0;
  uint64_t seq_ = 0;
  uint32_t total_frames_ = 0;
  std::priority_queue<Event, std::vector<Event>, Later> events_;
  std::map<dwDevice_t *, std::unique_ptr<Radio>> radios_;
  std::vector<Radio *> order_;  // attach order: deterministic iteration
  std::vector<Actor *> actors_;
  std::mt19937_64 rng_{1};
};

}  // namespace fake
