/* Deck-B driver: a second DW1000 deck with its own pins, channel and
 * per-instance state, running the peer DS-TWR engine (uwb_peer_twr.c).
 * Upstream's locodeck.c keeps its radio and algorithm state file-static and
 * claims IO1/RX1/TX1; this driver claims other pins, so the deck GPIO
 * conflict check passes with both decks and the Flow deck v2 fitted. */
#include <math.h>
#include <stdbool.h>
#include <stdint.h>
#include <string.h>

#include "FreeRTOS.h"
#include "task.h"

#include "deck.h"
#include "estimator.h"
#include "estimator_kalman.h"
#include "libdw1000.h"
#include "log.h"
#include "param.h"
#include "system.h"
#include "usec_time.h"

#include "uwb_deck_b.h"
#include "uwb_peer_twr.h"

#define DEBUG_MODULE "UWBB"
#include "debug.h"

#define DECK_B_TASK_NAME "UWBB"
#define DECK_B_TASK_PRI 3 /* same as upstream's LPS deck task */
#define DECK_B_STACK_WORDS (3 * configMINIMAL_STACK_SIZE)
#define DECK_B_LOGGED_PEERS 8u

/* Provided by firmware/patches/0001-*.patch; weak so an unpatched tree still
 * links and falls back to the diagonal variances from the log table. */
extern void estimatorKalmanGetPositionCovXY(point_t *pos, float cov_m2[3]) __attribute__((weak));

static dwDevice_t dwmB;
static uwb_peer_twr_t twrB;
static TaskHandle_t deckBTaskHandle;
static bool isInit;

/* Parameters (group uwbB), read by the deck task every iteration. */
static uint8_t pEnable = 1;
static uint8_t pScheme = UWB_SCHEME_CICU;
static uint8_t pAgentId = 0;
static uint8_t pNAgents = 2;
static float pRateHz = UWB_DEFAULT_RATE_HZ;
static float pSigmaTwrM = UWB_DEFAULT_SIGMA_TWR_M;
static uint32_t pAntDelayTicks = UWB_DEFAULT_ANTENNA_DELAY_TICKS;

/* Log mirrors (group uwbB) */
static float logRateHz;
static uint16_t logLostMask;
static uint8_t logCovSrc;
static uint8_t logPhase;

static uint8_t spiTx[196];
static uint8_t spiRx[196];
static uint16_t spiSpeed = SPI_BAUDRATE_2MHZ;

/* ---- libdw1000 low-level ops on deck B's own chip select ---- */

static void spiWrite(dwDevice_t *dev, const void *header, size_t headerLength, const void *data, size_t dataLength) {
  (void)dev;
  if (headerLength + dataLength > sizeof spiTx) return;
  spiBeginTransaction(spiSpeed);
  digitalWrite(UWB_DECK_B_CS_PIN, LOW);
  memcpy(spiTx, header, headerLength);
  memcpy(spiTx + headerLength, data, dataLength);
  spiExchange(headerLength + dataLength, spiTx, spiRx);
  digitalWrite(UWB_DECK_B_CS_PIN, HIGH);
  spiEndTransaction();
}

static void spiRead(dwDevice_t *dev, const void *header, size_t headerLength, void *data, size_t dataLength) {
  (void)dev;
  if (headerLength + dataLength > sizeof spiTx) return;
  spiBeginTransaction(spiSpeed);
  digitalWrite(UWB_DECK_B_CS_PIN, LOW);
  memcpy(spiTx, header, headerLength);
  memset(spiTx + headerLength, 0, dataLength);
  spiExchange(headerLength + dataLength, spiTx, spiRx);
  memcpy(data, spiRx + headerLength, dataLength);
  digitalWrite(UWB_DECK_B_CS_PIN, HIGH);
  spiEndTransaction();
}

static void spiSetSpeed(dwDevice_t *dev, dwSpiSpeed_t speed) {
  (void)dev;
  spiSpeed = (speed == dwSpiSpeedHigh) ? SPI_BAUDRATE_21MHZ : SPI_BAUDRATE_2MHZ;
}

static void delayms(dwDevice_t *dev, unsigned int delay) {
  (void)dev;
  vTaskDelay(M2T(delay));
}

