/* Peer DS-TWR protocol engine; behaviour documented in uwb_peer_twr.h and
 * uwb_schedule.h. Every piece of state lives in the uwb_peer_twr_t. */
#include "uwb_peer_twr.h"

#include <math.h>
#include <stddef.h>
#include <string.h>

#include "uwb_dstwr.h"
#include "uwb_twr_frames.h"

/* Delayed transmissions ignore the low 9 bits of the programmed time. */
#define DW_DELAYED_TX_MASK (~(uint64_t)0x1FF)
/* 1 tick = 1/63.8976 us; ticks -> us as ticks * 5 / 319488 (integers, no soft double). */
static uint64_t ticks_to_us(uint64_t ticks) { return ticks * 5u / 319488u; }

/* 1 us = 63897.6 ticks = 319488/5, exact in integers (no soft double on the M4). */
static uint64_t us_to_ticks(uint32_t us) { return (uint64_t)us * 319488u / 5u; }

/* dwNewReceive idles the chip itself (TRXOFF) and dwSetDefaults would be a
 * no-op in RX mode, so neither dwIdle nor dwSetDefaults is needed here. */
static void start_listen(uwb_peer_twr_t *t) {
  dwNewReceive(t->dev);
  dwStartReceive(t->dev);
}

static void go_listen(uwb_peer_twr_t *t) {
  t->phase = UWB_TWR_LISTEN;
  start_listen(t);
}

/* Append the authentication trailer (uwb_auth.h) to the body_len bytes in
 * buf: the next own counter, bound to reply_to (the counter of the peer frame
 * this one answers, 0 for a Poll). The frame's length, or -1 if nothing may
 * be sent (no key, counter reservation used up: counted). */
static int seal_frame(uwb_peer_twr_t *t, uint8_t *buf, int body_len, size_t cap, uint32_t reply_to) {
  if (body_len <= 0 || !t->auth.have_key) return -1;
  const uint32_t ctr = uwb_auth_tx_next(&t->auth.tx);
  if (ctr == 0u) {
    t->cnt.ctr_exhausted++;
    return -1;
  }
  const int n = uwb_auth_seal(&t->auth.key, buf, (size_t)body_len, cap, ctr, reply_to);
  if (n < 0) return -1;
  t->auth.last_tx_ctr = ctr;
  return n;
}

/* Immediate transmission (Poll, Answer, Report) of a body sealed here; false
 * if it could not be sealed (nothing sent). dwNewTransmit idles the chip itself. */
static bool transmit(uwb_peer_twr_t *t, uint8_t *buf, int body_len, size_t cap, uint32_t reply_to,
                     bool wait_for_response) {
  const int len = seal_frame(t, buf, body_len, cap, reply_to);
  if (len < 0) return false;
  dwNewTransmit(t->dev);
  dwSetData(t->dev, buf, (unsigned int)len);
  dwWaitForResponse(t->dev, wait_for_response);
  dwStartTransmit(t->dev);
  t->cnt.frames_sent++;
  return true;
}

/* Lead of the programmed delayed-TX time over the radio's clock now; 0 if it
 * is already past (beyond half the 40-bit range counts as past). */
static uint64_t lead_ticks(uwb_peer_twr_t *t, uint64_t programmed_ticks) {
  dwTime_t now_dw;
  dwGetSystemTimestamp(t->dev, &now_dw);
  const uint64_t lead = uwb_dw_ticks_diff(programmed_ticks, now_dw.full & UWB_DW_TICKS_MASK);
  return lead > (UWB_DW_TICKS_MASK >> 1) ? 0u : lead;
}

/* A late delayed transmission: count it and listen again at once (the chip
 * must not sit waiting for its clock to wrap). */
static void abandon_late_tx(uwb_peer_twr_t *t) {
  t->cnt.late_tx++;
  t->phase = UWB_TWR_LISTEN;
  start_listen(t); /* dwNewReceive issues TRXOFF, cancelling a pending delayed TX */
}

static bool config_valid(const uwb_peer_twr_t *t, const uwb_peer_twr_config_t *c) {
  const bool bcast = c->protocol == UWB_PROTOCOL_BROADCAST;
  /* Pairwise is a joint update bound to one unicast exchange: TDMA only. */
  /* ci inflates the estimator's covariance: only with the patched estimator's hook. */
  const bool scheme_ok = c->scheme <= (uint8_t)UWB_SCHEME_CICU ||
                         (!bcast && c->scheme == UWB_TWR_SCHEME_PAIRWISE && t->pw != NULL &&
                          c->n_agents <= UWB_PW_MAX_AGENTS) ||
                         (c->scheme == UWB_TWR_SCHEME_CI && t->ops != NULL && t->ops->enqueue_distance_scaled != NULL);
  const bool protocol_ok = c->protocol == UWB_PROTOCOL_TDMA ||
                           (bcast && t->sr != NULL && c->period_ms >= UWB_SR_MIN_PERIOD_MS &&
                            c->period_ms <= UWB_SR_MAX_PERIOD_MS);
  return c->n_agents >= 2u && c->n_agents <= UWB_MAX_AGENTS && c->agent_id < c->n_agents && scheme_ok &&
         protocol_ok && isfinite(c->rate_hz) && c->rate_hz >= UWB_SCHEDULE_MIN_RATE_HZ && isfinite(c->sigma_twr_m) &&
         c->sigma_twr_m > 0.0f;
}

static bool broadcast_on(const uwb_peer_twr_t *t) {
  return t->sr != NULL && t->cfg.protocol == UWB_PROTOCOL_BROADCAST;
}

static bool pairwise_on(const uwb_peer_twr_t *t) {
  return t->pw != NULL && t->cfg.scheme == UWB_TWR_SCHEME_PAIRWISE;
}

/* ---- pairwise bookkeeping (uwb_pairwise.h) ---- */

_Static_assert(UWB_PW_MAX_AGENTS >= 2u && UWB_PW_MAX_AGENTS <= 16u, "UWB_PW_MAX_AGENTS in 2..16");
_Static_assert(UWB_MAX_AGENTS <= 32u, "lost mask: one bit per agent in 32 bits");
_Static_assert(UWB_MAX_AGENTS <= UWB_POLL_N_AGENTS_MASK, "n_agents must fit the Poll");
_Static_assert(UWB_MAX_AGENTS <= UWB_SR_MAX_NEIGHBOURS + 1u, "broadcast: every peer fits the neighbour table");




/* The requester's exchange ended without a Report (lost frame, late Final,
 * restart): the scheme must know whether the peer can have applied it. */
static void pw_end_request(uwb_peer_twr_t *t) {
  if (t->pw != NULL) uwb_pw_link_end_request(t->pw, t->now_us);
}

static void pw_end_exchange(uwb_peer_twr_t *t) {
  pw_end_request(t);
  if (t->pw != NULL) t->pw->have_req_a = 0;
}


