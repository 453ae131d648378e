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

#include "app_channel.h"
#include "autoconf.h"
#include "deck.h"
#include "estimator.h"
#include "estimator_kalman.h"
#include "libdw1000.h"
#include "log.h"
#include "param.h"
#include "static_mem.h"
#include "storage.h"
#include "system.h"
#include "usec_time.h"

#include "uwb_deck_b.h"
#include "uwb_peer_twr.h"

#define DEBUG_MODULE "UWBB"
#include "debug.h"

#define DECK_B_TASK_NAME "UWBB"
#define DECK_B_TASK_PRI 3 /* same as upstream's LPS deck task */
/* The task's stack, static (upstream's STATIC_MEM_TASK_ALLOC, not the heap):
 * `make firmware-stack` measures the worst path (a pairwise REQ_B handed off
 * into a full queue's event path: 1,476 B with the switch-out frame when this
 * was set, firmware/README.md "Stack budget") and fails below a 25 % margin.
 * 500 words = 2,000 B (35 %). */
#define DECK_B_STACK_WORDS 500
#define DECK_B_LOGGED_PEERS 8u

/* Provided by firmware/patches/0001-*.patch; weak so an unpatched tree still
 * links and falls back to the diagonal variances from the log table. */
extern void estimatorKalmanGetPositionCovXY(point_t *pos, float cov_m2[3]) __attribute__((weak));
extern void estimatorKalmanGetSnapshot(float S[9], float R[9], float P[81]) __attribute__((weak));

static dwDevice_t dwmB;
static uwb_peer_twr_t twrB;
/* The pairwise scheme's factors toward UWB_PW_MAX_AGENTS - 1 peers, static
 * (no malloc). Main RAM: upstream fills the 64 KiB CCM to within ~0.6 KiB
 * at 2a18fc29, so it does not fit there (measured: firmware/README.md). */
static uwb_pw_link_t pwB;
/* The broadcast protocol's table (uwb_swarm_ranging.h, 32 neighbours),
 * static like the factors (uwbB.protocol = 1). */
static uwb_sr_t srB;
static TaskHandle_t deckBTaskHandle;
static bool isInit;
STATIC_MEM_TASK_ALLOC(deckBTask, DECK_B_STACK_WORDS);

/* Parameters (group uwbB), read by the deck task every iteration; all
 * persistent (stored with cflib's persistent_store, loaded before deck init).
 * agentId / nAgents start unset: a drone boots silent until configured. */
static uint8_t pEnable = 1;
static uint8_t pScheme = UWB_SCHEME_CICU;
static uint8_t pAgentId = UWB_DECK_B_UNSET;
static uint8_t pNAgents = UWB_DECK_B_UNSET;
static float pRateHz = UWB_DEFAULT_RATE_HZ;
static float pSigmaTwrM = UWB_DEFAULT_SIGMA_TWR_M;
static uint32_t pAntDelayTicks = UWB_DEFAULT_ANTENNA_DELAY_TICKS;
static uint8_t pProtocol = UWB_PROTOCOL_TDMA;
static uint16_t pPeriodMs = UWB_BCAST_DEFAULT_PERIOD_MS;

/* Log mirrors (group uwbB) */
static float logRateHz;
static uint32_t logLostMask;
static uint8_t logCovSrc;
static float logPxyM2; /* the cross-term is in no upstream log: the ground tools read it here */
static uint8_t logPhase;
static uint8_t logNeighbours;
static uint8_t health = UWB_DECK_B_NOT_INIT;
static uint32_t nIrqStuck;
static uint32_t nWatchdog;

/* ---- swarm key and frame counter (issue 24, uwb_auth.h) ----
 * The key arrives in an app-channel packet from the ground tool
 * (scripts/crazyflie/swarm_config.py: UWB_DECK_B_KEY_PACKET_*), lives only in
 * the engine (RAM, never a parameter or log variable, never printed) and is
 * gone at power-off: the ground tool provisions it after every boot, until
 * then deck B is silent (health UWB_DECK_B_NO_KEY). The reply carries the
 * key's id (uwb_auth_key_id), which the log variable keyId shows too, so the
 * ground can check every drone holds the same key without reading it. The
 * frame counter's reservation is persistent (storage key UWB_DECK_B_CTR_KEY,
 * one write per boot and per UWB_AUTH_CTR_RESERVE frames), so a rebooted
 * drone starts above every counter it used and its peers take it back. */
static uint32_t logKeyId;
static uint32_t ctrReserved; /* the reservation written to storage: counters below it may be used */
static bool ctrStorageOk;

static float pAreaX0 = -100.0f, pAreaX1 = 100.0f, pAreaY0 = -100.0f, pAreaY1 = 100.0f;

static uint8_t spiTx[196];
static uint8_t spiRx[196];
static uint16_t spiSpeed = SPI_BAUDRATE_2MHZ;
static uint32_t expectedChanCtrl;
static uint64_t lastProbeUs;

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

