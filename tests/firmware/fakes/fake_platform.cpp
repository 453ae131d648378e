// Platform fakes with upstream crazyflie-firmware names and signatures.
#include "fake_platform.hpp"

#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <map>

#include "fake_air.hpp"

extern "C" {
#include "stm32fxxx.h"
#include "system.h"
#include "usec_time.h"
}

namespace fake {

Platform &Platform::Get() {
  static Platform p;
  return p;
}

void Platform::Reset() {
  tasks.clear();
  notify_count = 0;
  block = nullptr;
  for (int i = 0; i < FAKE_DECK_PIN_COUNT; i++) {
    mode[i] = INPUT;
    level[i] = HIGH;
  }
  irq_wakeups = 0;
  read_input = nullptr;
  digital_reads = 0;
  touched_pins.clear();
  spi_depth = 0;
  spi_errors = 0;
  spi_log.clear();
  bus_busy_until = nullptr;
  bus_wait_runs_peers = false;
  spi_wait_us = 0;
  dw1000_cs_pins.clear();
  exti_sources.clear();
  exti_lines.clear();
  measurements.clear();
  accept = nullptr;
  measurements_dropped = 0;
  fail_task_create = false;
  debug_lines.clear();
  appchannel_rx.clear();
  appchannel_tx.clear();
  storage.clear();
  store_fails = false;
  store_writes = 0;
}

namespace {
std::vector<const struct param_s *> &ParamGroups() {
  static std::vector<const struct param_s *> g;
  return g;
}
std::vector<const struct log_s *> &LogGroups() {
  static std::vector<const struct log_s *> g;
  return g;
}
std::vector<const DeckDriver *> &Drivers() {
  static std::vector<const DeckDriver *> d;
  return d;
}

const struct param_s *FindParam(const std::string &group, const std::string &name) {
  for (const struct param_s *g : ParamGroups()) {
    if (group != g[0].name) continue;
    for (const struct param_s *p = g + 1; !((p->type & PARAM_GROUP) && !(p->type & PARAM_START)); p++) {
      if (name == p->name) return p;
    }
  }
  return nullptr;
}

const struct log_s *FindLog(const std::string &group, const std::string &name, uint16_t *id) {
  uint16_t n = 0;
  for (const struct log_s *g : LogGroups()) {
    for (const struct log_s *v = g + 1; !((v->type & LOG_GROUP) && !(v->type & LOG_START)); v++, n++) {
      if (group == g[0].name && name == v->name) {
        if (id) *id = n;
        return v;
      }
    }
  }
  return nullptr;
}

const struct log_s *LogById(uint16_t id) {
  uint16_t n = 0;
  for (const struct log_s *g : LogGroups()) {
    for (const struct log_s *v = g + 1; !((v->type & LOG_GROUP) && !(v->type & LOG_START)); v++, n++) {
      if (n == id) return v;
    }
  }
  return nullptr;
}

double LogValue(const struct log_s *v) {
  switch (v->type & 0x0F) {
    case LOG_UINT8: return *static_cast<uint8_t *>(v->address);
    case LOG_UINT16: return *static_cast<uint16_t *>(v->address);
    case LOG_UINT32: return *static_cast<uint32_t *>(v->address);
    case LOG_INT8: return *static_cast<int8_t *>(v->address);
    case LOG_INT16: return *static_cast<int16_t *>(v->address);
    case LOG_INT32: return *static_cast<int32_t *>(v->address);
    case LOG_FLOAT: return *static_cast<float *>(v->address);
    default: return 0;
  }
}
}  // namespace

double SpiMhz(uint16_t prescaler) {
  switch (prescaler) {
    case SPI_BAUDRATE_21MHZ: return 21.0;
    case SPI_BAUDRATE_12MHZ: return 10.5;  // upstream's "11.5 MHz" is 84/8
    case SPI_BAUDRATE_6MHZ: return 5.25;
    case SPI_BAUDRATE_3MHZ: return 2.625;
    case SPI_BAUDRATE_2MHZ: return 1.3125;  // 84/64
    default: return 1.0;
  }
}

namespace {
std::map<std::string, std::vector<uint8_t>> &Store() {
  static std::map<std::string, std::vector<uint8_t>> s;
  return s;
}
size_t ParamBytes(const struct param_s *p) { return size_t(1) << (p->type & 0x03); }
}  // namespace

bool IsPersistent(const std::string &group, const std::string &name) {
  const struct param_s *p = FindParam(group, name);
  return p != nullptr && (p->extended_type & (PARAM_PERSISTENT >> 8));
}
bool PersistentStore(const std::string &group, const std::string &name) {
  const struct param_s *p = FindParam(group, name);
  if (p == nullptr || !(p->extended_type & (PARAM_PERSISTENT >> 8))) return false;
  const auto *b = static_cast<const uint8_t *>(p->address);
  Store()[group + "." + name] = std::vector<uint8_t>(b, b + ParamBytes(p));
  return true;
}
void PersistentLoadAtBoot() {
  for (const auto &kv : Store()) {
    const size_t dot = kv.first.find('.');
    const struct param_s *p = FindParam(kv.first.substr(0, dot), kv.first.substr(dot + 1));
    if (p != nullptr && (p->extended_type & (PARAM_PERSISTENT >> 8))) {
      std::memcpy(p->address, kv.second.data(), kv.second.size());
    }
  }
}
void PersistentClearAll() { Store().clear(); }

bool GetParam(const std::string &group, const std::string &name, double *value) {
  const struct param_s *p = FindParam(group, name);
  if (p == nullptr) return false;
  switch (p->type & 0x0F) {
    case PARAM_UINT8: *value = *static_cast<uint8_t *>(p->address); break;
    case PARAM_INT8: *value = *static_cast<int8_t *>(p->address); break;
    case PARAM_UINT16: *value = *static_cast<uint16_t *>(p->address); break;
    case PARAM_INT16: *value = *static_cast<int16_t *>(p->address); break;
    case PARAM_UINT32: *value = *static_cast<uint32_t *>(p->address); break;
    case PARAM_INT32: *value = *static_cast<int32_t *>(p->address); break;
    case PARAM_FLOAT: *value = *static_cast<float *>(p->address); break;
    default: return false;
  }
  return true;
}

int SetParam(const std::string &group, const std::string &name, double value) {
  const struct param_s *p = FindParam(group, name);
  if (p == nullptr || (p->type & PARAM_RONLY)) return -1;
  switch (p->type & 0x0F) {
    case PARAM_UINT8: *static_cast<uint8_t *>(p->address) = static_cast<uint8_t>(value); break;
    case PARAM_INT8: *static_cast<int8_t *>(p->address) = static_cast<int8_t>(value); break;
    case PARAM_UINT16: *static_cast<uint16_t *>(p->address) = static_cast<uint16_t>(value); break;
    case PARAM_INT16: *static_cast<int16_t *>(p->address) = static_cast<int16_t>(value); break;
    case PARAM_UINT32: *static_cast<uint32_t *>(p->address) = static_cast<uint32_t>(value); break;
    case PARAM_INT32: *static_cast<int32_t *>(p->address) = static_cast<int32_t>(value); break;
    case PARAM_FLOAT: *static_cast<float *>(p->address) = static_cast<float>(value); break;
    default: return -1;
  }
  if (p->callback) p->callback();
  return 0;
}

bool ReadLog(const std::string &group, const std::string &name, double *value) {
  const struct log_s *v = FindLog(group, name, nullptr);
  if (v == nullptr) return false;
  *value = LogValue(v);
  return true;
}

std::vector<std::string> LogNames(const std::string &group) {
  std::vector<std::string> out;
  for (const struct log_s *g : LogGroups()) {
    if (group != g[0].name) continue;
    for (const struct log_s *v = g + 1; !((v->type & LOG_GROUP) && !(v->type & LOG_START)); v++) out.push_back(v->name);
  }
  return out;
}

std::vector<std::string> ParamNames(const std::string &group) {
  std::vector<std::string> out;
  for (const struct param_s *g : ParamGroups()) {
    if (group != g[0].name) continue;
    for (const struct param_s *p = g + 1; !((p->type & PARAM_GROUP) && !(p->type & PARAM_START)); p++) {
      out.push_back(p->name);
    }
  }
  return out;
}

const DeckDriver *FindDriver(const std::string &name) {
  for (const DeckDriver *d : Drivers()) {
    if (name == d->name) return d;
  }
  return nullptr;
}

}  // namespace fake

