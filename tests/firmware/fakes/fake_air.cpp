// Implementation of the fake air and of the libdw1000 shims; see fake_air.hpp.
#include "fake_air.hpp"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace fake {

namespace {
constexpr double kPreambleUs = 130.0;  // RMARKER follows the preamble
constexpr int kTxStart = 0, kTxEnd = 1, kRxArrive = 2, kRxEnd = 3;
double DataUs(size_t len) { return 20.0 + 1.2 * static_cast<double>(len); }
}  // namespace

struct Air::Radio {
  dwDevice_t *dev = nullptr;
  RadioConfig cfg;
  RadioStats stats;
  enum Mode { kIdle, kRx, kTxWait, kTxOn } mode = kIdle;
  uint64_t epoch = 0;
  // transmit setup
  std::vector<uint8_t> tx_data;
  bool delayed = false;
  uint64_t delayed_local = 0;
  bool wait4resp = false;
  uint64_t tx_stamp = 0;
  // reception in progress
  bool receiving = false;
  bool rx_collided = false;
  int64_t rx_end = 0;
  // results
  std::vector<uint8_t> rx_data;
  uint64_t rx_stamp = 0;
  uint32_t status = 0;        // SYS_STATUS, latched
  uint32_t mask = kIrqBits;   // SYS_MASK in force (a radio without ops: a well-configured peer)
  uint32_t chan_ctrl = 0;     // CHAN_CTRL in force
  int64_t irq_since = 0;
  uint8_t channel = 0;
  bool IrqLine() const { return (status & mask & kIrqBits) != 0; }
};

Air &Air::Get() {
  static Air air;
  return air;
}

void Air::Reset(uint64_t seed) {
  now_ = 0;
  seq_ = 0;
  total_frames_ = 0;
  events_ = {};
  radios_.clear();
  order_.clear();
  actors_.clear();
  on_irq = nullptr;
  rng_.seed(seed);
}

void Air::Attach(dwDevice_t *dev) {
  if (radios_.count(dev)) return;
  auto r = std::make_unique<Radio>();
  r->dev = dev;
  order_.push_back(r.get());
  radios_[dev] = std::move(r);
}

Air::Radio *Air::R(dwDevice_t *dev) {
  auto it = radios_.find(dev);
  if (it == radios_.end()) throw std::runtime_error("fake air: radio used before dwInit/Attach");
  return it->second.get();
}

RadioConfig &Air::Config(dwDevice_t *dev) { return R(dev)->cfg; }
const RadioStats &Air::Stats(dwDevice_t *dev) { return R(dev)->stats; }
bool Air::IrqPending(dwDevice_t *dev) { return R(dev)->IrqLine(); }
bool Air::WaitingForWrap(dwDevice_t *dev) {
  Radio *r = R(dev);
  return r->mode == Radio::kTxWait && (r->status & kStHpdWarn);
}
uint32_t Air::Mask(dwDevice_t *dev) { return R(dev)->mask; }
bool Air::SpiTargetFloating() { return spi_target != nullptr && spi_target->cfg.miso_floating; }
void Air::PowerGlitch(dwDevice_t *dev) {
  Radio *r = R(dev);
  Idle(r);
  r->status = 0;
  r->mask = 0;
  r->chan_ctrl = 0;
  r->channel = 0;  // deaf on deck B's channel until reconfigured
}

void Air::AdvanceAirOnly(int64_t t_end) {
  while (!events_.empty() && events_.top().t <= t_end) {
    Event e = events_.top();
    events_.pop();
    now_ = std::max(now_, e.t);
    Process(e);
  }
  now_ = std::max(now_, t_end);
}