#ifdef UWB_DECK_B_RESET_PIN
/* The DW1000 RSTn is open drain: pull low, then release (never drive high). */
static void resetChip(dwDevice_t *dev) {
  (void)dev;
  pinMode(UWB_DECK_B_RESET_PIN, OUTPUT);
  digitalWrite(UWB_DECK_B_RESET_PIN, LOW);
  vTaskDelay(M2T(2));
  pinMode(UWB_DECK_B_RESET_PIN, INPUT);
  vTaskDelay(M2T(5));
}
#define DECK_B_RESET_OP resetChip
#else
#define DECK_B_RESET_OP NULL
#endif

static dwOps_t dwOpsB = {
    .spiRead = spiRead,
    .spiWrite = spiWrite,
    .spiSetSpeed = spiSetSpeed,
    .delayms = delayms,
    .reset = DECK_B_RESET_OP,
};

/* ---- estimator glue ---- */

static bool getEstimate(void *ctx, uwb_pos_estimate_t *est, float *z_m) {
  (void)ctx;
  point_t pos;
  float cov[3];
  if (estimatorKalmanGetPositionCovXY) {
    estimatorKalmanGetPositionCovXY(&pos, cov);
    logCovSrc = UWB_COV_SRC_FULL;
  } else {
    static logVarId_t varX = 0xffffu, varY = 0xffffu;
    if (!logVarIdIsValid(varX)) varX = logGetVarId("kalman", "varX");
    if (!logVarIdIsValid(varY)) varY = logGetVarId("kalman", "varY");
    if (!logVarIdIsValid(varX) || !logVarIdIsValid(varY)) {
      logCovSrc = UWB_COV_SRC_NONE;
      return false;
    }
    estimatorKalmanGetEstimatedPos(&pos);
    cov[0] = logGetFloat(varX);
    cov[1] = 0.0f; /* the cross-term is not reachable without the patch */
    cov[2] = logGetFloat(varY);
    logCovSrc = UWB_COV_SRC_DIAG_ONLY;
  }
  if (!isfinite(pos.x) || !isfinite(pos.y) || !isfinite(pos.z)) return false;
  est->x_m = pos.x;
  est->y_m = pos.y;
  est->pxx_m2 = cov[0];
  est->pxy_m2 = cov[1];
  est->pyy_m2 = cov[2];
  *z_m = pos.z;
  return true;
}

static void enqueueDistance(void *ctx, const distanceMeasurement_t *m) {
  (void)ctx;
  estimatorEnqueueDistance(m);
}

static const uwb_peer_twr_ops_t twrOpsB = {.get_estimate = getEstimate, .enqueue_distance = enqueueDistance};

static uwb_peer_twr_config_t paramsToConfig(void) {
  const uwb_peer_twr_config_t c = {
      .enabled = pEnable,
      .scheme = pScheme,
      .agent_id = pAgentId,
      .n_agents = pNAgents,
      .rate_hz = pRateHz,
      .sigma_twr_m = pSigmaTwrM,
      .antenna_delay_ticks = pAntDelayTicks,
  };
  return c;
}

static bool configChanged(const uwb_peer_twr_config_t *a, const uwb_peer_twr_config_t *b) {
  return a->enabled != b->enabled || a->scheme != b->scheme || a->agent_id != b->agent_id ||
         a->n_agents != b->n_agents || a->rate_hz != b->rate_hz || a->sigma_twr_m != b->sigma_twr_m ||
         a->antenna_delay_ticks != b->antenna_delay_ticks;
}

/* ---- task ---- */

void uwbDeckBTaskStep(void) {
  static uwb_peer_twr_config_t applied;
  static bool appliedValid = false;
  const uwb_peer_twr_config_t want = paramsToConfig();
  if (!appliedValid || configChanged(&want, &applied)) {
    if (!uwb_peer_twr_set_config(&twrB, &want, usecTimestamp())) {
      DEBUG_PRINT("uwbB: invalid params (agentId %u nAgents %u rate %.1f), ranging stopped\n",
                  (unsigned)want.agent_id, (unsigned)want.n_agents, (double)want.rate_hz);
    }
    applied = want;
    appliedValid = true;
  }

  const uint64_t now_us = usecTimestamp();
  const uint64_t deadline_us = uwb_peer_twr_next_deadline_us(&twrB);
  uint32_t waitTicks = 0;
  if (deadline_us > now_us) waitTicks = M2T((uint32_t)((deadline_us - now_us + 999u) / 1000u));

  if (ulTaskNotifyTake(pdTRUE, waitTicks) > 0) {
    do {
      uwb_peer_twr_handle_interrupt(&twrB, usecTimestamp());
    } while (digitalRead(UWB_DECK_B_IRQ_PIN) != 0);
  }
  uwb_peer_twr_on_timer(&twrB, usecTimestamp());

  logRateHz = twrB.sched_valid && twrB.phase != UWB_TWR_DISABLED ? twrB.sched.rate_hz : 0.0f;
  logLostMask = (uint16_t)uwb_peer_twr_lost_mask(&twrB);
  logPhase = (uint8_t)twrB.phase;
}