/* The engine's books of one own half handed off (uwb_pw_link.c). */
static void note_hand_off(uwb_peer_twr_t *t, const uwb_pw_handoff_t *ho, uint8_t peer) {
  if (ho->step == UWB_STEP_FUSED) {
    if (!ho->queued || peer >= UWB_MAX_AGENTS) return;
    uwb_peer_stats_t *ps = &t->peers[peer];
    ps->z_m = (float)ho->meas.z_m;
    ps->r_m2 = (float)ho->meas.r_m2;
    ps->fused++;
  } else if (ho->step != UWB_STEP_SCHEME_OFF) { /* the hand-off cannot express it: not committed */
    t->cnt.scheme_skips++;
    if (ho->step == UWB_STEP_NOT_FINITE) t->cnt.not_finite++;
  }
}

/* Own slot of round t->round. */
static uint64_t own_slot_us(const uwb_peer_twr_t *t) {
  return t->round_start_us + (uint64_t)t->cfg.agent_id * t->sched.slot_us;
}

/* (Re)start ranging: listen one full round before the first Poll so an
 * existing slot phase can be adopted instead of colliding with it. */
static void bcast_restart(uwb_peer_twr_t *t);

static void restart(uwb_peer_twr_t *t, uint64_t now_us) {
  if (t->phase != UWB_TWR_DISABLED) dwIdle(t->dev); /* disabled: idled when it stopped, or never started */
  pw_end_exchange(t);
  if (!t->cfg.enabled || !t->sched_valid || !t->auth.have_key) {
    t->phase = UWB_TWR_DISABLED;
    return;
  }
  for (unsigned i = 0; i < UWB_MAX_AGENTS; i++) t->peers[i].misses = 0;
  if (broadcast_on(t)) {
    bcast_restart(t);
    return;
  }
  t->round = 0;
  t->round_start_us = now_us + t->sched.round_us;
  t->next_slot_us = own_slot_us(t);
  go_listen(t);
}

static void note_alive(uwb_peer_twr_t *t, uint8_t id) {
  if (id < UWB_MAX_AGENTS) t->peers[id].misses = 0;
}

uint32_t uwb_peer_twr_lost_mask(const uwb_peer_twr_t *t) {
  uint32_t mask = 0;
  for (unsigned i = 0; i < UWB_MAX_AGENTS; i++) {
    if (t->peers[i].misses >= UWB_LOST_AFTER_MISSES) mask |= 1u << i;
  }
  return mask;
}

/* ---- initiator ---- */

/* Pairwise requester: snapshot the own estimate, REQ_A in l->scratch_req_a
 * (true; false if none: no estimate, busy), REQ_B kept for the Final. */
static bool pw_request(uwb_peer_twr_t *t, uint8_t target) {
  return uwb_pw_link_request(t->pw, t->ops, t->ops_ctx, t->now_us, target, t->seq);
}

static void send_poll(uwb_peer_twr_t *t, uint8_t target) {
  t->seq++;
  t->peer = target;
  uint8_t buf[UWB_POLL_PW_FRAME_BYTES];
  bool with_req_a = false;
  uint64_t blocked_us = 0;
  if (pairwise_on(t)) {
    /* Reading the estimate may wait for the Kalman mutex: the radio clock
     * says how long, and the Poll's late_us includes it. */
    dwTime_t before, after;
    dwGetSystemTimestamp(t->dev, &before);
    with_req_a = pw_request(t, target);
    dwGetSystemTimestamp(t->dev, &after);
    blocked_us = ticks_to_us(uwb_dw_ticks_diff(after.full & UWB_DW_TICKS_MASK, before.full & UWB_DW_TICKS_MASK));
  }
  /* The task wakes on a 1 ms tick, so the Poll leaves up to a tick after the
   * slot start; saying by how much lets listeners recover the true phase. */
  const uint64_t late_us = (t->now_us > t->next_slot_us ? t->now_us - t->next_slot_us : 0u) + blocked_us;
  const uwb_poll_frame_t poll = {.sender_id = t->cfg.agent_id,
                                 .dest_id = target,
                                 .seq = t->seq,
                                 .round = (uint16_t)t->round,
                                 .slot_us = t->sched.slot_us,
                                 .n_agents = t->cfg.n_agents,
                                 .late_us = (uint16_t)(late_us > 0xFFFFu ? 0xFFFFu : late_us)};
  int len = -1;
  if (with_req_a) {
    len = uwb_poll_pw_encode(&poll, &t->pw->scratch_req_a, buf, sizeof buf);
    if (len < 0) { /* a non-finite estimate is never sent: a plain Poll */
      uwb_pw_abort(&t->pw->agent, 0);
      t->pw->pending = 0;
      t->pw->cnt.plain++;
    }
  }
  if (len < 0) len = uwb_poll_encode(&poll, buf, sizeof buf);
  t->phase = UWB_TWR_WAIT_ANSWER;
  t->deadline_us = t->now_us + UWB_ANSWER_TIMEOUT_US;
  if (!transmit(t, buf, len, sizeof buf, 0u, true)) {
    pw_end_request(t); /* nothing went out */
    go_listen(t);
    return;
  }
  t->cnt.polls_sent++;
}

static int final_v1(uwb_peer_twr_t *t, uint8_t *buf, size_t cap);

/* pw: the Answer-PW's gen/flags, or NULL for a plain Answer. */
static void on_answer(uwb_peer_twr_t *t, const uwb_answer_frame_t *a, const uwb_answer_pw_frame_t *pw,
                      uint64_t t_rx_ticks) {
  if (t->phase != UWB_TWR_WAIT_ANSWER || a->dest_id != t->cfg.agent_id || a->sender_id != t->peer ||
      a->seq != t->seq) {
    start_listen(t);
    return;
  }
  note_alive(t, a->sender_id);
  const bool pw_final = t->pw != NULL && t->pw->pending == 1u && pw != NULL;
  if (t->pw != NULL && t->pw->pending == 1u && pw == NULL) {
    pw_end_request(t); /* a peer on another scheme: plain Final, nothing pairwise happens */
    t->pw->cnt.plain++;
  }
  /* The responder's certain gen settles our unresolved pair before the Final
   * can open a second question on it (uwb_pw_abort). */
  if (pw_final) uwb_pw_link_answer(t->pw, t->now_us, pw->sender_id, pw->gen, pw->flags);
  dwTime_t tx;
  dwGetTransmitTimestamp(t->dev, &tx); /* the register still holds our Poll's departure */
  t->t_tx_poll = tx.full & UWB_DW_TICKS_MASK;
  t->t_rx_answer = t_rx_ticks;
  const uint64_t programmed = uwb_dw_ticks_add(t_rx_ticks, us_to_ticks(UWB_FINAL_DELAY_US));
  t->t_tx_final = programmed & DW_DELAYED_TX_MASK;

  uint8_t buf[UWB_PW_REQ_B_FRAME_BYTES > UWB_PEER_MSG_FRAME_BYTES ? UWB_PW_REQ_B_FRAME_BYTES
                                                                  : UWB_PEER_MSG_FRAME_BYTES];
  int len;
  if (pw_final) {
    uwb_pw_req_b_msg_t *b = &t->pw->final_msg;
    b->t_tx_poll_ticks = t->t_tx_poll;
    b->t_rx_answer_ticks = t->t_rx_answer;
    b->t_tx_final_ticks = t->t_tx_final;
    len = uwb_pw_req_b_encode(b, buf, sizeof buf);
    if (len < 0) { /* cannot happen: REQ_A of the same request encoded */
      pw_end_request(t);
      t->cnt.bad_frames++;
      go_listen(t);
      return;
    }
  } else {
    len = final_v1(t, buf, sizeof buf);
  }
  len = seal_frame(t, buf, len, sizeof buf, t->auth.reply_ctr); /* bound to the Answer */
  if (len < 0) {
    pw_end_request(t); /* nothing goes out */
    go_listen(t);
    return;
  }
  dwNewTransmit(t->dev);
  dwSetData(t->dev, buf, (unsigned int)len);
  const dwTime_t at = {.full = programmed};
  dwSetTxRxTime(t->dev, at);
  /* Pairwise: the chip turns its receiver on as the Final leaves (as
   * upstream's TWR tag does), so the Report is heard however late this task
   * services the TX-done interrupt (deck A or the Flow deck on the bus). */
  dwWaitForResponse(t->dev, pw_final);
  /* Last moment to give up cleanly: what is left is dwStartTransmit's own SPI. */
  if (lead_ticks(t, programmed) < us_to_ticks(UWB_FINAL_MIN_LEAD_US)) {
    pw_end_request(t); /* no Final went out: the peer cannot have applied anything */
    abandon_late_tx(t);
    return;
  }
  t->phase = UWB_TWR_SEND_FINAL;
  t->deadline_us = t->now_us + UWB_FINAL_DELAY_US + UWB_ANSWER_TIMEOUT_US;
  dwStartTransmit(t->dev);
  t->cnt.frames_sent++;
  /* The bus may still have stalled (deck A) between the check and TXSTRT. */
  if (dwSpiRead32(t->dev, SYS_STATUS, 0) & UWB_DW_SYS_STATUS_HPDWARN) {
    dwSpiWrite32(t->dev, SYS_STATUS, 0, UWB_DW_SYS_STATUS_HPDWARN);
    t->cnt.frames_sent--;
    pw_end_request(t); /* idled before its time: never sent */
    abandon_late_tx(t);
  }
}

