// Fake DW1000 "air": implements the libdw1000 API subset of
// fakes/include/libdw1000.h for many radios at once, joined by synthetic
// times of flight from their positions, with per-radio clock offset and
// drift, delayed transmission (low 9 bits ignored, like the chip),
// collisions, seeded packet loss and corruption, and powered-off radios.
// What breaks on hardware is modelled too:
//  * SYS_STATUS bits latch whatever SYS_MASK says; only masked-in bits raise
//    the IRQ line (rising edge only); dwSetDefaults masks RX-failed like
//    libdw1000 does; dwHandleInterrupt keeps libdw1000's branch order (failed
//    before received, clearing all RX status), so a latched error drops the
//    next good frame; after an RX error the receiver re-enables itself
//    (libdw1000 sets RXAUTR);
//  * a delayed TX whose time has passed sets HPDWARN and waits for the 40-bit
//    clock to wrap (~17 s) unless the chip is idled;
//  * for a radio with SPI ops (the deck-B driver's), every libdw1000 call
//    makes the SPI transactions the real library makes, through the driver's
//    ops, so they take bus time (fake_platform.cpp) and reach a register file
//    (DEV_ID, SYS_MASK, SYS_STATUS, CHAN_CTRL) that a power glitch resets.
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
constexpr uint32_t kDefaultAntennaDelayTicks = 32951;  // the path delay of a stock deck (upstream LOCODECK_ANTENNA_DELAY)

inline int64_t UsToTicks(uint64_t us) { return static_cast<int64_t>(static_cast<double>(us) * kTicksPerUs + 0.999999); }
inline uint64_t TicksToUs(int64_t t) { return static_cast<uint64_t>(static_cast<double>(t) / kTicksPerUs); }

struct RadioConfig {
  double x_m = 0, y_m = 0;
  double clock_ppm = 0;             // drift of this radio's DW clock
  uint64_t clock_offset_ticks = 0;  // its 40-bit clock reading at air time 0
  double rx_drop_prob = 0;          // incoming frames silently lost
  double rx_corrupt_prob = 0;       // incoming frames delivered with one flipped bit (CRC-bad)
  double rx_fcs_error_prob = 0;     // incoming frames failing the chip's FCS check (RX failed)
  bool powered = true;              // false: neither sends nor receives
  uint32_t antenna_delay_ticks = kDefaultAntennaDelayTicks;  // path delay added on reception
  bool miso_floating = false;       // SPI broken: every read returns 0xFF
  uint64_t txstrt_stall_us = 0;     // bus stall (deck A) between TX_FCTRL and TXSTRT of delayed TXs
  double rx_stamp_sigma_ticks = 0;  // Gaussian jitter of this radio's RX timestamps (range noise), seeded
};

struct RadioStats {
  uint32_t tx_frames = 0, rx_frames = 0, rx_failed = 0, missed_not_listening = 0, late_tx = 0, collisions = 0;
  uint32_t dropped_by_latched_error = 0;  // good frames lost in dwHandleInterrupt's failed branch
  uint32_t explicit_idles = 0;  // dwIdle calls made by the firmware itself (libdw1000's own TRXOFFs not counted)
};

// SYS_STATUS / SYS_MASK bits (DW1000 user manual 7.2.17-18).
constexpr uint32_t kStSent = 1u << 7, kStRxDone = 1u << 13, kStRxFail = 1u << 15, kStRxTimeout = 1u << 17,
                   kStHpdWarn = 1u << 27;
constexpr uint32_t kIrqBits = kStSent | kStRxDone | kStRxFail | kStRxTimeout;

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
  bool WaitingForWrap(dwDevice_t *dev);  // a late delayed TX is pending (HPDWARN)
  uint32_t Mask(dwDevice_t *dev);        // SYS_MASK in force
  void PowerGlitch(dwDevice_t *dev);     // chip reset: registers back to power-on values
  // Advance time processing air events only (no actor runs): a CPU busy in
  // SPI or waiting for a mutex while the radios carry on.
  void AdvanceAirOnly(int64_t t_end);
  // SPI transfer to the chip selected by the current libdw1000 call.
  void ChipSpi(const uint8_t *tx, uint8_t *rx, size_t len);
  struct Radio;
  Radio *spi_target = nullptr;
  bool SpiTargetFloating();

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
  bool InActor() const { return in_actor_; }  // inside an actor's Run (RunUntil must not re-enter)

  // libdw1000 entry points (called from the extern "C" shims)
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
  void RaiseIrq(Radio *r, uint32_t bit);

  int64_t now_ = 0;
  uint64_t seq_ = 0;
  bool in_actor_ = false;
  uint32_t total_frames_ = 0;
  std::priority_queue<Event, std::vector<Event>, Later> events_;
  std::map<dwDevice_t *, std::unique_ptr<Radio>> radios_;
  std::vector<Radio *> order_;  // attach order: deterministic iteration
  std::vector<Actor *> actors_;
  std::mt19937_64 rng_{1};
};

}  // namespace fake