/* High speed follows upstream's Kconfig choice for the Loco deck
 * (DECK_LOCO_SPI_SPEED_21MHZ default, _12MHZ for long or noisy wiring). */
static void spiSetSpeed(dwDevice_t *dev, dwSpiSpeed_t speed) {
  (void)dev;
  if (speed != dwSpiSpeedHigh) {
    spiSpeed = SPI_BAUDRATE_2MHZ;
  } else {
#if defined(CONFIG_DECK_LOCO_SPI_SPEED_12MHZ)
    spiSpeed = SPI_BAUDRATE_12MHZ;
#else
    spiSpeed = SPI_BAUDRATE_21MHZ;
#endif
  }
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

/* Configure the chip for deck B and check it answers afterwards (upstream's
 * Loco deck does the same SYS_MASK read). Returns a UWB_DECK_B_* health. */
static uint8_t configureChip(void) {
  if (dwConfigure(&dwmB) != 0) return UWB_DECK_B_NOT_INIT;
  dwEnableAllLeds(&dwmB);
  dwTime_t zeroDelay = {.full = 0};
  dwSetAntenaDelay(&dwmB, zeroDelay); /* antenna delay is removed in software (param antDelay) */
  dwNewConfiguration(&dwmB);
  dwSetDefaults(&dwmB);
  /* dwSetDefaults masks RX-failed; unmasked it never interrupts, and a latched
   * error bit then makes dwHandleInterrupt drop the next good frame. */
  dwInterruptOnReceiveFailed(&dwmB, true);
  dwEnableMode(&dwmB, MODE_SHORTDATA_FAST_ACCURACY);
  dwSetChannel(&dwmB, UWB_DECK_B_CHANNEL);
  dwSetPreambleCode(&dwmB, UWB_DECK_B_PREAMBLE_CODE);
  dwUseSmartPower(&dwmB, true);
  dwCommitConfiguration(&dwmB);
  if (dwSpiRead32(&dwmB, SYS_MASK, 0) == 0xFFFFFFFFul) return UWB_DECK_B_SPI_DEAD; /* MISO floating */
  expectedChanCtrl = dwSpiRead32(&dwmB, CHAN_CTRL, 0);
  return UWB_DECK_B_OK;
}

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
  logPxyM2 = cov[1];
  est->pyy_m2 = cov[2];
  *z_m = pos.z;
  return true;
}

static void enqueueDistance(void *ctx, const distanceMeasurement_t *m) {
  (void)ctx;
  estimatorEnqueueDistance(m);
}

/* Pairwise own half: false when upstream's queue refused it (the scheme then
 * does not commit). The patched estimator (firmware/patches) says whether it
 * queued and takes the anchor relative to its position at apply time. */
static bool enqueuePairwise(void *ctx, const distanceMeasurement_t *rel, const distanceMeasurement_t *abs) {
  (void)ctx;
#ifdef ESTIMATOR_HAS_DISTANCE_RELATIVE
  (void)abs;
  measurement_t m;
  m.type = MeasurementTypeDistanceRelative;
  m.data.distance = *rel;
  return estimatorEnqueue(&m);
#else
  (void)rel; /* unpatched: absolute anchor, and no way to know about a drop */
  estimatorEnqueueDistance(abs);
  return true;
#endif
}

#ifdef ESTIMATOR_HAS_STATE_SCALAR
/* Pairwise with the whole filter (firmware/patches): the snapshot of the
 * latest iteration, and each own half as one state scalar (an increment with
 * its row over the 9 states); false when the queue refused it. */
static bool getKalman(void *ctx, uwb_pw_kalman_t *k) {
  (void)ctx;
  if (!estimatorKalmanGetSnapshot) return false;
  estimatorKalmanGetSnapshot(k->S, k->R, k->P);
  return true;
}

static bool enqueueStateScalar(void *ctx, const float h[UWB_PW_KF_N], float error, float std_dev) {
  (void)ctx;
  _Static_assert(ESTIMATOR_STATE_SCALAR_DIM == UWB_PW_KF_N, "the state scalar's row covers upstream's 9 states");
  measurement_t m;
  m.type = MeasurementTypeStateScalar;
  memcpy(m.data.stateScalar.h, h, sizeof m.data.stateScalar.h);
  m.data.stateScalar.error = error;
  m.data.stateScalar.stdDev = std_dev;
  return estimatorEnqueue(&m);
}
#define DECK_B_KALMAN_OPS .get_kalman = getKalman, .enqueue_state_scalar = enqueueStateScalar,
#else
#define DECK_B_KALMAN_OPS /* unpatched: the position-only prior and the distance hand-off */
#endif

#ifdef ESTIMATOR_HAS_DISTANCE_SCALED
/* Scheme ci (firmware/patches): the distance, then the filter's whole
 * covariance scaled by 1/omega in the same iteration. */