/* The v1 Final (uwb_peer_msg.h): timestamps, own estimate and covariance. */
static int final_v1(uwb_peer_twr_t *t, uint8_t *buf, size_t cap) {
  uwb_peer_msg_t m;
  memset(&m, 0, sizeof m);
  m.sender_id = t->cfg.agent_id;
  m.dest_id = t->peer;
  m.seq = t->seq;
  m.t_tx_poll_ticks = t->t_tx_poll;
  m.t_rx_answer_ticks = t->t_rx_answer;
  m.t_tx_final_ticks = t->t_tx_final;
  uwb_pos_estimate_t est;
  float z_m = 0.0f;
  /* Reading the estimate waits for the Kalman mutex: the late check comes after it. */
  if (t->ops != NULL && t->ops->get_estimate != NULL && t->ops->get_estimate(t->ops_ctx, &est, &z_m)) {
    m.x_m = (float)est.x_m;
    m.y_m = (float)est.y_m;
    m.pxx_m2 = (float)est.pxx_m2;
    m.pxy_m2 = (float)est.pxy_m2;
    m.pyy_m2 = (float)est.pyy_m2;
    m.flags = UWB_PEER_MSG_FLAG_POS_VALID | UWB_PEER_MSG_FLAG_COV_VALID;
  }
  int len = uwb_peer_msg_encode(&m, buf, cap);
  if (len < 0) {
    /* A non-finite or invalid estimate is never sent; the range still is. */
    m.x_m = m.y_m = m.pxx_m2 = m.pxy_m2 = m.pyy_m2 = 0.0f;
    m.flags = 0;
    len = uwb_peer_msg_encode(&m, buf, cap);
  }
  return len;
}

/* ---- responder ---- */

/* Slot phase from a heard Poll. The sender's slot start is
 *   now - (time since the Poll's RMARKER, from the radio clock)
 *       - UWB_TX_TO_RMARKER_US - (how late the sender sent it, in the Poll),
 * so neither the sender's tick jitter nor our interrupt latency enters. */
static void adopt_phase(uwb_peer_twr_t *t, const uwb_poll_frame_t *p, uint64_t t_rx_ticks) {
  if (p->slot_us != t->sched.slot_us || p->n_agents != t->cfg.n_agents || p->sender_id >= t->cfg.n_agents) {
    t->cnt.sched_mismatch++;
    return;
  }
  dwTime_t now_dw;
  dwGetSystemTimestamp(t->dev, &now_dw);
  const uint64_t since_rx_us = ticks_to_us(uwb_dw_ticks_diff(now_dw.full & UWB_DW_TICKS_MASK, t_rx_ticks));
  const uint64_t slot = t->sched.slot_us, round_len = t->sched.round_us;
  const uint64_t offset = since_rx_us + UWB_TX_TO_RMARKER_US + p->late_us + (uint64_t)p->sender_id * slot;
  if (t->now_us < offset || since_rx_us > slot) return; /* stale frame or clock trouble */
  uint64_t start = t->now_us - offset; /* start of the sender's round p->round */
  uint32_t round = p->round;
  if (t->cfg.agent_id < p->sender_id) { /* our slot of that round is over */
    start += round_len;
    round++;
  }
  const uint64_t new_slot = start + (uint64_t)t->cfg.agent_id * slot;
  const uint64_t old_slot = t->next_slot_us;
  const uint64_t err = new_slot > old_slot ? new_slot - old_slot : old_slot - new_slot;
  if (err > UWB_SYNC_TOLERANCE_US || (uint16_t)round != (uint16_t)t->round) {
    t->round = round;
    t->round_start_us = start;
    t->next_slot_us = new_slot;
    t->cnt.resyncs++;
  }
}

/* req_a: the pairwise REQ_A that followed the Poll in its frame, or NULL. */
static void on_poll(uwb_peer_twr_t *t, const uwb_poll_frame_t *p, const uwb_pw_req_a_msg_t *req_a,
                    uint64_t t_rx_ticks) {
  if (p->sender_id == t->cfg.agent_id) { /* another agent uses our id */
    t->cnt.sched_mismatch++;
    start_listen(t);
    return;
  }
  note_alive(t, p->sender_id);
  if (t->phase == UWB_TWR_LISTEN) adopt_phase(t, p, t_rx_ticks);
  if (p->dest_id != t->cfg.agent_id || t->phase != UWB_TWR_LISTEN) {
    start_listen(t);
    return;
  }
  uint8_t buf[UWB_ANSWER_PW_FRAME_BYTES];
  int len;
  if (pairwise_on(t) && req_a != NULL) {
    uwb_pw_link_t *l = t->pw;
    if (!uwb_pw_link_poll(l, t->now_us, p->sender_id, req_a)) {
      start_listen(t);
      return;
    }
    const int idx = uwb_pw_find_peer(&l->agent, p->sender_id);
    const uwb_answer_pw_frame_t a = {
        .sender_id = t->cfg.agent_id, .dest_id = p->sender_id, .seq = p->seq, .gen = l->agent.peers[idx].gen,
        .flags = 0};
    len = uwb_answer_pw_encode(&a, buf, sizeof buf);
  } else {
    if (t->pw != NULL) t->pw->have_req_a = 0;
    const uwb_answer_frame_t a = {.sender_id = t->cfg.agent_id, .dest_id = p->sender_id, .seq = p->seq};
    len = uwb_answer_encode(&a, buf, sizeof buf);
  }
  t->peer = p->sender_id;
  t->seq = p->seq;
  t->t_rx_poll = t_rx_ticks;
  t->phase = UWB_TWR_WAIT_FINAL;
  t->deadline_us = t->now_us + UWB_FINAL_TIMEOUT_US;
  if (!transmit(t, buf, len, sizeof buf, t->auth.reply_ctr, true)) { /* bound to the Poll */
    if (t->pw != NULL) t->pw->have_req_a = 0;
    go_listen(t);
  }
}

