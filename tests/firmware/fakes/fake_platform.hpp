// Test-side control of the platform fakes (FreeRTOS, deck GPIO/SPI, EXTI,
// param/log registries, estimator queue, deck driver registry).
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

extern "C" {
#include "deck.h"
#include "estimator.h"
#include "log.h"
#include "param.h"
#include "task.h"
}

namespace fake {

struct CreatedTask {
  std::string name;
  TaskFunction_t fn;
  UBaseType_t prio;
  uint16_t stack_words;
};

struct SpiTransaction {
  int cs_pin_id;  // the one chip select that was low, -1 if none or several
  size_t length;
  uint16_t prescaler;  // SPI_BAUDRATE_* of the transaction
  uint64_t start_us, end_us;
};

// SPI clock of upstream's SPI_BAUDRATE_* (84 MHz APB2 / prescaler).
double SpiMhz(uint16_t prescaler);

constexpr uint64_t kTickUs = 1000;        // FreeRTOS tick (configTICK_RATE_HZ 1000)
constexpr uint64_t kIsrToTaskUs = 20;     // EXTI -> ISR -> notified task running

struct Platform {
  static Platform &Get();
  void Reset();

  // FreeRTOS
  std::vector<CreatedTask> tasks;
  uint32_t notify_count = 0;
  // ulTaskNotifyTake(ticks) blocks here: advance the world up to ticks ms or
  // until a notification arrives. Default: the fake air's RunUntil.
  std::function<void(uint32_t ticks)> block;
  uint32_t irq_wakeups = 0;   // ulTaskNotifyTake returns caused by a notification

  // GPIO
  int mode[FAKE_DECK_PIN_COUNT];
  int level[FAKE_DECK_PIN_COUNT];
  // Driven level of an input pin (IRQ lines): 0/1, or -1 when nothing drives
  // it (broken wire): then a pull-down reads 0 and a pin without pull reads 1
  // (the worst case of a floating input).
  std::function<int(int pin_id)> read_input;
  uint32_t digital_reads = 0;
  std::set<int> touched_pins;                  // pins given to pinMode/digitalWrite
  // SPI
  int spi_depth = 0;  // begin/end nesting
  int spi_errors = 0; // exchange outside a transaction, unbalanced end
  std::vector<SpiTransaction> spi_log;
  // Deck A sharing the bus: returns when the bus is free again if it is
  // taken at now_us (0 or <= now_us: free). spiBeginTransaction waits for it.
  std::function<uint64_t(uint64_t now_us)> bus_busy_until;
  // While deck B waits for the bus the simulated peers (actors) run too, as
  // the other drones do (false: only the air advances, the older model).
  bool bus_wait_runs_peers = false;
  uint64_t spi_wait_us = 0;  // total time deck B waited for the bus
  std::vector<int> dw1000_cs_pins;  // chip selects with a DW1000 behind them
  // EXTI
  std::vector<std::pair<uint8_t, uint8_t>> exti_sources;
  std::vector<uint32_t> exti_lines;
  // estimator queue: accept (if set) decides whether estimatorEnqueue queues
  // (false: upstream's queue full, the measurement is dropped and counted)
  std::vector<measurement_t> measurements;
  std::function<bool(const measurement_t &)> accept;
  uint32_t measurements_dropped = 0;
  bool fail_task_create = false;  // xTaskCreate / xTaskCreateStatic fail (no memory)
  // debug prints
  std::vector<std::string> debug_lines;
  // app channel (CRTP port 13, channel 2): packets to the drone, packets sent back
  std::deque<std::vector<uint8_t>> appchannel_rx;
  std::vector<std::vector<uint8_t>> appchannel_tx;
  // EEPROM key-value storage (storage.h); store_fails: every storageStore returns false
  std::map<std::string, std::vector<uint8_t>> storage;
  bool store_fails = false;
  uint32_t store_writes = 0;
};

// Parameter write by name (as the param task does in flight).
int SetParam(const std::string &group, const std::string &name, double value);
bool GetParam(const std::string &group, const std::string &name, double *value);
// Upstream's persistent parameters (PARAM_PERSISTENT): store the current
// value (cflib's persistent_store), and at boot write every stored value back
// (paramLogicStorageInit, which runs before deckInit). Store returns false for
// a parameter that is not persistent.
bool PersistentStore(const std::string &group, const std::string &name);
void PersistentLoadAtBoot();
void PersistentClearAll();
bool IsPersistent(const std::string &group, const std::string &name);
// Read a log variable's current value as a double (types of log.h).
bool ReadLog(const std::string &group, const std::string &name, double *value);
std::vector<std::string> LogNames(const std::string &group);
std::vector<std::string> ParamNames(const std::string &group);
const DeckDriver *FindDriver(const std::string &name);

}  // namespace fake
