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
  bool irq_sent = false, irq_rx = false, irq_rxfail = false;
  int64_t irq_since = 0;
  uint8_t channel = 0;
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
bool Air::IrqPending(dwDevice_t *dev) {
  Radio *r = R(dev);
  return r->irq_sent || r->irq_rx || r->irq_rxfail;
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

void Air::RaiseIrq(Radio *r) {
  const bool was = r->irq_sent || r->irq_rx || r->irq_rxfail;
  if (!was) r->irq_since = now_;
  if (on_irq) on_irq(r->dev);
}

void Air::StartTransmit(Radio *r) {
  if (!r->cfg.powered) return;
  r->epoch++;
  r->receiving = false;
  int64_t t_rm;
  if (r->delayed) {
    const uint64_t local_now = LocalClock(r->dev, now_);
    const uint64_t ahead = (r->delayed_local - local_now) & kMask40;
    if (ahead == 0 || ahead >= (kMask40 >> 1)) {  // in the past: the chip would wait a full wrap
      r->stats.late_tx++;
      r->mode = Radio::kIdle;
      return;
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
      r->irq_sent = true;
      r->mode = r->wait4resp ? Radio::kRx : Radio::kIdle;
      RaiseIrq(r);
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
      r->rx_collided = false;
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
      r->mode = Radio::kIdle;
      if (r->rx_collided) {
        r->stats.rx_failed++;
        r->irq_rxfail = true;
      } else {
        r->rx_data = *e.data;
        r->rx_stamp = e.rx_stamp;
        r->stats.rx_frames++;
        r->irq_rx = true;
      }
      RaiseIrq(r);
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
      who->Run(now_);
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

extern "C" {

const uint8_t MODE_SHORTDATA_FAST_ACCURACY[] = {0};
const uint8_t MODE_SHORTDATA_MID_ACCURACY[] = {1};

void dwInit(dwDevice_t *dev, dwOps_t *ops) {
  std::memset(dev, 0, sizeof *dev);
  dev->ops = ops;
  Air::Get().Attach(dev);
}

// Like the chip: talk to it over SPI (through the driver's ops, so its chip
// select is exercised) and check the device id.
int dwConfigure(dwDevice_t *dev) {
  if (dev->ops != nullptr && dev->ops->reset != nullptr) dev->ops->reset(dev);
  if (dev->ops == nullptr || dev->ops->spiRead == nullptr) return 0;
  const uint8_t header[1] = {0x00};
  uint8_t id[4] = {0, 0, 0, 0};
  dev->ops->spiRead(dev, header, 1, id, 4);
  const uint32_t v = id[0] | (uint32_t(id[1]) << 8) | (uint32_t(id[2]) << 16) | (uint32_t(id[3]) << 24);
  return v == 0xDECA0130u ? 0 : 2;
}

void dwSetUserdata(dwDevice_t *dev, void *userdata) { dev->userdata = userdata; }
void *dwGetUserdata(dwDevice_t *dev) { return dev->userdata; }
void dwEnableAllLeds(dwDevice_t *) {}
void dwSetAntenaDelay(dwDevice_t *dev, dwTime_t delay) { dev->antennaDelay = delay; }
void dwNewConfiguration(dwDevice_t *) {}
void dwCommitConfiguration(dwDevice_t *) {}
void dwSetDefaults(dwDevice_t *) {}
void dwEnableMode(dwDevice_t *, const uint8_t[]) {}
void dwSetChannel(dwDevice_t *dev, uint8_t channel) {
  dev->channel = channel;
  Air::Get().R(dev)->channel = channel;
}
void dwSetPreambleCode(dwDevice_t *dev, uint8_t code) { dev->preambleCode = code; }
void dwUseSmartPower(dwDevice_t *, bool) {}
void dwIdle(dwDevice_t *dev) { Air::Get().Idle(Air::Get().R(dev)); }
void dwNewReceive(dwDevice_t *dev) {
  auto *r = Air::Get().R(dev);
  Air::Get().Idle(r);
}
void dwStartReceive(dwDevice_t *dev) {
  auto *r = Air::Get().R(dev);
  if (r->cfg.powered) r->mode = Air::Radio::kRx;
}
void dwNewTransmit(dwDevice_t *dev) {
  auto *r = Air::Get().R(dev);
  Air::Get().Idle(r);
  r->delayed = false;
  r->wait4resp = false;
  r->tx_data.clear();
}
void dwStartTransmit(dwDevice_t *dev) { Air::Get().StartTransmit(Air::Get().R(dev)); }
void dwWaitForResponse(dwDevice_t *dev, bool val) { Air::Get().R(dev)->wait4resp = val; }
void dwSetTxRxTime(dwDevice_t *dev, const dwTime_t futureTime) {
  auto *r = Air::Get().R(dev);
  r->delayed = true;
  r->delayed_local = futureTime.full & fake::kMask40 & ~uint64_t(0x1FF);
}
void dwSetData(dwDevice_t *dev, uint8_t data[], unsigned int n) {
  auto *r = Air::Get().R(dev);
  r->tx_data.assign(data, data + std::min<unsigned>(n, LEN_UWB_FRAMES));
}
unsigned int dwGetDataLength(dwDevice_t *dev) { return static_cast<unsigned>(Air::Get().R(dev)->rx_data.size()); }
void dwGetData(dwDevice_t *dev, uint8_t data[], unsigned int n) {
  auto *r = Air::Get().R(dev);
  std::memcpy(data, r->rx_data.data(), std::min<size_t>(n, r->rx_data.size()));
}
void dwGetTransmitTimestamp(dwDevice_t *dev, dwTime_t *time) { time->full = Air::Get().R(dev)->tx_stamp; }
void dwGetReceiveTimestamp(dwDevice_t *dev, dwTime_t *time) { time->full = Air::Get().R(dev)->rx_stamp; }
void dwGetSystemTimestamp(dwDevice_t *dev, dwTime_t *time) {
  time->full = Air::Get().LocalClock(dev, Air::Get().NowTicks());
}
void dwHandleInterrupt(dwDevice_t *dev) {
  auto *r = Air::Get().R(dev);
  const bool sent = r->irq_sent, rx = r->irq_rx, fail = r->irq_rxfail;
  r->irq_sent = r->irq_rx = r->irq_rxfail = false;
  if (sent && dev->handleSent) dev->handleSent(dev);
  if (rx && dev->handleReceived) dev->handleReceived(dev);
  if (fail && dev->handleReceiveFailed) dev->handleReceiveFailed(dev);
}
void dwAttachSentHandler(dwDevice_t *dev, dwHandler_t h) { dev->handleSent = h; }
void dwAttachReceivedHandler(dwDevice_t *dev, dwHandler_t h) { dev->handleReceived = h; }
void dwAttachReceiveTimeoutHandler(dwDevice_t *dev, dwHandler_t h) { dev->handleReceiveTimeout = h; }
void dwAttachReceiveFailedHandler(dwDevice_t *dev, dwHandler_t h) { dev->handleReceiveFailed = h; }

}  // extern "C"