/* Responder: the DS-TWR range from the initiator's three timestamps and ours.
 * false (counted, listening again) if they are inconsistent. */
static bool measure_range(uwb_peer_twr_t *t, uint64_t t_tx_poll, uint64_t t_rx_answer, uint64_t t_tx_final,
                          uint64_t t_rx_ticks, float *range_m) {
  dwTime_t tx;
  dwGetTransmitTimestamp(t->dev, &tx); /* our Answer's departure */
  const uwb_dstwr_timestamps_t ts = {
      .t_tx_poll_ticks = t_tx_poll,
      .t_rx_answer_ticks = t_rx_answer,
      .t_tx_final_ticks = t_tx_final,
      .t_rx_poll_ticks = t->t_rx_poll,
      .t_tx_answer_ticks = tx.full & UWB_DW_TICKS_MASK,
      .t_rx_final_ticks = t_rx_ticks,
  };
  t->t_tx_answer = ts.t_tx_answer_ticks;
  if (uwb_dstwr_range_m(&ts, (float)t->cfg.antenna_delay_ticks, range_m) != UWB_DSTWR_OK) {
    t->cnt.twr_errors++;
    go_listen(t);
    return false;
  }
  if (uwb_plausible_range(&t->plaus, *range_m) != 0) { /* farther than the area allows */
    t->cnt.implausible++;
    go_listen(t);
    return false;
  }
  uwb_peer_stats_t *ps = &t->peers[t->peer];
  ps->range_m = *range_m;
  ps->ranges++;
  t->cnt.exchanges_ok++;
  return true;
}

static bool read_estimate(uwb_peer_twr_t *t, uwb_pos_estimate_t *self, float *z_m) {
  *z_m = 0.0f;
  return t->ops != NULL && t->ops->get_estimate != NULL && t->ops->get_estimate(t->ops_ctx, self, z_m);
}

/* A range with the peer's estimate through the scheme step into the estimator
 * (TDMA's Final and broadcast alike); ps (may be NULL) gets the peer's books. */
static void fuse_range(uwb_peer_twr_t *t, uwb_peer_stats_t *ps, float range_m, const uwb_pos_estimate_t *self,
                       float z_m, const uwb_peer_msg_t *m) {
  distanceMeasurement_t dist;
  uwb_range_meas_t meas;
  float cov_scale = 1.0f;
  const bool ci = t->cfg.scheme == UWB_TWR_SCHEME_CI;
  const uwb_step_result_t r =
      ci ? uwb_range_step_ci(range_m, t->cfg.sigma_twr_m, self, z_m, m, &dist, &meas, &cov_scale)
         : uwb_range_step((uwb_scheme_t)t->cfg.scheme, range_m, t->cfg.sigma_twr_m, self, z_m, m, &dist, &meas, NULL);
  if (r == UWB_STEP_FUSED) {
    if (ps != NULL) {
      ps->z_m = (float)meas.z_m;
      ps->r_m2 = (float)meas.r_m2;
      ps->fused++;
    }
    if (ci) t->ops->enqueue_distance_scaled(t->ops_ctx, &dist, cov_scale); /* config_valid: not NULL */
    else if (t->ops->enqueue_distance != NULL) t->ops->enqueue_distance(t->ops_ctx, &dist);
  } else if (r != UWB_STEP_SCHEME_OFF) {
    if (r == UWB_STEP_NOT_FINITE) t->cnt.not_finite++;
    t->cnt.scheme_skips++;
  }
}

static void on_final(uwb_peer_twr_t *t, const uwb_peer_msg_t *m, uint64_t t_rx_ticks) {
  note_alive(t, m->sender_id);
  if (t->phase != UWB_TWR_WAIT_FINAL || m->dest_id != t->cfg.agent_id || m->sender_id != t->peer ||
      m->seq != t->seq) {
    start_listen(t);
    return;
  }
  float range_m = 0.0f;
  if (!measure_range(t, m->t_tx_poll_ticks, m->t_rx_answer_ticks, m->t_tx_final_ticks, t_rx_ticks, &range_m)) return;
  uwb_peer_stats_t *ps = &t->peers[m->sender_id];
  if (pairwise_on(t)) { /* a plain exchange (no own estimate at the requester): range only */
    t->pw->have_req_a = 0;
    t->pw->cnt.plain++;
    t->cnt.scheme_skips++;
    go_listen(t);
    return;
  }

  uwb_pos_estimate_t self;
  float z_m;
  const bool have_self = read_estimate(t, &self, &z_m);
  fuse_range(t, ps, range_m, have_self ? &self : NULL, z_m, m);
  go_listen(t);
}

/* Pairwise responder, Final = REQ_B: range, joint update (our half to the
 * estimator now), Report back with what the requester needs. A refusal is
 * reported too (NAK: nothing changed here). */
static void on_req_b(uwb_peer_twr_t *t, const uwb_pw_req_b_msg_t *b, uint64_t t_rx_ticks) {
  note_alive(t, b->h.sender_id);
  uwb_pw_link_t *l = t->pw;
  if (t->phase != UWB_TWR_WAIT_FINAL || l == NULL || !l->have_req_a || b->h.dest_id != t->cfg.agent_id ||
      b->h.sender_id != t->peer || b->h.seq != t->seq) {
    start_listen(t);
    return;
  }
  l->have_req_a = 0;
  if (uwb_pw_request_from_wire(&l->req_a, b, &l->rq) != 0) { /* REQ_A and REQ_B of different requests */
    t->cnt.bad_frames++;
    go_listen(t);
    return;
  }
  float range_m = 0.0f;
  if (!measure_range(t, b->t_tx_poll_ticks, b->t_rx_answer_ticks, b->t_tx_final_ticks, t_rx_ticks, &range_m)) return;

  uwb_pw_handoff_t ho;
  const uwb_pw_status_t st = uwb_pw_link_respond(l, t->ops, t->ops_ctx, t->now_us, range_m, t->cfg.sigma_twr_m,
                                                 b->h.sender_id, &ho);
  if (st == UWB_PW_OK) {
    note_hand_off(t, &ho, b->h.sender_id);
  } else {
    t->cnt.scheme_skips++;
  }
  uwb_pw_report_to_wire(&l->rep, &l->rep_msg);
  const int len = uwb_pw_report_encode(&l->rep_msg, l->tx, sizeof l->tx);
  if (len < 0) { /* the requester times out: the pair becomes unresolved, settled by gen later */
    go_listen(t);
    return;
  }
  t->phase = UWB_TWR_SEND_REPORT;
  t->deadline_us = t->now_us + UWB_REPORT_TX_TIMEOUT_US;
  if (!transmit(t, l->tx, len, sizeof l->tx, t->auth.reply_ctr, false)) go_listen(t); /* bound to the REQ_B */
}

