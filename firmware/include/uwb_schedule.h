/* TDMA schedule of the peer DS-TWR network on deck B's channel.
 *
 * A round has n_agents slots; slot k belongs to agent k, which initiates one
 * exchange (Poll, Answer, Final: 3 frames) with one peer. The responder gets
 * the range, so each agent receives about one range per round:
 *   rate_hz = rounds per second = ranges per second per agent.
 * Budget: 3 frames x n_agents x rate_hz <= 400 frames/s on the channel, which
 * is the same as each agent sending at most 400/n frames/s (2 as initiator +
 * 1 as responder per round). A larger requested rate is clamped.
 * Targets: in round r agent `me` polls the ((r mod (n-1)) + 1)-th agent after
 * it in ring order, so over n-1 rounds it polls every peer once and every
 * ordered pair is ranged. Peers marked lost are skipped (the next live peer
 * is polled instead) except on probe cycles, so a silent agent costs an empty
 * slot, never a stall. Plain C11, no hardware includes. */
#ifndef UWB_SCHEDULE_H
#define UWB_SCHEDULE_H

#include <stdbool.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Largest swarm deck B takes (either protocol): 32, the broadcast protocol's
 * neighbour table (UWB_SR_MAX_NEIGHBOURS, uwb_swarm_ranging.h). TDMA's
 * per-peer state (uwb_peer_twr_t.peers, auth.rx, 32 B a peer) and the lost
 * mask (32 bits) are sized by it; the Poll carries n_agents in 6 bits. */
#define UWB_MAX_AGENTS 32u
#define UWB_NO_TARGET 0xFFu
#define UWB_BUDGET_FRAMES_PER_S 400.0f
#define UWB_FRAMES_PER_EXCHANGE 3u
/* An exchange takes about 3 ms (Poll, Answer, Final 1.5 ms later); slots
 * shorter than this cannot hold one with guard time. */
#define UWB_SLOT_MIN_US 4000u
/* The pairwise scheme's exchange (uwb_peer_twr.h) adds a fourth frame, the
 * responder's Report, after the responder's joint update: Poll+REQ_A (124 B),
 * Answer, Final (120 B) 1.5 ms later, Report (81 B) about 0.5 ms after that
 * (IRQ latency, SPI, the update), about 3.2 ms with the airtimes. */
#define UWB_PW_FRAMES_PER_EXCHANGE 4u
#define UWB_PW_SLOT_MIN_US 6000u
/* Lowest accepted rate: slot and round lengths stay far inside uint32 us
 * (n = 32 at 0.5 Hz: a 62.5 ms slot, a 2 s round). */
#define UWB_SCHEDULE_MIN_RATE_HZ 0.5f
/* A lost peer is polled again on every UWB_PROBE_EVERY_CYCLES-th target cycle. */
#define UWB_PROBE_EVERY_CYCLES 4u

typedef struct {
  uint8_t n_agents;
  float rate_requested_hz;
  float rate_hz;    /* effective, after the budget clamp */
  uint32_t slot_us;
  uint32_t round_us; /* n_agents * slot_us */
  uint8_t frames_per_exchange; /* 3, or 4 with the pairwise Report */
} uwb_schedule_t;

/* Highest rate the budget and the minimum slot allow for n agents (0 if n < 2). */
float uwb_schedule_max_rate_hz(uint8_t n_agents);

/* Configure for n agents (2..UWB_MAX_AGENTS) at rate_hz (>= UWB_SCHEDULE_MIN_RATE_HZ,
 * clamped to the maximum). 0 ok; -1 on bad arguments (s left unchanged). */
int uwb_schedule_init(uwb_schedule_t *s, uint8_t n_agents, float rate_hz);

/* The same for an exchange of `frames` frames (3 or UWB_PW_FRAMES_PER_EXCHANGE)
 * and a minimum slot of slot_min_us: the budget becomes frames x n x rate <= 400. */
float uwb_schedule_max_rate_ex_hz(uint8_t n_agents, uint8_t frames, uint32_t slot_min_us);
int uwb_schedule_init_ex(uwb_schedule_t *s, uint8_t n_agents, float rate_hz, uint8_t frames, uint32_t slot_min_us);

/* Peer that agent `me` polls in `round`, or UWB_NO_TARGET. lost_mask bit k
 * set = peer k is believed lost. */
uint8_t uwb_schedule_target(const uwb_schedule_t *s, uint8_t me, uint32_t round, uint32_t lost_mask);

/* Frames per second the whole network sends with this schedule. */
float uwb_schedule_frames_per_s(const uwb_schedule_t *s);

#ifdef __cplusplus
}
#endif

#endif /* UWB_SCHEDULE_H */