// DW1000 SPI header: bit 7 write, bit 6 sub-address follows, bits 5..0 register.
void Air::ChipSpi(const uint8_t *tx, uint8_t *rx, size_t len) {
  std::memset(rx, 0, len);
  Radio *r = spi_target;
  if (len == 0) return;
  size_t hl = 1;
  if (tx[0] & 0x40) hl = (len > 1 && (tx[1] & 0x80)) ? 3 : 2;
  if (hl > len) return;
  const bool write = tx[0] & 0x80;
  const uint8_t reg = tx[0] & 0x3F;
  uint32_t v = 0;
  for (size_t i = 0; i < 4 && hl + i < len; i++) v |= uint32_t(tx[hl + i]) << (8 * i);
  if (write) {
    if (r == nullptr) return;
    if (reg == SYS_MASK) r->mask = v;
    if (reg == CHAN_CTRL) {
      r->chan_ctrl = v;
      r->channel = static_cast<uint8_t>(v & 0x0F);
    }
    if (reg == SYS_STATUS) r->status &= ~v;  // write one to clear
    return;
  }
  uint32_t out = 0;
  if (reg == DEV_ID) out = 0xDECA0130u;
  else if (r != nullptr && reg == SYS_MASK) out = r->mask;
  else if (r != nullptr && reg == SYS_STATUS) out = r->status;
  else if (r != nullptr && reg == CHAN_CTRL) out = r->chan_ctrl;
  for (size_t i = 0; i < 4 && hl + i < len; i++) rx[hl + i] = static_cast<uint8_t>(out >> (8 * i));
}
int64_t Air::IrqSinceTicks(dwDevice_t *dev) { return R(dev)->irq_since; }

uint64_t Air::LocalClock(dwDevice_t *dev, int64_t t) {
  const RadioConfig &c = R(dev)->cfg;
  const double scaled = static_cast<double>(t) * (1.0 + c.clock_ppm * 1e-6);
  return (c.clock_offset_ticks + static_cast<uint64_t>(std::llround(scaled))) & kMask40;
}

void Air::Push(Event e) {
  e.seq = seq_++;
  events_.push(std::move(e));
}

// Latch a status bit; the IRQ line rises (an EXTI edge) only if the bit is
// masked in and the line was low.
void Air::RaiseIrq(Radio *r, uint32_t bit) {
  const bool was = r->IrqLine();
  r->status |= bit;
  if (!was && r->IrqLine()) {
    r->irq_since = now_;
    if (on_irq) on_irq(r->dev);
  }
}

void Air::StartTransmit(Radio *r) {
  if (!r->cfg.powered) return;
  r->epoch++;
  r->receiving = false;
  int64_t t_rm;
  if (r->delayed) {
    const uint64_t local_now = LocalClock(r->dev, now_);
    const uint64_t ahead = (r->delayed_local - local_now) & kMask40;
    if (ahead == 0 || ahead >= (kMask40 >> 1)) {  // in the past: HPDWARN, the chip waits a full wrap
      r->stats.late_tx++;
      r->status |= kStHpdWarn;
    }
    t_rm = now_ + static_cast<int64_t>(std::llround(static_cast<double>(ahead) / (1.0 + r->cfg.clock_ppm * 1e-6)));
  } else {
    t_rm = now_ + static_cast<int64_t>(kPreambleUs * kTicksPerUs);
  }
  r->mode = Radio::kTxWait;
  Event e{};
  e.t = t_rm;
  e.kind = kTxStart;
  e.radio = r;
  e.epoch = r->epoch;
  e.data = std::make_shared<std::vector<uint8_t>>(r->tx_data);
  Push(std::move(e));
}

void Air::Idle(Radio *r) {
  r->mode = Radio::kIdle;
  r->epoch++;
  r->receiving = false;
}