/* Pairwise requester: the Report of our exchange; our half of the update. */
static void on_report(uwb_peer_twr_t *t, const uwb_pw_report_msg_t *m) {
  note_alive(t, m->h.sender_id);
  uwb_pw_link_t *l = t->pw;
  if (t->phase != UWB_TWR_WAIT_REPORT || l == NULL || l->pending != 2u || m->h.dest_id != t->cfg.agent_id ||
      m->h.sender_id != t->peer || m->h.seq != t->seq) {
    start_listen(t);
    return;
  }
  uwb_pw_report_t *rep = &l->rep;
  uwb_pw_report_from_wire(m, rep);
  uwb_pw_handoff_t ho;
  const uwb_pw_status_t st = uwb_pw_link_report(l, t->ops, t->ops_ctx, t->now_us, t->cfg.sigma_twr_m, &ho);
  if (st == UWB_PW_BAD_ARG) { /* no own estimate: unresolved, as if the Report were lost */
    t->cnt.scheme_skips++;
    go_listen(t);
    return;
  }
  if (st == UWB_PW_OK) {
    note_hand_off(t, &ho, m->h.sender_id);
  } else if (st != UWB_PW_NAK) {
    t->cnt.scheme_skips++;
  }
  go_listen(t);
}

/* ---- broadcast (issue 23, uwb_swarm_ranging.h) ---- */

static uint32_t bc_rand(uwb_peer_twr_t *t) { /* xorshift32: never 0 once seeded non-zero */
  uint32_t x = t->bc_rnd;
  x ^= x << 13;
  x ^= x >> 17;
  x ^= x << 5;
  t->bc_rnd = x;
  return x;
}

static uint64_t dw_now_ticks(uwb_peer_twr_t *t) {
  dwTime_t now_dw;
  dwGetSystemTimestamp(t->dev, &now_dw);
  return now_dw.full & UWB_DW_TICKS_MASK;
}

/* Wake-up (MCU us) for a frame at `at` (radio clock), read against the radio now. */
static void bc_schedule(uwb_peer_twr_t *t, uint64_t at, uint64_t now_ticks) {
  t->bc_next_ticks = at & UWB_DW_TICKS_MASK;
  const uint64_t ahead_us = ticks_to_us(uwb_dw_ticks_diff(t->bc_next_ticks, now_ticks));
  t->bc_wake_us = t->now_us + (ahead_us > UWB_BCAST_TX_LEAD_US ? ahead_us - UWB_BCAST_TX_LEAD_US : 0u);
}

/* A new table (a new key, ids or period: the old windows and frames mean
 * nothing), listening at once, the first frame somewhere in the first period
 * (unsynchronised starts, as the simulator's). */
static void bcast_restart(uwb_peer_twr_t *t) {
  uwb_sr_t *sr = t->sr;
  const uint32_t age = (uint32_t)t->cfg.period_ms * UWB_BCAST_AGE_PERIODS;
  (void)uwb_sr_init(sr, t->cfg.agent_id, t->cfg.period_ms, (uint16_t)(age > 0xFFFFu ? 0xFFFFu : age), &t->auth.key);
  sr->plausible = t->plaus;
  sr->antenna_delay_ticks = (float)t->cfg.antenna_delay_ticks;
  const uint64_t now_ticks = dw_now_ticks(t);
  if (t->bc_rnd == 0u) t->bc_rnd = (uint32_t)(now_ticks ^ (now_ticks >> 32)) ^ (0x9E3779B9u * (t->cfg.agent_id + 1u));
  if (t->bc_rnd == 0u) t->bc_rnd = 1u;
  const uint32_t offset_us = bc_rand(t) % ((uint32_t)t->cfg.period_ms * 1000u);
  bc_schedule(t, uwb_dw_ticks_add(now_ticks, us_to_ticks(UWB_BCAST_TX_LEAD_US + offset_us)), now_ticks);
  go_listen(t);
}

/* Our frame: estimate, instant, frame (the shared code seals it with the
 * engine's counter), delayed transmission with the receiver on after it. */
static void bcast_send(uwb_peer_twr_t *t) {
  uwb_sr_t *sr = t->sr;
  uwb_pos_estimate_t est;
  float z_m = 0.0f;
  const bool have = t->ops != NULL && t->ops->get_estimate != NULL && t->ops->get_estimate(t->ops_ctx, &est, &z_m);
  uint64_t now_ticks = dw_now_ticks(t); /* after the estimate: reading it may wait for the Kalman mutex */
  uint64_t at = t->bc_next_ticks;
  if (lead_ticks(t, at) < us_to_ticks(UWB_BCAST_TX_LEAD_US / 2u)) { /* woke late: the first instant still safe */
    at = uwb_dw_ticks_add(now_ticks, us_to_ticks(UWB_BCAST_TX_LEAD_US));
  }
  if (!have) { /* no estimate to send: no frame (a frame without one would be refused as implausible) */
    t->cnt.scheme_skips++;
    bc_schedule(t, uwb_dw_ticks_add(at, us_to_ticks((uint32_t)t->cfg.period_ms * 1000u)), now_ticks);
    return;
  }
  const uwb_sr_state_t me = {(float)est.x_m, (float)est.y_m, (float)est.pxx_m2, (float)est.pxy_m2, (float)est.pyy_m2};
  const uint64_t tx_ts = at & DW_DELAYED_TX_MASK; /* the chip ignores the low 9 bits: the departure is this */
  uint8_t *buf = t->rx_buf; /* no frame is decoded while we build ours (same task) */
  sr->auth_tx = t->auth.tx;
  const int len = uwb_sr_build(sr, tx_ts, (uint32_t)(t->now_us / 1000u), &me, buf, sizeof t->rx_buf);
  t->auth.tx = sr->auth_tx;
  if (len < 0) { /* the counter reservation is used up (or a non-finite estimate): nothing sent */
    if (len == UWB_AUTH_ERR_COUNTER) t->cnt.ctr_exhausted++;
    else t->cnt.scheme_skips++;
    bc_schedule(t, uwb_dw_ticks_add(at, us_to_ticks((uint32_t)t->cfg.period_ms * 1000u)), now_ticks);
    return;
  }
  dwNewTransmit(t->dev);
  dwSetData(t->dev, buf, (unsigned int)len);
  const dwTime_t when = {.full = at};
  dwSetTxRxTime(t->dev, when);
  dwWaitForResponse(t->dev, true); /* receiver on as the frame leaves: no frame lost to the task's latency */
  const uint64_t next = uwb_sr_next_tx(sr, at, us_to_ticks(UWB_BCAST_GUARD_US), bc_rand(t));
  if (lead_ticks(t, at) < us_to_ticks(UWB_FINAL_MIN_LEAD_US)) {
    abandon_late_tx(t);
    bc_schedule(t, next, dw_now_ticks(t));
    return;
  }
  t->phase = UWB_TWR_BCAST_TX;
  t->deadline_us = t->now_us + UWB_BCAST_TX_LEAD_US + UWB_ANSWER_TIMEOUT_US;
  dwStartTransmit(t->dev);
  t->cnt.frames_sent++;
  if (dwSpiRead32(t->dev, SYS_STATUS, 0) & UWB_DW_SYS_STATUS_HPDWARN) {
    dwSpiWrite32(t->dev, SYS_STATUS, 0, UWB_DW_SYS_STATUS_HPDWARN);
    t->cnt.frames_sent--;
    abandon_late_tx(t);
  }
  now_ticks = dw_now_ticks(t);
  bc_schedule(t, next, now_ticks);
}