static void enqueueDistanceScaled(void *ctx, const distanceMeasurement_t *d, float covScale) {
  (void)ctx;
  measurement_t m;
  m.type = MeasurementTypeDistanceScaled;
  m.data.distanceScaled.distance = *d;
  m.data.distanceScaled.covScale = covScale;
  estimatorEnqueue(&m);
}
#define DECK_B_CI_OPS .enqueue_distance_scaled = enqueueDistanceScaled,
#else
#define DECK_B_CI_OPS /* unpatched: scheme 5 (ci) is refused */
#endif

static const uwb_peer_twr_ops_t twrOpsB = {.get_estimate = getEstimate,
                                           .enqueue_distance = enqueueDistance,
                                           .enqueue_pairwise = enqueuePairwise,
                                           DECK_B_KALMAN_OPS DECK_B_CI_OPS};

static uwb_peer_twr_config_t paramsToConfig(void) {
  const uwb_peer_twr_config_t c = {
      .enabled = pEnable,
      .scheme = pScheme,
      .agent_id = pAgentId,
      .n_agents = pNAgents,
      .rate_hz = pRateHz,
      .sigma_twr_m = pSigmaTwrM,
      .antenna_delay_ticks = pAntDelayTicks,
      .protocol = pProtocol,
      .period_ms = pPeriodMs,
  };
  return c;
}

static bool configChanged(const uwb_peer_twr_config_t *a, const uwb_peer_twr_config_t *b) {
  return a->enabled != b->enabled || a->scheme != b->scheme || a->agent_id != b->agent_id ||
         a->n_agents != b->n_agents || a->rate_hz != b->rate_hz || a->sigma_twr_m != b->sigma_twr_m ||
         a->antenna_delay_ticks != b->antenna_delay_ticks || a->protocol != b->protocol ||
         a->period_ms != b->period_ms;
}

/* ---- swarm key and counters ---- */

/* At boot: start at the stored reservation (1 on a fresh drone) and store the
 * next one before any counter of this block is used. */
static void reserveCountersAtBoot(void) {
  uint8_t b[4] = {0, 0, 0, 0};
  uint32_t start = 1u;
  if (storageFetch(UWB_DECK_B_CTR_KEY, b, sizeof b) == sizeof b) {
    start = (uint32_t)b[0] | ((uint32_t)b[1] << 8) | ((uint32_t)b[2] << 16) | ((uint32_t)b[3] << 24);
    if (start == 0u) start = 1u;
  }
  uint32_t next = start > UINT32_MAX - UWB_AUTH_CTR_RESERVE ? UINT32_MAX : start + UWB_AUTH_CTR_RESERVE;
  for (unsigned i = 0; i < 4u; i++) b[i] = (uint8_t)(next >> (8u * i));
  ctrStorageOk = storageStore(UWB_DECK_B_CTR_KEY, b, sizeof b);
  if (!ctrStorageOk) {
    /* Without a stored reservation a reboot would reuse counters: send nothing. */
    DEBUG_PRINT("uwbB: cannot store the frame-counter reservation: deck B stays silent\n");
    next = start;
  }
  ctrReserved = next;
  twrB.auth.tx.next = start;
  twrB.auth.tx.limit = next;
}

/* In flight: extend the reservation when half of it is used. */
static void extendCounters(void) {
  if (!ctrStorageOk || twrB.auth.tx.next + UWB_AUTH_CTR_RESERVE / 2u < ctrReserved) return;
  if (ctrReserved > UINT32_MAX - UWB_AUTH_CTR_RESERVE) return; /* exhausted: a new key and reset are due */
  const uint32_t next = ctrReserved + UWB_AUTH_CTR_RESERVE;
  uint8_t b[4];
  for (unsigned i = 0; i < 4u; i++) b[i] = (uint8_t)(next >> (8u * i));
  if (!storageStore(UWB_DECK_B_CTR_KEY, b, sizeof b)) return; /* frames stop at the old limit (nCtrExh) */
  ctrReserved = next;
  uwb_peer_twr_extend_ctr(&twrB, next);
}

/* One app-channel packet, if any: the key (UWB_DECK_B_KEY_PACKET_*). The
 * buffer is wiped after use so the key stays nowhere but in the engine. */