void Air::Process(const Event &e) {
  Radio *r = e.radio;
  switch (e.kind) {
    case kTxStart: {
      if (e.epoch != r->epoch || !r->cfg.powered) return;
      r->mode = Radio::kTxOn;
      r->tx_stamp = r->delayed ? r->delayed_local : LocalClock(r->dev, e.t);
      r->stats.tx_frames++;
      total_frames_++;
      const int64_t dur = static_cast<int64_t>(DataUs(e.data->size()) * kTicksPerUs);
      for (Radio *o : order_) {
        if (o == r || !o->cfg.powered || o->channel != r->channel) continue;
        const double d_m = std::hypot(o->cfg.x_m - r->cfg.x_m, o->cfg.y_m - r->cfg.y_m);
        const int64_t tof = static_cast<int64_t>(std::llround(d_m / kMetersPerTick));
        Event a{};
        a.t = e.t + tof;
        a.kind = kRxArrive;
        a.radio = o;
        a.data = e.data;
        a.end = a.t + dur;
        a.rx_stamp = LocalClock(o->dev, a.t + o->cfg.antenna_delay_ticks);
        if (o->cfg.rx_stamp_sigma_ticks > 0) {  // drawn only when asked: other runs keep their stream
          std::normal_distribution<double> jitter(0.0, o->cfg.rx_stamp_sigma_ticks);
          a.rx_stamp = (a.rx_stamp + static_cast<uint64_t>(std::llround(jitter(rng_)))) & kMask40;
        }
        Push(std::move(a));
      }
      Event end{};
      end.t = e.t + dur;
      end.kind = kTxEnd;
      end.radio = r;
      end.epoch = r->epoch;
      Push(std::move(end));
      return;
    }
    case kTxEnd: {
      if (e.epoch != r->epoch) return;
      r->mode = r->wait4resp ? Radio::kRx : Radio::kIdle;
      RaiseIrq(r, kStSent);
      return;
    }
    case kRxArrive: {
      if (r->mode != Radio::kRx) {
        r->stats.missed_not_listening++;
        return;
      }
      const int64_t pre = static_cast<int64_t>(kPreambleUs * kTicksPerUs);
      if (r->receiving && e.t - pre < r->rx_end) {  // overlapping frames destroy each other
        r->rx_collided = true;
        r->stats.collisions++;
        r->rx_end = std::max(r->rx_end, e.end);
        return;
      }
      std::uniform_real_distribution<double> u(0.0, 1.0);
      if (r->cfg.rx_drop_prob > 0 && u(rng_) < r->cfg.rx_drop_prob) return;
      auto data = std::make_shared<std::vector<uint8_t>>(*e.data);
      if (r->cfg.rx_corrupt_prob > 0 && u(rng_) < r->cfg.rx_corrupt_prob && !data->empty()) {
        std::uniform_int_distribution<size_t> pos(1, data->size() - 1);  // keep the type byte
        (*data)[pos(rng_)] ^= 0x10;
      }
      r->receiving = true;
      r->rx_collided = r->cfg.rx_fcs_error_prob > 0 && u(rng_) < r->cfg.rx_fcs_error_prob;
      r->rx_end = e.end;
      Event done{};
      done.t = e.end;
      done.kind = kRxEnd;
      done.radio = r;
      done.epoch = r->epoch;
      done.data = data;
      done.rx_stamp = e.rx_stamp;
      Push(std::move(done));
      return;
    }
    case kRxEnd: {
      if (e.epoch != r->epoch || !r->receiving) return;
      if (e.t < r->rx_end) {  // a colliding frame extended the busy period
        Event later = e;
        later.t = r->rx_end;
        Push(later);
        return;
      }
      r->receiving = false;
      if (r->rx_collided) {
        r->stats.rx_failed++;
        // libdw1000 sets RXAUTR: after an error the receiver re-enables itself
        RaiseIrq(r, kStRxFail);
      } else {
        r->mode = Radio::kIdle;  // a good frame turns the receiver off
        r->rx_data = *e.data;
        r->rx_stamp = e.rx_stamp;
        r->stats.rx_frames++;
        RaiseIrq(r, kStRxDone);
      }
      return;
    }
    default:
      return;
  }
}

void Air::RunUntil(int64_t t_end, const std::function<bool()> &stop) {
  for (long guard = 0; guard < 50000000L; guard++) {
    int64_t next = INT64_MAX;
    if (!events_.empty()) next = events_.top().t;
    Actor *who = nullptr;
    for (Actor *a : actors_) {
      const int64_t t = a->NextTicks();
      if (t < next) {  // air events win ties: the interrupt is raised before code reacts
        next = t;
        who = a;
      }
    }
    if (next > t_end) break;
    now_ = std::max(now_, next);
    if (who != nullptr) {
      in_actor_ = true;
      who->Run(now_);
      in_actor_ = false;
    } else {
      Event e = events_.top();
      events_.pop();
      Process(e);
    }
    if (stop && stop()) return;
  }
  now_ = std::max(now_, t_end);
}

}  // namespace fake

// ---- libdw1000 shims ----
using fake::Air;