/* A neighbour's frame: its range (if any) through the scheme step, at most
 * rate_hz a second into the estimator, round the neighbours (uwb_sr_fuse). */
static void bcast_rx(uwb_peer_twr_t *t, const uint8_t *buf, size_t len, uint64_t t_rx) {
  uwb_sr_range_t r;
  const int rc = uwb_sr_receive(t->sr, buf, len, t_rx, (uint32_t)(t->now_us / 1000u), &r);
  switch (rc) {
    case UWB_SR_ERR_FORGED: t->cnt.forged++; return;
    case UWB_SR_ERR_REPLAYED: t->cnt.replayed++; return;
    case UWB_SR_ERR_TABLE_FULL: t->cnt.table_full++; return;
    case UWB_SR_ERR_LENGTH:
    case UWB_SR_ERR_TYPE: t->cnt.bad_frames++; return;
    default: break;
  }
  if (rc < 0) { /* authentic but refused: fields, estimate, our own id, a duplicate */
    t->cnt.implausible++;
    return;
  }
  if (rc == 0) return; /* taken, no range this time (reason in sr->counts) */
  if (r.peer_id < UWB_MAX_AGENTS) {
    note_alive(t, (uint8_t)r.peer_id);
    t->peers[r.peer_id].range_m = r.range_m;
    t->peers[r.peer_id].ranges++;
  }
  t->cnt.exchanges_ok++;
  /* rate_hz a second, a bucket of UWB_SR_FUSE_BURST, round the neighbours (the simulator's bcast_fuse_hz). */
  if (!uwb_sr_fuse(t->sr, r.peer_id, (uint32_t)(t->now_us / 1000u), t->cfg.rate_hz)) {
    t->cnt.unfused++;
    return;
  }
  uwb_peer_msg_t m;
  memset(&m, 0, sizeof m);
  m.sender_id = (uint8_t)(r.peer_id < 0xFFu ? r.peer_id : 0xFEu);
  m.dest_id = t->cfg.agent_id;
  m.x_m = r.peer.x_m;
  m.y_m = r.peer.y_m;
  m.pxx_m2 = r.peer.pxx_m2;
  m.pxy_m2 = r.peer.pxy_m2;
  m.pyy_m2 = r.peer.pyy_m2;
  m.flags = UWB_PEER_MSG_FLAG_POS_VALID | UWB_PEER_MSG_FLAG_COV_VALID; /* plausible: checked by uwb_sr_receive */
  uwb_pos_estimate_t self;
  float z_m;
  const bool have_self = read_estimate(t, &self, &z_m);
  if (have_self) uwb_sr_anchor_now(&r, self.x_m, self.y_m, &m.x_m, &m.y_m); /* the estimates of the range's instant */
  fuse_range(t, r.peer_id < UWB_MAX_AGENTS ? &t->peers[r.peer_id] : NULL, r.range_m, have_self ? &self : NULL, z_m,
             &m);
}

/* ---- libdw1000 callbacks: the instance is the device's userdata ---- */

static void handle_sent(dwDevice_t *dev) {
  uwb_peer_twr_t *t = (uwb_peer_twr_t *)dwGetUserdata(dev);
  if (t == NULL) return;
  if (t->phase == UWB_TWR_BCAST_TX) { /* our broadcast is out; the receiver came on with it */
    t->phase = UWB_TWR_LISTEN;
    return;
  }
  /* Poll, Answer and the pairwise Final leave the receiver on
   * (wait-for-response: restarting it here could cut off a Report already
   * arriving); after a plain Final or a Report we listen again. */
  if (t->phase == UWB_TWR_SEND_FINAL && t->pw != NULL && t->pw->pending == 1u) {
    t->pw->pending = 2; /* the Final is out: the peer may apply the range */
    t->phase = UWB_TWR_WAIT_REPORT;
    t->deadline_us = t->now_us + UWB_REPORT_TIMEOUT_US;
  } else if (t->phase == UWB_TWR_SEND_FINAL || t->phase == UWB_TWR_SEND_REPORT) {
    go_listen(t);
  }
}

/* The reply binding a frame of this type from sender must carry to be
 * checkable: 0 for a Poll (it answers nothing), the counter of our last
 * frame for the reply the exchange in progress awaits; false if no exchange
 * awaits it (it cannot be checked). */
static bool expected_reply_to(const uwb_peer_twr_t *t, uint8_t type, uint8_t sender, uint8_t dest,
                              uint32_t *reply_to) {
  if (type == UWB_FRAME_POLL || type == UWB_FRAME_POLL_PW) {
    *reply_to = 0u;
    return true;
  }
  if (dest != t->cfg.agent_id || sender != t->peer) return false;
  bool awaited = false;
  switch (type) {
    case UWB_FRAME_ANSWER:
    case UWB_FRAME_ANSWER_PW: awaited = t->phase == UWB_TWR_WAIT_ANSWER; break;
    case UWB_PEER_MSG_VERSION:
    case UWB_PW_TYPE_REQ_B: awaited = t->phase == UWB_TWR_WAIT_FINAL; break;
    case UWB_PW_TYPE_REPORT: awaited = t->phase == UWB_TWR_WAIT_REPORT; break;
    default: break;
  }
  *reply_to = t->auth.last_tx_ctr;
  return awaited;
}

static bool known_type(uint8_t type) {
  return type == UWB_FRAME_POLL || type == UWB_FRAME_POLL_PW || type == UWB_FRAME_ANSWER ||
         type == UWB_FRAME_ANSWER_PW || type == UWB_PEER_MSG_VERSION || type == UWB_PW_TYPE_REQ_B ||
         type == UWB_PW_TYPE_REPORT;
}

/* Decode an authentic body and hand it on; 0 or the codec's error (every
 * error here is an authentic frame refused: counted implausible). */