static void pollKeyPacket(void) {
  uint8_t p[APPCHANNEL_MTU];
  const size_t n = appchannelReceiveDataPacket(p, sizeof p, 0);
  if (n == 0u) return;
  if (n < 3u || p[0] != UWB_DECK_B_KEY_PACKET_MAGIC0 || p[1] != UWB_DECK_B_KEY_PACKET_MAGIC1) {
    memset(p, 0, sizeof p);
    return; /* another app's packet */
  }
  uint8_t reply[7] = {UWB_DECK_B_KEY_PACKET_MAGIC0, UWB_DECK_B_KEY_PACKET_MAGIC1, UWB_DECK_B_KEY_REPLY_BAD, 0, 0, 0, 0};
  if (n == UWB_DECK_B_KEY_PACKET_BYTES && p[2] == UWB_DECK_B_KEY_PACKET_SET) {
    uwb_auth_key_t key;
    uwb_auth_key_from_bytes(&key, &p[3]);
    if (key.k0 == 0u && key.k1 == 0u) {
      reply[2] = UWB_DECK_B_KEY_REPLY_BAD; /* the all-zero key is "none" */
    } else {
      uwb_peer_twr_set_auth(&twrB, &key, twrB.auth.tx.next, ctrReserved, usecTimestamp());
      logKeyId = uwb_auth_key_id(&key);
      reply[2] = UWB_DECK_B_KEY_REPLY_OK;
      DEBUG_PRINT("uwbB: swarm key set (id %08lx)\n", (unsigned long)logKeyId);
    }
    memset(&key, 0, sizeof key);
  } else if (n == 3u && p[2] == UWB_DECK_B_KEY_PACKET_CLEAR) {
    uwb_peer_twr_set_auth(&twrB, NULL, 0u, 0u, usecTimestamp());
    logKeyId = 0;
    reply[2] = UWB_DECK_B_KEY_REPLY_OK;
  }
  memset(p, 0, sizeof p);
  for (unsigned i = 0; i < 4u; i++) reply[3 + i] = (uint8_t)(logKeyId >> (8u * i));
  (void)appchannelSendDataPacket(reply, sizeof reply);
}

static void applyArea(void) {
  static float applied[4] = {NAN, NAN, NAN, NAN};
  const float want[4] = {pAreaX0, pAreaX1, pAreaY0, pAreaY1};
  if (memcmp(applied, want, sizeof want) == 0) return;
  memcpy(applied, want, sizeof want);
  if (!(isfinite(pAreaX0) && isfinite(pAreaX1) && isfinite(pAreaY0) && isfinite(pAreaY1)) || !(pAreaX0 < pAreaX1) ||
      !(pAreaY0 < pAreaY1)) {
    DEBUG_PRINT("uwbB: invalid area (areaX0 < areaX1, areaY0 < areaY1 expected): keeping the last one\n");
    return;
  }
  uwb_plausible_t pl = twrB.plaus;
  uwb_plausible_set_area(&pl, pAreaX0, pAreaX1, pAreaY0, pAreaY1);
  uwb_peer_twr_set_plausible(&twrB, &pl);
}

/* ---- task ---- */

static bool configured(const uwb_peer_twr_config_t *c) {
  return c->agent_id != UWB_DECK_B_UNSET && c->n_agents != UWB_DECK_B_UNSET;
}

/* Upstream's watchdog idea, on a fixed period (one 5-byte SPI read): check
 * the chip still holds its configuration; if it lost it (reset, power
 * glitch) configure it again and restart the schedule. */
static void healthProbe(uint64_t now_us) {
  if (now_us - lastProbeUs < (uint64_t)UWB_DECK_B_HEALTH_PROBE_MS * 1000u) return;
  lastProbeUs = now_us;
  const uint32_t chan = dwSpiRead32(&dwmB, CHAN_CTRL, 0);
  if (chan == expectedChanCtrl) {
    if (health == UWB_DECK_B_CONFIG_LOST || health == UWB_DECK_B_SPI_DEAD) health = UWB_DECK_B_OK;
    return;
  }
  nWatchdog++;
  health = chan == 0xFFFFFFFFul ? UWB_DECK_B_SPI_DEAD : UWB_DECK_B_CONFIG_LOST;
  DEBUG_PRINT("uwbB: watchdog: DW1000 %s, reconfiguring\n",
              health == UWB_DECK_B_SPI_DEAD ? "not answering" : "lost its configuration");
  if (configureChip() == UWB_DECK_B_OK) {
    uwb_peer_twr_restart(&twrB, usecTimestamp());
    health = UWB_DECK_B_OK;
  }
}