namespace {
// A register access through the driver's SPI ops, as libdw1000Spi.c makes it
// (1-byte header: no sub-address). Radios without ops are peers simulated
// at the API level: no SPI, no bus time.
void SpiRead(dwDevice_t *dev, uint8_t reg, void *data, size_t n) {
  Air &air = Air::Get();
  if (dev->ops == nullptr || dev->ops->spiRead == nullptr) {
    std::memset(data, 0, n);
    return;
  }
  const uint8_t header[1] = {static_cast<uint8_t>(reg & 0x3F)};
  air.spi_target = air.R(dev);
  dev->ops->spiRead(dev, header, 1, data, n);
  air.spi_target = nullptr;
}
void SpiWrite(dwDevice_t *dev, uint8_t reg, const void *data, size_t n) {
  Air &air = Air::Get();
  if (dev->ops == nullptr || dev->ops->spiWrite == nullptr) return;
  const uint8_t header[1] = {static_cast<uint8_t>(0x80 | (reg & 0x3F))};
  air.spi_target = air.R(dev);
  dev->ops->spiWrite(dev, header, 1, data, n);
  air.spi_target = nullptr;
}
// Bus traffic of a libdw1000 call whose register contents the fake keeps
// itself (buffers, timestamps): same length, harmless register 0x3F.
void SpiCost(dwDevice_t *dev, bool write, size_t n) {
  uint8_t buf[LEN_UWB_FRAMES + 8] = {0};
  n = std::min(n, sizeof buf);
  if (write) SpiWrite(dev, 0x3F, buf, n);
  else SpiRead(dev, 0x3F, buf, n);
}
uint32_t Reg32(dwDevice_t *dev, uint8_t reg) {
  Air::Radio *r = Air::Get().R(dev);
  if (dev->ops == nullptr) {  // API-level peer: read the state directly
    if (reg == SYS_STATUS) return r->status;
    if (reg == DEV_ID) return 0xDECA0130u;
    return 0;
  }
  uint8_t b[4] = {0, 0, 0, 0};
  SpiRead(dev, reg, b, 4);
  return b[0] | (uint32_t(b[1]) << 8) | (uint32_t(b[2]) << 16) | (uint32_t(b[3]) << 24);
}
void WriteReg32(dwDevice_t *dev, uint8_t reg, uint32_t v) {
  if (dev->ops == nullptr) {
    Air::Radio *r = Air::Get().R(dev);
    if (reg == SYS_STATUS) r->status &= ~v;
    if (reg == SYS_MASK) r->mask = v;
    return;
  }
  const uint8_t b[4] = {uint8_t(v), uint8_t(v >> 8), uint8_t(v >> 16), uint8_t(v >> 24)};
  SpiWrite(dev, reg, b, 4);
}
void ClearStatus(dwDevice_t *dev, uint32_t bits) {
  if (dev->ops == nullptr) Air::Get().R(dev)->status &= ~bits;
  else WriteReg32(dev, SYS_STATUS, bits);
}
}  // namespace