using fake::Platform;

extern "C" {

// ---- registries ----
void fakeParamRegisterGroup(const struct param_s *group) { fake::ParamGroups().push_back(group); }
void fakeLogRegisterGroup(const struct log_s *group) { fake::LogGroups().push_back(group); }
void fakeDeckRegisterDriver(const DeckDriver *d) { fake::Drivers().push_back(d); }
const DeckDriver *deckFindDriverByName(char *name) { return fake::FindDriver(name); }

logVarId_t logGetVarId(const char *group, const char *name) {
  uint16_t id = 0xffffu;
  return fake::FindLog(group, name, &id) ? id : static_cast<logVarId_t>(0xffffu);
}
float logGetFloat(logVarId_t id) {
  const struct log_s *v = fake::LogById(id);
  return v ? static_cast<float>(fake::LogValue(v)) : 0.0f;
}
unsigned int logGetUint(logVarId_t id) {
  const struct log_s *v = fake::LogById(id);
  return v ? static_cast<unsigned>(fake::LogValue(v)) : 0u;
}

// ---- estimator queue ----
bool estimatorEnqueue(const measurement_t *m) {
  auto &p = Platform::Get();
  if (p.accept && !p.accept(*m)) {
    p.measurements_dropped++;
    return false;
  }
  p.measurements.push_back(*m);
  return true;
}

// ---- time and FreeRTOS ----
uint64_t usecTimestamp(void) { return fake::Air::Get().NowUs(); }
TickType_t xTaskGetTickCount(void) { return static_cast<TickType_t>(usecTimestamp() / 1000u); }
void systemWaitStart(void) {}

BaseType_t xTaskCreate(TaskFunction_t fn, const char *name, uint16_t stackDepth, void *, UBaseType_t prio,
                       TaskHandle_t *handle) {
  auto &p = Platform::Get();
  if (p.fail_task_create) return -1;  // errCOULD_NOT_ALLOCATE_REQUIRED_MEMORY
  p.tasks.push_back({name, fn, prio, stackDepth});
  if (handle) *handle = reinterpret_cast<TaskHandle_t>(static_cast<uintptr_t>(p.tasks.size()));
  return pdPASS;
}

TaskHandle_t xTaskCreateStatic(TaskFunction_t fn, const char *name, uint32_t stackDepth, void *, UBaseType_t prio,
                               StackType_t *stack, StaticTask_t *tcb) {
  auto &p = Platform::Get();
  if (p.fail_task_create || stack == nullptr || tcb == nullptr) return nullptr;
  p.tasks.push_back({name, fn, prio, static_cast<uint16_t>(stackDepth)});
  return reinterpret_cast<TaskHandle_t>(static_cast<uintptr_t>(p.tasks.size()));
}

void vTaskDelay(const TickType_t ticks) {
  auto &air = fake::Air::Get();
  air.RunUntil(fake::UsToTicks((air.NowUs() / fake::kTickUs + ticks) * fake::kTickUs));
}

// FreeRTOS semantics: a timeout of n ticks ends at the n-th tick interrupt
// from now (tick boundaries every kTickUs), a notification wakes the task
// kIsrToTaskUs after the ISR.
uint32_t ulTaskNotifyTake(BaseType_t clearOnExit, TickType_t ticksToWait) {
  auto &p = Platform::Get();
  auto &air = fake::Air::Get();
  if (p.notify_count == 0 && ticksToWait > 0) {
    if (p.block) {
      p.block(ticksToWait);
    } else {
      const uint64_t wake_us = (air.NowUs() / fake::kTickUs + ticksToWait) * fake::kTickUs;
      air.RunUntil(fake::UsToTicks(wake_us), [&p] { return p.notify_count > 0; });
      if (p.notify_count > 0) {
        p.irq_wakeups++;
        air.AdvanceAirOnly(air.NowTicks() + fake::UsToTicks(fake::kIsrToTaskUs));
      }
    }
  }
  const uint32_t n = p.notify_count;
  if (clearOnExit) p.notify_count = 0;
  else if (n > 0) p.notify_count--;
  return n;
}

void vTaskNotifyGiveFromISR(TaskHandle_t, BaseType_t *woken) {
  Platform::Get().notify_count++;
  if (woken) *woken = pdTRUE;
}

// ---- deck GPIO ----
const deckPin_t DECK_GPIO_RX1 = {0}, DECK_GPIO_TX1 = {1}, DECK_GPIO_SDA = {2}, DECK_GPIO_SCL = {3},
                DECK_GPIO_IO1 = {4}, DECK_GPIO_IO2 = {5}, DECK_GPIO_IO3 = {6}, DECK_GPIO_IO4 = {7},
                DECK_GPIO_TX2 = {8}, DECK_GPIO_RX2 = {9}, DECK_GPIO_SCK = {10}, DECK_GPIO_MISO = {11},
                DECK_GPIO_MOSI = {12};

void pinMode(const deckPin_t pin, const uint32_t mode) {
  Platform::Get().mode[pin.id] = static_cast<int>(mode);
  Platform::Get().touched_pins.insert(pin.id);
}
void digitalWrite(const deckPin_t pin, const uint32_t val) {
  Platform::Get().level[pin.id] = val ? HIGH : LOW;
  Platform::Get().touched_pins.insert(pin.id);
}
int digitalRead(const deckPin_t pin) {
  auto &p = Platform::Get();
  p.digital_reads++;
  if (p.mode[pin.id] != OUTPUT && p.read_input) {
    const int driven = p.read_input(pin.id);
    if (driven >= 0) return driven ? 1 : 0;
    if (p.mode[pin.id] == INPUT_PULLDOWN) return 0;
    if (p.mode[pin.id] == INPUT_PULLUP) return 1;
    return 1;  // floating: assume the worst
  }
  return p.level[pin.id];
}

// ---- deck SPI: a DW1000 answers its device id behind each registered CS ----
void spiBegin(void) {}
namespace {
uint16_t g_prescaler = SPI_BAUDRATE_2MHZ;
}
// The bus is shared with deck A: wait until its transaction is over.
void spiBeginTransaction(uint16_t prescaler) {
  auto &p = Platform::Get();
  auto &air = fake::Air::Get();
  p.spi_depth++;
  g_prescaler = prescaler;
  if (p.bus_busy_until) {
    for (int guard = 0; guard < 1000; guard++) {
      const uint64_t free_us = p.bus_busy_until(air.NowUs());
      if (free_us <= air.NowUs()) break;
      p.spi_wait_us += free_us - air.NowUs();
      if (p.bus_wait_runs_peers && !air.InActor()) {
        air.RunUntil(fake::UsToTicks(free_us));  // the other drones carry on meanwhile
      } else {
        air.AdvanceAirOnly(fake::UsToTicks(free_us));
      }
    }
  }
}
void spiEndTransaction(void) {
  auto &p = Platform::Get();
  if (p.spi_depth <= 0) p.spi_errors++;
  else p.spi_depth--;
}
bool spiExchange(size_t length, const uint8_t *tx, uint8_t *rx) {
  auto &p = Platform::Get();
  if (p.spi_depth != 1) p.spi_errors++;
  int low = -1, n_low = 0;
  for (int i = 0; i < FAKE_DECK_PIN_COUNT; i++) {
    if (p.mode[i] == OUTPUT && p.level[i] == LOW) {
      low = i;
      n_low++;
    }
  }
  const int cs = n_low == 1 ? low : -1;
  auto &air = fake::Air::Get();
  const uint64_t start_us = air.NowUs();
  bool dw_selected = false;
  for (int pin : p.dw1000_cs_pins) dw_selected |= pin == cs;
  std::memset(rx, 0xFF, length);  // nothing selected: the bus floats high
  if (dw_selected) {
    const bool floating = air.SpiTargetFloating();
    air.ChipSpi(tx, rx, length);
    if (floating) std::memset(rx, 0xFF, length);
  }
  // The transfer takes its bits at the SPI clock plus ~1 us of CS and DMA set-up.
  const double us = 1.0 + 8.0 * static_cast<double>(length) / fake::SpiMhz(g_prescaler);
  air.AdvanceAirOnly(air.NowTicks() + fake::UsToTicks(static_cast<uint64_t>(us + 0.5)));
  p.spi_log.push_back({cs, length, g_prescaler, start_us, air.NowUs()});
  return true;
}

// ---- EXTI ----
void EXTI_Init(EXTI_InitTypeDef *init) { Platform::Get().exti_lines.push_back(init->EXTI_Line); }
void SYSCFG_EXTILineConfig(uint8_t portSource, uint8_t pinSource) {
  Platform::Get().exti_sources.push_back({portSource, pinSource});
}

// ---- a task blocked (mutex) while the radios carry on ----
void fakeBlockedFor(unsigned us) {
  auto &air = fake::Air::Get();
  air.AdvanceAirOnly(air.NowTicks() + fake::UsToTicks(us));
}

// ---- debug ----
void fakeDebugPrint(const char *fmt, ...) {
  char buf[256];
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  Platform::Get().debug_lines.push_back(buf);
}

}  // extern "C"