static int dispatch(uwb_peer_twr_t *t, const uint8_t *buf, size_t body, uint64_t t_rx) {
  int rc = UWB_PEER_MSG_ERR_VERSION;
  switch (buf[0]) {
    case UWB_FRAME_POLL: {
      uwb_poll_frame_t p;
      rc = uwb_poll_decode(buf, body, &p);
      if (rc == 0) on_poll(t, &p, NULL, t_rx);
      break;
    }
    case UWB_FRAME_POLL_PW: {
      /* Large locals (a REQ_A is 110 B) live in the pairwise link, not on the stack. */
      uwb_poll_frame_t p;
      uwb_pw_req_a_msg_t *a = t->pw != NULL ? &t->pw->scratch_req_a : NULL; /* no storage: a plain Poll */
      rc = uwb_poll_pw_decode(buf, body, &p, a);
      if (rc == 0 && a != NULL) rc = uwb_pw_req_a_plausible(&t->plaus, a);
      if (rc == 0) on_poll(t, &p, a, t_rx);
      break;
    }
    case UWB_FRAME_ANSWER: {
      uwb_answer_frame_t a;
      rc = uwb_answer_decode(buf, body, &a);
      if (rc == 0) on_answer(t, &a, NULL, t_rx);
      break;
    }
    case UWB_FRAME_ANSWER_PW: {
      uwb_answer_pw_frame_t ap;
      rc = uwb_answer_pw_decode(buf, body, &ap);
      if (rc == 0) {
        const uwb_answer_frame_t a = {.sender_id = ap.sender_id, .dest_id = ap.dest_id, .seq = ap.seq};
        on_answer(t, &a, &ap, t_rx);
      }
      break;
    }
    case UWB_PEER_MSG_VERSION: {
      uwb_peer_msg_t m;
      rc = uwb_peer_msg_decode(buf, body, &m);
      if (rc == 0) rc = uwb_peer_msg_plausible(&t->plaus, &m);
      if (rc == 0) on_final(t, &m, t_rx);
      break;
    }
    case UWB_PW_TYPE_REQ_B: {
      uwb_pw_req_b_msg_t b;
      rc = uwb_pw_req_b_decode(buf, body, &b);
      if (rc == 0) on_req_b(t, &b, t_rx);
      break;
    }
    case UWB_PW_TYPE_REPORT: {
      uwb_pw_report_msg_t m;
      rc = uwb_pw_report_decode(buf, body, &m);
      if (rc == 0) rc = uwb_pw_report_plausible(&t->plaus, &m);
      if (rc == 0) on_report(t, &m);
      break;
    }
    default: break;
  }
  return rc;
}

static void handle_received(dwDevice_t *dev) {
  uwb_peer_twr_t *t = (uwb_peer_twr_t *)dwGetUserdata(dev);
  if (t == NULL || t->phase == UWB_TWR_DISABLED) return;
  const unsigned int len = dwGetDataLength(dev);
  uint8_t *buf = t->rx_buf; /* the instance's, not the deck task's stack */
  if (len == 0u || len > sizeof t->rx_buf) {
    t->cnt.bad_frames++;
    start_listen(t);
    return;
  }
  dwGetData(dev, buf, len);
  dwTime_t rx;
  dwGetReceiveTimestamp(dev, &rx);
  const uint64_t t_rx = rx.full & UWB_DW_TICKS_MASK;
  const uint8_t type = buf[0];
  if (broadcast_on(t) || type == UWB_SR_FRAME_TYPE) {
    if (broadcast_on(t) && type == UWB_SR_FRAME_TYPE) {
      bcast_rx(t, buf, len, t_rx);
    } else if (uwb_frame_type_is_old(type)) {
      t->cnt.old_version++;
    } else { /* a TDMA frame heard in broadcast, or a broadcast frame in TDMA: a swarm on two protocols */
      t->cnt.other_protocol++;
    }
    /* While a delayed frame of ours is programmed the chip does not receive; it
     * listens again as the frame leaves (restarting it now would cancel it). */
    if (t->phase != UWB_TWR_BCAST_TX && t->phase != UWB_TWR_SEND_FINAL && t->phase != UWB_TWR_SEND_REPORT)
      start_listen(t);
    return;
  }
  if (uwb_frame_type_is_old(type)) { /* an unauthenticated frame of an older firmware */
    t->cnt.old_version++;
    start_listen(t);
    return;
  }
  if (!known_type(type) || len < UWB_FRAME_HDR_BYTES + UWB_AUTH_TRAILER_BYTES || buf[1] >= UWB_MAX_AGENTS) {
    t->cnt.bad_frames++;
    start_listen(t);
    return;
  }
  const uint8_t sender = buf[1], dest = buf[2];
  uint32_t reply_to = 0;
  if (!expected_reply_to(t, type, sender, dest, &reply_to)) {
    if (dest == t->cfg.agent_id) t->cnt.unexpected++; /* others' frames are none of our business */
    start_listen(t);
    return;
  }
  /* The tag first, then the window: a forged frame with an old counter is
   * counted as forged, a replay as replayed (one MAC per frame either way). */
  uint32_t ctr = 0;
  const int body = uwb_auth_open(&t->auth.key, buf, len, reply_to, &ctr);
  if (body < 0) {
    t->cnt.forged++;
    start_listen(t);
    return;
  }
  if (uwb_replay_check(&t->auth.rx[sender], ctr) != 0) {
    t->cnt.replayed++;
    start_listen(t);
    return;
  }
  uwb_replay_accept(&t->auth.rx[sender], ctr); /* authentic: this counter is used, whatever it says */
  t->auth.reply_ctr = ctr;
  if (dispatch(t, buf, (size_t)body, t_rx) != 0) {
    t->cnt.implausible++;
    start_listen(t);
  }
}

static bool transmitting(const uwb_peer_twr_t *t) {
  return t->phase == UWB_TWR_SEND_FINAL || t->phase == UWB_TWR_SEND_REPORT || t->phase == UWB_TWR_BCAST_TX;
}

static void handle_rx_timeout(dwDevice_t *dev) {
  uwb_peer_twr_t *t = (uwb_peer_twr_t *)dwGetUserdata(dev);
  /* Exchange deadlines are kept in software; just keep listening. */
  if (t != NULL && t->phase != UWB_TWR_DISABLED && !transmitting(t)) start_listen(t);
}

static void handle_rx_failed(dwDevice_t *dev) {
  uwb_peer_twr_t *t = (uwb_peer_twr_t *)dwGetUserdata(dev);
  if (t == NULL || t->phase == UWB_TWR_DISABLED) return;
  t->cnt.rx_failed++;
  if (!transmitting(t)) start_listen(t);
}

/* ---- public API ---- */

void uwb_peer_twr_init(uwb_peer_twr_t *t, dwDevice_t *dev, const uwb_peer_twr_ops_t *ops, void *ops_ctx,
                       const uwb_peer_twr_config_t *cfg, uint64_t now_us) {
  uwb_peer_twr_init_pw(t, dev, ops, ops_ctx, cfg, now_us, NULL);
}

void uwb_peer_twr_init_pw(uwb_peer_twr_t *t, dwDevice_t *dev, const uwb_peer_twr_ops_t *ops, void *ops_ctx,
                          const uwb_peer_twr_config_t *cfg, uint64_t now_us, uwb_pw_link_t *pw) {
  uwb_peer_twr_init_ex(t, dev, ops, ops_ctx, cfg, now_us, pw, NULL);
}

void uwb_peer_twr_init_ex(uwb_peer_twr_t *t, dwDevice_t *dev, const uwb_peer_twr_ops_t *ops, void *ops_ctx,
                          const uwb_peer_twr_config_t *cfg, uint64_t now_us, uwb_pw_link_t *pw, uwb_sr_t *sr) {
  memset(t, 0, sizeof *t);
  uwb_plausible_default(&t->plaus);
  t->pw = pw;
  t->sr = sr;
  if (pw != NULL) {
    memset(pw, 0, sizeof *pw);
    pw->self_id = pw->n_agents = 0xFFu; /* no factors yet: made at the first pairwise config */
  }
  t->dev = dev;
  t->ops = ops;
  t->ops_ctx = ops_ctx;
  t->now_us = now_us;
  dwSetUserdata(dev, t);
  dwAttachSentHandler(dev, handle_sent);
  dwAttachReceivedHandler(dev, handle_received);
  dwAttachReceiveTimeoutHandler(dev, handle_rx_timeout);
  dwAttachReceiveFailedHandler(dev, handle_rx_failed);
  t->phase = UWB_TWR_DISABLED;
  (void)uwb_peer_twr_set_config(t, cfg, now_us);
}