void uwbDeckBTaskStep(void) {
  static uwb_peer_twr_config_t applied;
  static bool appliedValid = false;
  static bool saidNoKey = false;
  pollKeyPacket();
  extendCounters();
  applyArea();
  if (!twrB.auth.have_key && health == UWB_DECK_B_OK) health = UWB_DECK_B_NO_KEY;
  if (twrB.auth.have_key && health == UWB_DECK_B_NO_KEY) health = UWB_DECK_B_OK;
  if (!twrB.auth.have_key && !saidNoKey) {
    DEBUG_PRINT("uwbB: no swarm key: provision it with scripts/crazyflie/swarm_config.py (silent until then)\n");
    saidNoKey = true;
  }
  if (twrB.auth.have_key) saidNoKey = false;
  const uwb_peer_twr_config_t want = paramsToConfig();
  if (!appliedValid || configChanged(&want, &applied)) {
    if (!configured(&want)) {
      uwb_peer_twr_config_t off = want;
      off.enabled = 0;
      (void)uwb_peer_twr_set_config(&twrB, &off, usecTimestamp());
      if (health == UWB_DECK_B_OK) health = UWB_DECK_B_UNCONFIGURED;
      DEBUG_PRINT("uwbB: not configured: set uwbB.agentId and uwbB.nAgents (silent until then)\n");
    } else {
      if (health == UWB_DECK_B_UNCONFIGURED) health = twrB.auth.have_key ? UWB_DECK_B_OK : UWB_DECK_B_NO_KEY;
      if (!uwb_peer_twr_set_config(&twrB, &want, usecTimestamp())) {
        DEBUG_PRINT("uwbB: invalid params (agentId %u nAgents %u rate %.1f protocol %u period %u scheme %u), "
                    "ranging stopped\n",
                    (unsigned)want.agent_id, (unsigned)want.n_agents, (double)want.rate_hz, (unsigned)want.protocol,
                    (unsigned)want.period_ms, (unsigned)want.scheme);
      }
    }
    applied = want;
    appliedValid = true;
  }

  const uint64_t now_us = usecTimestamp();
  uint64_t deadline_us = uwb_peer_twr_next_deadline_us(&twrB);
  const uint64_t probe_us = lastProbeUs + (uint64_t)UWB_DECK_B_HEALTH_PROBE_MS * 1000u;
  if (probe_us < deadline_us) deadline_us = probe_us;
  uint32_t waitTicks = 0;
  if (deadline_us > now_us) waitTicks = M2T((uint32_t)((deadline_us - now_us + 999u) / 1000u));

  /* The EXTI is edge-triggered: a line that went high unseen (e.g. the mask
   * rewritten over a latched status) gives no edge, so a timer wake-up also
   * looks at the level. */
  if (ulTaskNotifyTake(pdTRUE, waitTicks) > 0 || digitalRead(UWB_DECK_B_IRQ_PIN) != 0) {
    /* Bounded: a broken IRQ wire reads high (without the pull-down) or a
     * stuck chip must not spin this priority-3 task and starve the estimator. */
    unsigned loops = 0;
    do {
      uwb_peer_twr_handle_interrupt(&twrB, usecTimestamp());
      loops++;
    } while (digitalRead(UWB_DECK_B_IRQ_PIN) != 0 && loops < UWB_DECK_B_IRQ_MAX_LOOPS);
    if (loops >= UWB_DECK_B_IRQ_MAX_LOOPS && digitalRead(UWB_DECK_B_IRQ_PIN) != 0) nIrqStuck++;
  }
  uwb_peer_twr_on_timer(&twrB, usecTimestamp());
  healthProbe(usecTimestamp());

  /* Broadcast: ranges come at the period's rate; rateHz caps the ones fused. */
  logRateHz = twrB.sched_valid && twrB.phase != UWB_TWR_DISABLED
                  ? (twrB.cfg.protocol == UWB_PROTOCOL_BROADCAST ? twrB.cfg.rate_hz : twrB.sched.rate_hz)
                  : 0.0f;
  logLostMask = uwb_peer_twr_lost_mask(&twrB);
  logPhase = (uint8_t)twrB.phase;
  logNeighbours = twrB.cfg.protocol == UWB_PROTOCOL_BROADCAST ? (uint8_t)uwb_sr_neighbours(&srB) : 0u;
}

static void deckBTask(void *parameters) {
  (void)parameters;
  systemWaitStart();
  while (1) {
    uwbDeckBTaskStep();
  }
}

/* The EXTI line of the IRQ pin (EXTI5 for IO2/PB5, EXTI12 for IO4/PC12);
 * upstream's exti.c provides weak defaults. */