static void deckBTask(void *parameters) {
  (void)parameters;
  systemWaitStart();
  while (1) {
    uwbDeckBTaskStep();
  }
}

/* EXTI line 12 is IO4 (PC12); upstream's exti.c provides a weak default. */
void __attribute__((used)) EXTI12_Callback(void) {
  portBASE_TYPE higherPriorityTaskWoken = pdFALSE;
  if (deckBTaskHandle != NULL) vTaskNotifyGiveFromISR(deckBTaskHandle, &higherPriorityTaskWoken);
  if (higherPriorityTaskWoken) portYIELD();
}

/* ---- deck driver ---- */

static void deckBInit(DeckInfo *info) {
  (void)info;
  if (isInit) return;
  spiBegin();
  pinMode(UWB_DECK_B_CS_PIN, OUTPUT);
  digitalWrite(UWB_DECK_B_CS_PIN, HIGH);
  pinMode(UWB_DECK_B_IRQ_PIN, INPUT);

  dwInit(&dwmB, &dwOpsB);
  if (dwConfigure(&dwmB) != 0) {
    DEBUG_PRINT("uwbB: DW1000 not found on CS IO2\n");
    return;
  }
  dwEnableAllLeds(&dwmB);
  dwTime_t zeroDelay = {.full = 0};
  dwSetAntenaDelay(&dwmB, zeroDelay); /* antenna delay is removed in software (param antDelay) */
  dwNewConfiguration(&dwmB);
  dwSetDefaults(&dwmB);
  dwEnableMode(&dwmB, MODE_SHORTDATA_FAST_ACCURACY);
  dwSetChannel(&dwmB, UWB_DECK_B_CHANNEL);
  dwSetPreambleCode(&dwmB, UWB_DECK_B_PREAMBLE_CODE);
  dwUseSmartPower(&dwmB, true);
  dwCommitConfiguration(&dwmB);

  const uwb_peer_twr_config_t cfg = paramsToConfig();
  uwb_peer_twr_init(&twrB, &dwmB, &twrOpsB, NULL, &cfg, usecTimestamp());

  xTaskCreate(deckBTask, DECK_B_TASK_NAME, DECK_B_STACK_WORDS, NULL, DECK_B_TASK_PRI, &deckBTaskHandle);

  EXTI_InitTypeDef exti;
  SYSCFG_EXTILineConfig(EXTI_PortSourceGPIOC, EXTI_PinSource12);
  exti.EXTI_Line = EXTI_Line12;
  exti.EXTI_Mode = EXTI_Mode_Interrupt;
  exti.EXTI_Trigger = EXTI_Trigger_Rising;
  exti.EXTI_LineCmd = ENABLE;
  EXTI_Init(&exti);

  isInit = true;
}

static bool deckBTest(void) {
  if (!isInit) DEBUG_PRINT("uwbB: init failed\n");
  return isInit;
}

const uwb_peer_twr_t *uwbDeckBEngine(void) { return &twrB; }
dwDevice_t *uwbDeckBDevice(void) { return &dwmB; }
bool uwbDeckBIsInit(void) { return isInit; }

/* vid 0: upstream then matches the driver by the board name in the deck's
 * 1-wire memory (or by CONFIG_DECK_FORCE), never as a second bcLoco. */
static const DeckDriver uwbDeckB = {
    .vid = 0,
    .pid = 0,
    .name = UWB_DECK_B_NAME,
    .usedGpio = UWB_DECK_B_USED_GPIO,
    .usedPeriph = DECK_USING_SPI,
    .requiredEstimator = StateEstimatorTypeKalman,
    .requiredLowInterferenceRadioMode = true,
    .init = deckBInit,
    .test = deckBTest,
};

