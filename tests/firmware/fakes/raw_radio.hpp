// A radio on the fake air that is no agent: it records every frame it hears and
// sends raw frames at chosen times (an eavesdropper, a replayer, a forger). Used by
// the attack tests of the TDMA engine and of the broadcast swarm.
#pragma once
#include <climits>
#include <cstdint>
#include <deque>
#include <utility>
#include <vector>

#include "swarm.hpp"

namespace fake {

struct RawRadio : Actor {
  dwDevice_t dev{};
  std::vector<std::vector<uint8_t>> heard;
  std::deque<std::pair<int64_t, std::vector<uint8_t>>> to_send;  // (air ticks, frame)
  int64_t irq_due = INT64_MAX;
  uint32_t sent = 0;

  RawRadio(double x_m, double y_m) {
    dwInit(&dev, nullptr);
    dwSetChannel(&dev, CHANNEL_5);
    Air::Get().Config(&dev).x_m = x_m;
    Air::Get().Config(&dev).y_m = y_m;
    dwSetUserdata(&dev, this);
    dwAttachReceivedHandler(&dev, [](dwDevice_t *d) {
      auto *r = static_cast<RawRadio *>(dwGetUserdata(d));
      std::vector<uint8_t> f(dwGetDataLength(d));
      dwGetData(d, f.data(), static_cast<unsigned>(f.size()));
      r->heard.push_back(f);
      r->Listen();
    });
    dwAttachSentHandler(&dev, [](dwDevice_t *d) { static_cast<RawRadio *>(dwGetUserdata(d))->Listen(); });
    dwAttachReceiveFailedHandler(&dev, [](dwDevice_t *d) { static_cast<RawRadio *>(dwGetUserdata(d))->Listen(); });
    dwAttachReceiveTimeoutHandler(&dev, [](dwDevice_t *d) { static_cast<RawRadio *>(dwGetUserdata(d))->Listen(); });
    Air::Get().AddActor(this);
    Listen();
  }
  void Listen() {
    dwNewReceive(&dev);
    dwStartReceive(&dev);
  }
  int64_t NextTicks() const override {
    const int64_t t = to_send.empty() ? INT64_MAX : to_send.front().first;
    return irq_due < t ? irq_due : t;
  }
  void Run(int64_t now) override {
    if (irq_due <= now) {
      irq_due = INT64_MAX;
      dwHandleInterrupt(&dev);
      if (Air::Get().IrqPending(&dev)) irq_due = now + UsToTicks(kIrqLatencyUs);
      return;
    }
    std::vector<uint8_t> f = to_send.front().second;
    to_send.pop_front();
    dwNewTransmit(&dev);
    dwSetData(&dev, f.data(), static_cast<unsigned>(f.size()));
    dwStartTransmit(&dev);
    sent++;
  }
  void OnIrq() {
    const int64_t due = Air::Get().NowTicks() + UsToTicks(kIrqLatencyUs);
    if (due < irq_due) irq_due = due;
  }
};

}  // namespace fake