bool uwb_peer_twr_set_config(uwb_peer_twr_t *t, const uwb_peer_twr_config_t *cfg, uint64_t now_us) {
  t->now_us = now_us;
  const bool valid = cfg != NULL && config_valid(t, cfg);
  const uwb_peer_twr_config_t old = t->cfg;
  const bool was_valid = t->sched_valid;
  if (valid) {
    t->cfg = *cfg;
  } else if (cfg != NULL) {
    t->cfg.enabled = 0; /* refuse to range with a broken config */
  }
  const bool pw = valid && cfg->scheme == UWB_TWR_SCHEME_PAIRWISE;
  if (valid) {
    /* The pairwise exchange has a fourth frame and needs a longer slot. */
    t->sched_valid = uwb_schedule_init_ex(&t->sched, cfg->n_agents, cfg->rate_hz,
                                          pw ? UWB_PW_FRAMES_PER_EXCHANGE : UWB_FRAMES_PER_EXCHANGE,
                                          pw ? UWB_PW_SLOT_MIN_US : UWB_SLOT_MIN_US) == 0;
  } else {
    t->sched_valid = false;
  }
  const bool pw_switch = (old.scheme == UWB_TWR_SCHEME_PAIRWISE) != pw;
  const bool bc = valid && cfg->protocol == UWB_PROTOCOL_BROADCAST;
  /* Broadcast: the rate is only the fusion cap, applied at once; a new period restarts the table. */
  const bool rate_restarts = !bc && old.rate_hz != t->cfg.rate_hz;
  const bool restart_needed = !was_valid || !t->sched_valid || old.enabled != t->cfg.enabled ||
                              old.agent_id != t->cfg.agent_id || old.n_agents != t->cfg.n_agents || rate_restarts ||
                              old.protocol != t->cfg.protocol || (bc && old.period_ms != t->cfg.period_ms) ||
                              pw_switch || t->phase == UWB_TWR_DISABLED;
  if (restart_needed) restart(t, now_us);
  if (bc) t->sr->antenna_delay_ticks = (float)t->cfg.antenna_delay_ticks;
  /* New factors (all 0) when pairwise starts or the ids change. Ranges fused
   * by another scheme before were not tracked: switch on the ground. */
  if (pw && (pw_switch || t->pw->self_id != cfg->agent_id || t->pw->n_agents != cfg->n_agents)) {
    uwb_pw_link_init(t->pw, cfg->agent_id, cfg->n_agents);
    t->pw->clock_us = now_us;
  }
  return valid;
}

void uwb_peer_twr_set_auth(uwb_peer_twr_t *t, const uwb_auth_key_t *key, uint32_t ctr_next, uint32_t ctr_limit,
                           uint64_t now_us) {
  t->now_us = now_us;
  const bool had = t->auth.have_key != 0u;
  const bool same = key != NULL && had && key->k0 == t->auth.key.k0 && key->k1 == t->auth.key.k1;
  if (!same) {
    /* A new key is a new session: the windows of the old one mean nothing. */
    memset(t->auth.rx, 0, sizeof t->auth.rx);
    t->auth.last_tx_ctr = t->auth.reply_ctr = 0;
  }
  if (key != NULL) {
    t->auth.key = *key;
    t->auth.have_key = 1;
  } else {
    memset(&t->auth.key, 0, sizeof t->auth.key);
    t->auth.have_key = 0;
  }
  /* The counter never goes back, whatever the caller says. */
  if (ctr_next > t->auth.tx.next) t->auth.tx.next = ctr_next;
  if (t->auth.tx.next == 0u) t->auth.tx.next = 1u;
  if (ctr_limit > t->auth.tx.limit) t->auth.tx.limit = ctr_limit;
  if (!same) restart(t, now_us);
}

void uwb_peer_twr_extend_ctr(uwb_peer_twr_t *t, uint32_t ctr_limit) {
  if (ctr_limit > t->auth.tx.limit) t->auth.tx.limit = ctr_limit;
}

void uwb_peer_twr_set_plausible(uwb_peer_twr_t *t, const uwb_plausible_t *p) {
  if (p != NULL) t->plaus = *p;
  if (p != NULL && t->sr != NULL) t->sr->plausible = *p;
}

void uwb_peer_twr_restart(uwb_peer_twr_t *t, uint64_t now_us) {
  t->now_us = now_us;
  restart(t, now_us);
}

void uwb_peer_twr_handle_interrupt(uwb_peer_twr_t *t, uint64_t now_us) {
  t->now_us = now_us;
  dwHandleInterrupt(t->dev);
}

void uwb_peer_twr_on_timer(uwb_peer_twr_t *t, uint64_t now_us) {
  t->now_us = now_us;
  if (t->phase == UWB_TWR_DISABLED) return;

  const bool in_exchange = t->phase != UWB_TWR_LISTEN;
  if (broadcast_on(t)) {
    if (in_exchange && now_us >= t->deadline_us) { /* the sent interrupt never came */
      t->cnt.timeouts++;
      go_listen(t);
    }
    if (t->phase == UWB_TWR_LISTEN && now_us >= t->bc_wake_us) bcast_send(t);
    return;
  }
  if (in_exchange && now_us >= t->deadline_us) {
    if (t->phase == UWB_TWR_WAIT_ANSWER && t->peer < UWB_MAX_AGENTS && t->peers[t->peer].misses < 255u) {
      t->peers[t->peer].misses++;
    }
    t->cnt.timeouts++;
    /* A Final programmed but never confirmed sent may still have gone out. */
    if (t->phase == UWB_TWR_SEND_FINAL && t->pw != NULL && t->pw->pending == 1u) t->pw->pending = 2;
    pw_end_exchange(t);
    go_listen(t); /* dwNewReceive idles the chip first */
  }

  if (now_us >= t->next_slot_us) {
    /* Poll only early in our slot; if we woke late the exchange would spill over. */
    const bool early = now_us < t->next_slot_us + t->sched.slot_us / 2u;
    if (t->phase == UWB_TWR_LISTEN && early) {
      const uint8_t target = uwb_schedule_target(&t->sched, t->cfg.agent_id, t->round, uwb_peer_twr_lost_mask(t));
      if (target != UWB_NO_TARGET) send_poll(t, target);
    } else {
      t->cnt.slots_busy++;
    }
    do { /* next round whose own slot is still ahead */
      t->round++;
      t->round_start_us += t->sched.round_us;
      t->next_slot_us = own_slot_us(t);
    } while (t->next_slot_us + t->sched.slot_us / 2u <= now_us);
  }
}

uint64_t uwb_peer_twr_next_deadline_us(const uwb_peer_twr_t *t) {
  if (t->phase == UWB_TWR_DISABLED) return t->now_us + UWB_DISABLED_POLL_US;
  uint64_t next = broadcast_on(t) ? t->bc_wake_us : t->next_slot_us;
  if (t->phase != UWB_TWR_LISTEN && t->deadline_us < next) next = t->deadline_us;
  return next;
}
