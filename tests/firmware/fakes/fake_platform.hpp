// Test-side control of the platform fakes (FreeRTOS, deck GPIO/SPI, EXTI,
// param/log registries, estimator queue, deck driver registry).
#pragma once

#include <cstdint>
#include <functional>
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
};

struct Platform {
  static Platform &Get();
  void Reset();

  // FreeRTOS
  std::vector<CreatedTask> tasks;
  uint32_t notify_count = 0;
  // ulTaskNotifyTake(ticks) blocks here: advance the world up to ticks ms or
  // until a notification arrives. Default: the fake air's RunUntil.
  std::function<void(uint32_t ticks)> block;

  // GPIO
  int mode[FAKE_DECK_PIN_COUNT];
  int level[FAKE_DECK_PIN_COUNT];
  std::function<int(int pin_id)> read_input;  // value of an input pin (IRQ lines)
  std::set<int> touched_pins;                  // pins given to pinMode/digitalWrite
  // SPI
  int spi_depth = 0;  // begin/end nesting
  int spi_errors = 0; // exchange outside a transaction, unbalanced end
  std::vector<SpiTransaction> spi_log;
  std::vector<int> dw1000_cs_pins;  // chip selects with a DW1000 behind them
  // EXTI
  std::vector<std::pair<uint8_t, uint8_t>> exti_sources;
  std::vector<uint32_t> exti_lines;
  // estimator queue
  std::vector<measurement_t> measurements;
  // debug prints
  std::vector<std::string> debug_lines;
};

// Parameter write by name (as the param task does in flight).
int SetParam(const std::string &group, const std::string &name, double value);
// Read a log variable's current value as a double (types of log.h).
bool ReadLog(const std::string &group, const std::string &name, double *value);
std::vector<std::string> LogNames(const std::string &group);
std::vector<std::string> ParamNames(const std::string &group);
const DeckDriver *FindDriver(const std::string &name);

}  // namespace fake