extern "C" {

const uint8_t MODE_SHORTDATA_FAST_ACCURACY[] = {0};
const uint8_t MODE_SHORTDATA_MID_ACCURACY[] = {1};

void dwInit(dwDevice_t *dev, dwOps_t *ops) {
  std::memset(dev, 0, sizeof *dev);
  dev->ops = ops;
  dev->deviceMode = IDLE_MODE;
  Air::Get().Attach(dev);
  // A chip behind a driver starts with everything masked (power-on SYS_MASK);
  // API-level peers stand for correctly configured radios.
  if (ops != nullptr) Air::Get().R(dev)->mask = 0;
}

// Like libdw1000: reset, SPI at low speed, check the device id, then high speed.
int dwConfigure(dwDevice_t *dev) {
  if (dev->ops != nullptr && dev->ops->reset != nullptr) dev->ops->reset(dev);
  if (dev->ops == nullptr || dev->ops->spiRead == nullptr) return 0;
  if (dev->ops->spiSetSpeed) dev->ops->spiSetSpeed(dev, dwSpiSpeedLow);
  if (dwGetDeviceId(dev) != 0xDECA0130u) return 2;
  if (dev->ops->spiSetSpeed) dev->ops->spiSetSpeed(dev, dwSpiSpeedHigh);
  return 0;
}

uint32_t dwGetDeviceId(dwDevice_t *dev) { return Reg32(dev, DEV_ID); }
uint32_t dwSpiRead32(dwDevice_t *dev, uint8_t regid, uint32_t) { return Reg32(dev, regid); }
void dwSpiWrite32(dwDevice_t *dev, uint8_t regid, uint32_t, uint32_t data) { WriteReg32(dev, regid, data); }

void dwSetUserdata(dwDevice_t *dev, void *userdata) { dev->userdata = userdata; }
void *dwGetUserdata(dwDevice_t *dev) { return dev->userdata; }
void dwEnableAllLeds(dwDevice_t *dev) { SpiCost(dev, true, 4); }
void dwSetAntenaDelay(dwDevice_t *dev, dwTime_t delay) { dev->antennaDelay = delay; }
static void IdleChip(dwDevice_t *dev);
void dwNewConfiguration(dwDevice_t *dev) {
  IdleChip(dev);
  dev->deviceMode = IDLE_MODE;
}
// libdw1000: all configuration, the interrupt mask included, is written here.
void dwCommitConfiguration(dwDevice_t *dev) {
  const uint32_t chan = (dev->channel & 0x0Fu) | ((dev->channel & 0x0Fu) << 4) |
                        (uint32_t(dev->preambleCode & 0x1F) << 22) | (uint32_t(dev->preambleCode & 0x1F) << 27);
  if (dev->ops == nullptr) {
    Air::Get().R(dev)->mask = dev->maskPending;
    return;
  }
  WriteReg32(dev, CHAN_CTRL, chan);
  WriteReg32(dev, SYS_MASK, dev->maskPending);
}
// libdw1000's dwSetDefaults acts in IDLE mode only; it masks RX-failed.
void dwSetDefaults(dwDevice_t *dev) {
  if (dev->deviceMode != IDLE_MODE) return;
  dev->maskPending = fake::kStSent | fake::kStRxDone | fake::kStRxTimeout;
}
static void SetMaskBit(dwDevice_t *dev, uint32_t bit, bool val) {
  dev->maskPending = val ? (dev->maskPending | bit) : (dev->maskPending & ~bit);
}
void dwInterruptOnSent(dwDevice_t *dev, bool val) { SetMaskBit(dev, fake::kStSent, val); }
void dwInterruptOnReceived(dwDevice_t *dev, bool val) { SetMaskBit(dev, fake::kStRxDone, val); }
void dwInterruptOnReceiveTimeout(dwDevice_t *dev, bool val) { SetMaskBit(dev, fake::kStRxTimeout, val); }
void dwInterruptOnReceiveFailed(dwDevice_t *dev, bool val) { SetMaskBit(dev, fake::kStRxFail, val); }
void dwEnableMode(dwDevice_t *, const uint8_t[]) {}
void dwSetChannel(dwDevice_t *dev, uint8_t channel) {
  dev->channel = channel;
  if (dev->ops == nullptr) Air::Get().R(dev)->channel = channel;  // API-level peer: at once
}
void dwSetPreambleCode(dwDevice_t *dev, uint8_t code) { dev->preambleCode = code; }
void dwUseSmartPower(dwDevice_t *, bool) {}
// TRXOFF as libdw1000 issues it inside dwNewReceive / dwNewTransmit / dwNewConfiguration.
static void IdleChip(dwDevice_t *dev) {
  SpiCost(dev, true, 4);  // SYS_CTRL TRXOFF
  dev->deviceMode = IDLE_MODE;
  Air::Get().Idle(Air::Get().R(dev));
}
void dwIdle(dwDevice_t *dev) {
  Air::Get().R(dev)->stats.explicit_idles++;
  IdleChip(dev);
}
void dwNewReceive(dwDevice_t *dev) {
  IdleChip(dev);
  ClearStatus(dev, fake::kStRxDone | fake::kStRxFail | fake::kStRxTimeout);
  dev->deviceMode = RX_MODE;
}
void dwStartReceive(dwDevice_t *dev) {
  SpiCost(dev, true, 4);  // SYS_CTRL RXENAB
  auto *r = Air::Get().R(dev);
  if (r->cfg.powered) r->mode = Air::Radio::kRx;
}
void dwNewTransmit(dwDevice_t *dev) {
  IdleChip(dev);
  ClearStatus(dev, fake::kStSent);
  dev->deviceMode = TX_MODE;
  auto *r = Air::Get().R(dev);
  r->delayed = false;
  r->wait4resp = false;
  r->tx_data.clear();
}
void dwStartTransmit(dwDevice_t *dev) {
  Air &air = Air::Get();
  auto *r = air.R(dev);
  SpiCost(dev, true, 5);  // TX_FCTRL
  if (r->delayed && r->cfg.txstrt_stall_us > 0) {
    air.AdvanceAirOnly(air.NowTicks() + fake::UsToTicks(r->cfg.txstrt_stall_us));
  }
  SpiCost(dev, true, 4);  // SYS_CTRL TXSTRT: the chip acts when this write ends
  dev->deviceMode = r->wait4resp ? RX_MODE : IDLE_MODE;
  air.StartTransmit(r);
}
void dwWaitForResponse(dwDevice_t *dev, bool val) { Air::Get().R(dev)->wait4resp = val; }
void dwSetTxRxTime(dwDevice_t *dev, const dwTime_t futureTime) {
  SpiCost(dev, true, 5);  // DX_TIME
  auto *r = Air::Get().R(dev);
  r->delayed = true;
  r->delayed_local = futureTime.full & fake::kMask40 & ~uint64_t(0x1FF);
}
void dwSetData(dwDevice_t *dev, uint8_t data[], unsigned int n) {
  SpiCost(dev, true, n);  // TX_BUFFER
  auto *r = Air::Get().R(dev);
  r->tx_data.assign(data, data + std::min<unsigned>(n, LEN_UWB_FRAMES));
}
unsigned int dwGetDataLength(dwDevice_t *dev) {
  SpiCost(dev, false, 4);  // RX_FINFO
  return static_cast<unsigned>(Air::Get().R(dev)->rx_data.size());
}
void dwGetData(dwDevice_t *dev, uint8_t data[], unsigned int n) {
  SpiCost(dev, false, n);  // RX_BUFFER
  auto *r = Air::Get().R(dev);
  std::memcpy(data, r->rx_data.data(), std::min<size_t>(n, r->rx_data.size()));
}
void dwGetTransmitTimestamp(dwDevice_t *dev, dwTime_t *time) {
  SpiCost(dev, false, 5);
  time->full = Air::Get().R(dev)->tx_stamp;
}
void dwGetReceiveTimestamp(dwDevice_t *dev, dwTime_t *time) {
  SpiCost(dev, false, 5);
  time->full = Air::Get().R(dev)->rx_stamp;
}
void dwGetSystemTimestamp(dwDevice_t *dev, dwTime_t *time) {
  SpiCost(dev, false, 5);  // the clock is sampled when the read ends
  time->full = Air::Get().LocalClock(dev, Air::Get().NowTicks());
}
// libdw1000's order: sent; then failed (clears all RX status, including a
// good frame that is waiting), else timeout, else received.
void dwHandleInterrupt(dwDevice_t *dev) {
  auto *r = Air::Get().R(dev);
  const uint32_t st = Reg32(dev, SYS_STATUS);
  if ((st & fake::kStSent) && dev->handleSent) {
    ClearStatus(dev, fake::kStSent);
    dev->handleSent(dev);
  }
  const uint32_t rx_bits = fake::kStRxDone | fake::kStRxFail | fake::kStRxTimeout;
  if (st & fake::kStRxFail) {
    if (st & fake::kStRxDone) r->stats.dropped_by_latched_error++;
    ClearStatus(dev, rx_bits);
    SpiCost(dev, true, 2);  // dwRxSoftReset
    if (dev->handleReceiveFailed) dev->handleReceiveFailed(dev);
  } else if (st & fake::kStRxTimeout) {
    ClearStatus(dev, rx_bits);
    if (dev->handleReceiveTimeout) dev->handleReceiveTimeout(dev);
  } else if ((st & fake::kStRxDone) && dev->handleReceived) {
    ClearStatus(dev, rx_bits);
    dev->handleReceived(dev);
  }
}
void dwAttachSentHandler(dwDevice_t *dev, dwHandler_t h) { dev->handleSent = h; }
void dwAttachReceivedHandler(dwDevice_t *dev, dwHandler_t h) { dev->handleReceived = h; }
void dwAttachReceiveTimeoutHandler(dwDevice_t *dev, dwHandler_t h) { dev->handleReceiveTimeout = h; }
void dwAttachReceiveFailedHandler(dwDevice_t *dev, dwHandler_t h) { dev->handleReceiveFailed = h; }

}  // extern "C"