extern "C" size_t appchannelReceiveDataPacket(void *buffer, size_t max_length, int timeout_ms) {
  (void)timeout_ms;  // the fake never blocks: a packet is there or not
  auto &q = fake::Platform::Get().appchannel_rx;
  if (q.empty()) return 0;
  const std::vector<uint8_t> p = q.front();
  q.pop_front();
  const size_t n = p.size() < max_length ? p.size() : max_length;
  std::memcpy(buffer, p.data(), n);
  return n;
}

extern "C" int appchannelSendDataPacket(void *data, size_t length) {
  const auto *b = static_cast<const uint8_t *>(data);
  fake::Platform::Get().appchannel_tx.emplace_back(b, b + length);
  return 1;
}

extern "C" bool storageStore(const char *key, const void *buffer, size_t length) {
  auto &p = fake::Platform::Get();
  if (p.store_fails) return false;
  const auto *b = static_cast<const uint8_t *>(buffer);
  p.storage[key] = std::vector<uint8_t>(b, b + length);
  p.store_writes++;
  return true;
}

extern "C" size_t storageFetch(const char *key, void *buffer, size_t length) {
  auto &p = fake::Platform::Get();
  const auto it = p.storage.find(key);
  if (it == p.storage.end()) return 0;
  const size_t n = it->second.size() < length ? it->second.size() : length;
  std::memcpy(buffer, it->second.data(), n);
  return n;
}