DECK_DRIVER(uwbDeckB);

PARAM_GROUP_START(deck)
/* Nonzero if deck B is attached and its DW1000 answered (like deck.bcLoco). */
PARAM_ADD_CORE(PARAM_UINT8 | PARAM_RONLY, uwbPeerB, &isInit)
PARAM_GROUP_STOP(deck)

PARAM_GROUP_START(uwbB)
/* 0 stops deck B in flight (radio idle, nothing fused) */
PARAM_ADD(PARAM_UINT8, enable, &pEnable)
/* 0 off (range, do not fuse), 1 simple, 2 CU, 3 CI-CU */
PARAM_ADD(PARAM_UINT8, scheme, &pScheme)
PARAM_ADD(PARAM_UINT8, agentId, &pAgentId)
PARAM_ADD(PARAM_UINT8, nAgents, &pNAgents)
/* requested ranges per second per agent; clamped to 400/(3 nAgents) */
PARAM_ADD(PARAM_FLOAT, rateHz, &pRateHz)
PARAM_ADD(PARAM_FLOAT, sigmaTwr, &pSigmaTwrM)
PARAM_ADD(PARAM_UINT32, antDelay, &pAntDelayTicks)
PARAM_GROUP_STOP(uwbB)

LOG_GROUP_START(uwbB)
LOG_ADD(LOG_FLOAT, rng0, &twrB.peers[0].range_m)
LOG_ADD(LOG_FLOAT, rng1, &twrB.peers[1].range_m)
LOG_ADD(LOG_FLOAT, rng2, &twrB.peers[2].range_m)
LOG_ADD(LOG_FLOAT, rng3, &twrB.peers[3].range_m)
LOG_ADD(LOG_FLOAT, rng4, &twrB.peers[4].range_m)
LOG_ADD(LOG_FLOAT, rng5, &twrB.peers[5].range_m)
LOG_ADD(LOG_FLOAT, rng6, &twrB.peers[6].range_m)
LOG_ADD(LOG_FLOAT, rng7, &twrB.peers[7].range_m)
LOG_ADD(LOG_FLOAT, R0, &twrB.peers[0].r_m2)
LOG_ADD(LOG_FLOAT, R1, &twrB.peers[1].r_m2)
LOG_ADD(LOG_FLOAT, R2, &twrB.peers[2].r_m2)
LOG_ADD(LOG_FLOAT, R3, &twrB.peers[3].r_m2)
LOG_ADD(LOG_FLOAT, R4, &twrB.peers[4].r_m2)
LOG_ADD(LOG_FLOAT, R5, &twrB.peers[5].r_m2)
LOG_ADD(LOG_FLOAT, R6, &twrB.peers[6].r_m2)
LOG_ADD(LOG_FLOAT, R7, &twrB.peers[7].r_m2)
LOG_ADD(LOG_UINT32, nOk, &twrB.cnt.exchanges_ok)
LOG_ADD(LOG_UINT32, nPoll, &twrB.cnt.polls_sent)
LOG_ADD(LOG_UINT32, nTx, &twrB.cnt.frames_sent)
LOG_ADD(LOG_UINT32, nTimeout, &twrB.cnt.timeouts)
LOG_ADD(LOG_UINT32, nBadFrm, &twrB.cnt.bad_frames)
LOG_ADD(LOG_UINT32, nRxFail, &twrB.cnt.rx_failed)
LOG_ADD(LOG_UINT32, nTwrErr, &twrB.cnt.twr_errors)
LOG_ADD(LOG_UINT32, nLateTx, &twrB.cnt.late_tx)
LOG_ADD(LOG_UINT32, nSkip, &twrB.cnt.scheme_skips)
LOG_ADD(LOG_UINT32, nSchedMm, &twrB.cnt.sched_mismatch)
LOG_ADD(LOG_FLOAT, rateHz, &logRateHz)
LOG_ADD(LOG_UINT16, lost, &logLostMask)
LOG_ADD(LOG_UINT8, covSrc, &logCovSrc)
LOG_ADD(LOG_UINT8, phase, &logPhase)
LOG_GROUP_STOP(uwbB)