void __attribute__((used)) UWB_DECK_B_EXTI_CALLBACK(void) {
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
  /* The DW1000 drives IRQ high when active: a pull-down keeps a broken wire low. */
  pinMode(UWB_DECK_B_IRQ_PIN, INPUT_PULLDOWN);

  dwInit(&dwmB, &dwOpsB);
  health = configureChip();
  if (health != UWB_DECK_B_OK) {
    DEBUG_PRINT("uwbB: DW1000 %s on %s\n", health == UWB_DECK_B_SPI_DEAD ? "not answering after configure" : "not found",
                UWB_DECK_B_PINOUT_NAME);
    return;
  }

  const uwb_peer_twr_config_t cfg = paramsToConfig();
  uwb_peer_twr_init_ex(&twrB, &dwmB, &twrOpsB, NULL, &cfg, usecTimestamp(), &pwB, &srB);
  reserveCountersAtBoot();
  lastProbeUs = usecTimestamp();

  deckBTaskHandle = STATIC_MEM_TASK_CREATE(deckBTask, deckBTask, DECK_B_TASK_NAME, NULL, DECK_B_TASK_PRI);
  if (deckBTaskHandle == NULL) { /* never isInit on a task that does not run */
    health = UWB_DECK_B_NOT_INIT;
    DEBUG_PRINT("uwbB: task creation failed\n");
    return;
  }

  EXTI_InitTypeDef exti;
  SYSCFG_EXTILineConfig(UWB_DECK_B_IRQ_PORT_SOURCE, UWB_DECK_B_IRQ_PIN_SOURCE);
  exti.EXTI_Line = UWB_DECK_B_IRQ_EXTI_LINE;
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

/* Upstream's deck status convention: 0 healthy, non-zero an error code. */
static uint8_t deckBStatus(void) {
  return health == UWB_DECK_B_UNCONFIGURED || health == UWB_DECK_B_NO_KEY ? UWB_DECK_B_OK : health;
}

uint8_t uwbDeckBHealth(void) { return health; }

#ifdef UWB_DECK_B_HOST_TEST
void uwbDeckBHostPowerOn(void) {
  memset(&twrB, 0, sizeof twrB);
  memset(&dwmB, 0, sizeof dwmB);
  memset(&pwB, 0, sizeof pwB);
  memset(&srB, 0, sizeof srB);
  pProtocol = UWB_PROTOCOL_TDMA;
  pPeriodMs = UWB_BCAST_DEFAULT_PERIOD_MS;
  deckBTaskHandle = NULL;
  isInit = false;
  pEnable = 1;
  pScheme = UWB_SCHEME_CICU;
  pAgentId = UWB_DECK_B_UNSET;
  pNAgents = UWB_DECK_B_UNSET;
  pRateHz = UWB_DEFAULT_RATE_HZ;
  pSigmaTwrM = UWB_DEFAULT_SIGMA_TWR_M;
  pAntDelayTicks = UWB_DEFAULT_ANTENNA_DELAY_TICKS;
  health = UWB_DECK_B_NOT_INIT;
  nIrqStuck = nWatchdog = 0;
  spiSpeed = SPI_BAUDRATE_2MHZ;
  lastProbeUs = 0;
  logRateHz = 0.0f;
  logLostMask = 0;
  logCovSrc = logPhase = logNeighbours = 0;
  logPxyM2 = 0.0f;
  logKeyId = 0;
  ctrReserved = 0;
  ctrStorageOk = false;
  pAreaX0 = pAreaY0 = -100.0f;
  pAreaX1 = pAreaY1 = 100.0f;
}
#endif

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
    .status = deckBStatus,
};

DECK_DRIVER(uwbDeckB);

PARAM_GROUP_START(deck)
/**
 * @brief Nonzero if deck B (a second, rewired Loco deck named uwbPeerB) is attached and its DW1000 answered
 */
PARAM_ADD(PARAM_UINT8 | PARAM_RONLY, uwbPeerB, &isInit)
PARAM_GROUP_STOP(deck)

/**
 * Deck B: peer DS-TWR with the swarm on UWB channel 5, each range fused by
 * the scheme (off / simple / CU / CI-CU / pairwise / ci). All persistent: set them with the
 * ground tool scripts/crazyflie/swarm_config.py, which also stores them.
 */
PARAM_GROUP_START(uwbB)
/**
 * @brief 0 stops deck B in flight (radio idle, nothing sent or fused); 1 runs it (default)
 */
PARAM_ADD(PARAM_UINT8 | PARAM_PERSISTENT, enable, &pEnable)
/**
 * @brief Scheme: 0 off (range and log, do not fuse), 1 simple, 2 CU, 3 CI-CU (default), 4 pairwise (Luft 2018), 5 ci (split covariance intersection)
 */
PARAM_ADD(PARAM_UINT8 | PARAM_PERSISTENT, scheme, &pScheme)
/**
 * @brief This agent's id (TDMA slot), 0 ... nAgents-1, unique in the swarm; 255 = unset (silent, default)
 */
PARAM_ADD(PARAM_UINT8 | PARAM_PERSISTENT, agentId, &pAgentId)
/**
 * @brief Swarm size N (2 ... 32; pairwise 2 ... 8), the same on every agent; 255 = unset (silent, default)
 */
PARAM_ADD(PARAM_UINT8 | PARAM_PERSISTENT, nAgents, &pNAgents)
/**
 * @brief Ranges per second per agent (Hz, >= 0.5): TDMA's rate, clamped to 400/(3 nAgents) (pairwise: 400/(4 nAgents)); broadcast: at most this many fused
 */
PARAM_ADD(PARAM_FLOAT | PARAM_PERSISTENT, rateHz, &pRateHz)
/**
 * @brief Ranging protocol: 0 TDMA (default), 1 broadcast swarm ranging (one frame per periodMs, ranges to every neighbour; not with scheme 4)
 */
PARAM_ADD(PARAM_UINT8 | PARAM_PERSISTENT, protocol, &pProtocol)
/**
 * @brief Broadcast: period of this agent's frame (ms, 5 ... 1000, default 50), the same on every agent
 */
PARAM_ADD(PARAM_UINT16 | PARAM_PERSISTENT, periodMs, &pPeriodMs)
/**
 * @brief TWR noise sigma the scheme assumes (m)
 */
PARAM_ADD(PARAM_FLOAT | PARAM_PERSISTENT, sigmaTwr, &pSigmaTwrM)
/**
 * @brief TX + RX antenna delay of the path (DW1000 ticks of 15.65 ps), calibrated per deck
 */
PARAM_ADD(PARAM_UINT32 | PARAM_PERSISTENT, antDelay, &pAntDelayTicks)
/**
 * @brief Flight area, lowest x (m): a peer claiming a position outside the area is refused (nImplaus)
 */
PARAM_ADD(PARAM_FLOAT | PARAM_PERSISTENT, areaX0, &pAreaX0)
/**
 * @brief Flight area, highest x (m)
 */
PARAM_ADD(PARAM_FLOAT | PARAM_PERSISTENT, areaX1, &pAreaX1)
/**
 * @brief Flight area, lowest y (m)
 */
PARAM_ADD(PARAM_FLOAT | PARAM_PERSISTENT, areaY0, &pAreaY0)
/**
 * @brief Flight area, highest y (m); ranges beyond its diagonal + 10 m are refused too
 */
PARAM_ADD(PARAM_FLOAT | PARAM_PERSISTENT, areaY1, &pAreaY1)
PARAM_GROUP_STOP(uwbB)

/**
 * Deck B's ranges, counters and state.
 */
LOG_GROUP_START(uwbB)
/** @brief Last DS-TWR range to peer 0 (m) */
LOG_ADD(LOG_FLOAT, rng0, &twrB.peers[0].range_m)
/** @brief Last DS-TWR range to peer 1 (m) */
LOG_ADD(LOG_FLOAT, rng1, &twrB.peers[1].range_m)
/** @brief Last DS-TWR range to peer 2 (m) */
LOG_ADD(LOG_FLOAT, rng2, &twrB.peers[2].range_m)
/** @brief Last DS-TWR range to peer 3 (m) */
LOG_ADD(LOG_FLOAT, rng3, &twrB.peers[3].range_m)
/** @brief Last DS-TWR range to peer 4 (m) */
LOG_ADD(LOG_FLOAT, rng4, &twrB.peers[4].range_m)
/** @brief Last DS-TWR range to peer 5 (m) */
LOG_ADD(LOG_FLOAT, rng5, &twrB.peers[5].range_m)
/** @brief Last DS-TWR range to peer 6 (m) */
LOG_ADD(LOG_FLOAT, rng6, &twrB.peers[6].range_m)
/** @brief Last DS-TWR range to peer 7 (m) */
LOG_ADD(LOG_FLOAT, rng7, &twrB.peers[7].range_m)
/** @brief Last R handed to the estimator for peer 0 (m^2) */
LOG_ADD(LOG_FLOAT, R0, &twrB.peers[0].r_m2)
/** @brief Last R handed to the estimator for peer 1 (m^2) */
LOG_ADD(LOG_FLOAT, R1, &twrB.peers[1].r_m2)
/** @brief Last R handed to the estimator for peer 2 (m^2) */
LOG_ADD(LOG_FLOAT, R2, &twrB.peers[2].r_m2)
/** @brief Last R handed to the estimator for peer 3 (m^2) */
LOG_ADD(LOG_FLOAT, R3, &twrB.peers[3].r_m2)
/** @brief Last R handed to the estimator for peer 4 (m^2) */
LOG_ADD(LOG_FLOAT, R4, &twrB.peers[4].r_m2)
/** @brief Last R handed to the estimator for peer 5 (m^2) */
LOG_ADD(LOG_FLOAT, R5, &twrB.peers[5].r_m2)
/** @brief Last R handed to the estimator for peer 6 (m^2) */
LOG_ADD(LOG_FLOAT, R6, &twrB.peers[6].r_m2)
/** @brief Last R handed to the estimator for peer 7 (m^2) */
LOG_ADD(LOG_FLOAT, R7, &twrB.peers[7].r_m2)
/** @brief Ranges completed as responder */
LOG_ADD(LOG_UINT32, nOk, &twrB.cnt.exchanges_ok)
/** @brief Polls sent */
LOG_ADD(LOG_UINT32, nPoll, &twrB.cnt.polls_sent)
/** @brief All frames sent */
LOG_ADD(LOG_UINT32, nTx, &twrB.cnt.frames_sent)
/** @brief Exchanges abandoned (lost frame, silent peer) */
LOG_ADD(LOG_UINT32, nTimeout, &twrB.cnt.timeouts)
/** @brief Frames rejected (length, type, CRC, fields) */
LOG_ADD(LOG_UINT32, nBadFrm, &twrB.cnt.bad_frames)
/** @brief Radio receive errors (collisions, PHY/FCS errors) */
LOG_ADD(LOG_UINT32, nRxFail, &twrB.cnt.rx_failed)
/** @brief Exchanges with inconsistent timestamps */
LOG_ADD(LOG_UINT32, nTwrErr, &twrB.cnt.twr_errors)
/** @brief Finals abandoned as late (checked before dwStartTransmit, HPDWARN after) */
LOG_ADD(LOG_UINT32, nLateTx, &twrB.cnt.late_tx)
/** @brief Ranges not fused (no estimate, no peer covariance, refused or non-finite) */
LOG_ADD(LOG_UINT32, nSkip, &twrB.cnt.scheme_skips)
/** @brief Polls announcing another slot length or N, or our own id */
LOG_ADD(LOG_UINT32, nSchedMm, &twrB.cnt.sched_mismatch)
/** @brief Slot phase re-adoptions from heard Polls */
LOG_ADD(LOG_UINT32, nResync, &twrB.cnt.resyncs)
/** @brief Interrupt wake-ups that left the IRQ line high after the bounded loop */
LOG_ADD(LOG_UINT32, nIrqStuck, &nIrqStuck)
/** @brief Health watchdog trips (chip lost its configuration or stopped answering) */
LOG_ADD(LOG_UINT32, nWdog, &nWatchdog)
/** @brief Effective ranging rate (Hz, 0 when disabled or unconfigured) */
LOG_ADD(LOG_FLOAT, rateHz, &logRateHz)
/** @brief Bit k set: peer k marked lost (TDMA) */
LOG_ADD(LOG_UINT32, lost, &logLostMask)
/** @brief Own position covariance cross-term P_xy at the last range (m^2; 0 without the patch) */
LOG_ADD(LOG_FLOAT, pxy, &logPxyM2)
/** @brief Covariance source: 2 patched estimator, 1 diagonal only, 0 none */
LOG_ADD(LOG_UINT8, covSrc, &logCovSrc)
/** @brief Pairwise: own halves of joint updates handed to the estimator (both roles) */
LOG_ADD(LOG_UINT32, nPwOk, &pwB.cnt.applied)
/** @brief Pairwise: Reports lost after our Final (pair unresolved until the peer's next frame) */
LOG_ADD(LOG_UINT32, nPwLost, &pwB.cnt.reports_lost)
/** @brief Pairwise: refusals received (NAK Reports) */
LOG_ADD(LOG_UINT32, nPwNak, &pwB.cnt.naks)
/** @brief Pairwise: own halves the estimator queue refused (full): not committed */
LOG_ADD(LOG_UINT32, nPwDrop, &pwB.cnt.handoff_drops)
/** @brief Peer frames refused: authentication tag wrong (forged, altered, wrong key, reply to another frame) */
LOG_ADD(LOG_UINT32, nForged, &twrB.cnt.forged)
/** @brief Peer frames refused: counter already seen or too old (replayed) */
LOG_ADD(LOG_UINT32, nReplay, &twrB.cnt.replayed)
/** @brief Peer frames refused: authentic but implausible (area, covariance, range, sender = destination) */
LOG_ADD(LOG_UINT32, nImplaus, &twrB.cnt.implausible)
/** @brief Peer frames refused: old wire version (unauthenticated firmware) */
LOG_ADD(LOG_UINT32, nOldVer, &twrB.cnt.old_version)
/** @brief Peer frames for us that no exchange awaited (dropped unchecked) */
LOG_ADD(LOG_UINT32, nUnexp, &twrB.cnt.unexpected)
/** @brief Frames not sent: frame-counter reservation used up (storage failing) */
LOG_ADD(LOG_UINT32, nCtrExh, &twrB.cnt.ctr_exhausted)
/** @brief Id of the swarm key in use (uwb_auth_key_id; 0: none): the same on every drone of the swarm */
LOG_ADD(LOG_UINT32, keyId, &logKeyId)
/** @brief Broadcast: ranges obtained but not fused (beyond rateHz per second) */
LOG_ADD(LOG_UINT32, nUnfused, &twrB.cnt.unfused)
/** @brief Broadcast: frames of a new sender refused, neighbour table (32) full */
LOG_ADD(LOG_UINT32, nTblFull, &twrB.cnt.table_full)
/** @brief Frames of the other protocol (TDMA heard in broadcast or the reverse): the swarm is on two protocols */
LOG_ADD(LOG_UINT32, nOtherPr, &twrB.cnt.other_protocol)
/** @brief Broadcast: neighbours in the table */
LOG_ADD(LOG_UINT8, nNeigh, &logNeighbours)
/** @brief Engine state: 0 disabled, 1 listening, 2-6 in an exchange, 7 broadcast frame programmed */
LOG_ADD(LOG_UINT8, phase, &logPhase)
/** @brief Deck health: 0 ok, 1 no DW1000 at init, 2 SPI dead, 3 config lost (reconfiguring), 4 unconfigured, 5 no swarm key */
LOG_ADD(LOG_UINT8, health, &health)
LOG_GROUP_STOP(uwbB)
