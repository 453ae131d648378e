#!/usr/bin/env python3
"""Configure deck B on a swarm: agent ids (list order, or --ids), nAgents
(the URIs given, or --n-agents for a swarm configured in parts), the ranging
protocol (TDMA, or broadcast with its period), rate and scheme on every drone,
read everything back, check the swarm is consistent (the ids given, unique;
the same nAgents, protocol, period, rateHz, scheme and sigmaTwr on all) and
store it in each drone's persistent parameters (firmware/README.md); give every
drone the swarm key (--key-file, or a fresh one with --new-key) over the app
channel, write-only: deck B never sends it back, only its id, which must match
(docs/security.md, "On the drone"). Deck B stays silent without a key and
forgets it at power-off: run this again after a reboot.

    swarm_config.py URI_OR_FILE... [--rate-hz 10] [--scheme cicu] [--sigma-twr 0.16]
                    [--protocol tdma|broadcast] [--period-ms MS] [--n-agents N] [--ids 0,1,...]
                    [--ant-delay TICKS] [--key-file KEY | --new-key KEY]
                    [--no-persist] [--check-only]

--rate-hz is TDMA's ranging rate, and with --protocol broadcast the most ranges
each drone fuses a second (its ranges come at the period's rate). --scheme ci
(uwbB.scheme 5, split covariance intersection) runs on both protocols and needs
the patched image (firmware/patches); pairwise is TDMA only.

Exit 0 configured and consistent, 1 a drone or the swarm is not, 2 bad input."""
import argparse
import sys

import cfswarm
from cfswarm import ToolError


def parse(argv):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('uris', nargs='+', help='radio URIs, or files listing one per line (agent k = k-th URI)')
    p.add_argument('--rate-hz', type=float, default=10.0)
    p.add_argument('--scheme', choices=sorted(cfswarm.SCHEMES), default='cicu')
    p.add_argument('--sigma-twr', type=float, default=0.16)
    p.add_argument('--protocol', choices=sorted(cfswarm.PROTOCOLS), default='tdma',
                   help='uwbB.protocol: tdma (default) or broadcast swarm ranging')
    p.add_argument('--period-ms', default=None,
                   help='broadcast: period of every drone\'s frame (uwbB.periodMs, %d .. %d; default: the channel-load '
                   'rule of N, as the simulator\'s bcast_period_ms = 0: N x 1.93 ms, 20 ms at least, docs/ranging.md)'
                   % (cfswarm.PERIOD_MS_MIN, cfswarm.PERIOD_MS_MAX))
    p.add_argument('--n-agents', default=None,
                   help='swarm size N (uwbB.nAgents, 2 .. %d); default: the number of URIs' % cfswarm.MAX_AGENTS)
    p.add_argument('--ids', default=None,
                   help='agent ids of the URIs in order, comma-separated, each 0 .. N-1 once; default 0, 1, ...')
    p.add_argument('--ant-delay', type=int, default=None, help='also set uwbB.antDelay (ticks) on every drone')
    p.add_argument('--no-persist', action='store_true', help='set but do not store')
    p.add_argument('--check-only', action='store_true', help='read and check, change nothing')
    k = p.add_mutually_exclusive_group()
    k.add_argument('--key-file', help='the swarm key: a file of 32 hex digits, given to every drone')
    k.add_argument('--new-key', help='make a fresh random swarm key in this new file (mode 0600) and give it')
    a = p.parse_args(argv)
    if not 0.5 <= a.rate_hz <= 200:
        raise ToolError('--rate-hz %g: expected 0.5 .. 200 (the firmware clamps to 400/(3N))' % a.rate_hz)
    if not 0 < a.sigma_twr < 10:
        raise ToolError('--sigma-twr %g: expected 0 < sigma < 10 m' % a.sigma_twr)
    if a.period_ms is not None and a.protocol != 'broadcast':
        raise ToolError('--period-ms %s: only with --protocol broadcast (TDMA has slots, set by --rate-hz)'
                        % a.period_ms)
    if a.protocol == 'broadcast':
        if a.period_ms is not None:  # else derived from N in plan()
            a.period_ms = integer('--period-ms', a.period_ms, cfswarm.PERIOD_MS_MIN, cfswarm.PERIOD_MS_MAX, 'ms')
        if a.scheme == 'pairwise':
            raise ToolError('--scheme pairwise with --protocol broadcast: pairwise is a joint update bound to one '
                            'unicast exchange, TDMA only (docs/ranging.md); on broadcast use ci (consistent) or cicu')
    if a.n_agents is not None:
        a.n_agents = integer('--n-agents', a.n_agents, 2, cfswarm.MAX_AGENTS, 'drones')
    if a.ids is not None:
        try:
            a.ids = [int(x) for x in a.ids.split(',')]
        except ValueError:
            raise ToolError('--ids %r: expected comma-separated integers such as 0,1,2' % a.ids) from None
    return a


def integer(option, text, lo, hi, unit):
    """An integer option within [lo, hi] (ToolError naming the option otherwise)."""
    try:
        v = int(str(text), 10)
    except ValueError:
        raise ToolError('%s %r: expected an integer, %d .. %d %s' % (option, text, lo, hi, unit)) from None
    if not lo <= v <= hi:
        raise ToolError('%s %d: expected %d .. %d %s' % (option, v, lo, hi, unit))
    return v


def plan(a, uris):
    """(ids, N) for the URIs, checked before any drone is touched (ToolError, exit 2)."""
    n = len(uris) if a.n_agents is None else a.n_agents
    if not 2 <= n <= cfswarm.MAX_AGENTS:
        raise ToolError('%d URIs: a swarm has 2 .. %d drones' % (n, cfswarm.MAX_AGENTS))
    if len(uris) > n:
        raise ToolError('%d URIs but --n-agents %d: every drone needs its own id below N' % (len(uris), n))
    ids = list(range(len(uris))) if a.ids is None else a.ids
    if len(ids) != len(uris):
        raise ToolError('--ids gives %d ids for %d URIs' % (len(ids), len(uris)))
    bad = [i for i in ids if not 0 <= i < n]
    if bad:
        raise ToolError('--ids %s: expected ids 0 .. %d (N = %d)' % (','.join(map(str, bad)), n - 1, n))
    if len(set(ids)) != len(ids):
        raise ToolError('--ids %s: an id given twice' % ','.join(map(str, ids)))
    if a.scheme == 'pairwise' and n > cfswarm.PAIRWISE_MAX_AGENTS:
        raise ToolError('%d drones: --scheme pairwise takes at most %d drones (the firmware\'s UWB_PW_MAX_AGENTS; '
                        'rebuild with EXTRA_CFLAGS=-DUWB_PW_MAX_AGENTS=k and raise PAIRWISE_MAX_AGENTS)'
                        % (n, cfswarm.PAIRWISE_MAX_AGENTS))
    if a.protocol == 'broadcast' and a.period_ms is None:
        a.period_ms = cfswarm.derived_period_ms(n)
    if a.protocol == 'broadcast' and n * cfswarm.BCAST_GUARD_MS > a.period_ms:
        print('warning: %d drones x %.2f ms exceed --period-ms %d: the back-off cannot keep every frame clear of '
              'the others (use --period-ms %d or more)' % (n, cfswarm.BCAST_GUARD_MS, a.period_ms,
                                                            int(n * cfswarm.BCAST_GUARD_MS) + 1), file=sys.stderr)
    return ids, n


def check(states, want_ids=None, n=None):
    """Problems with a swarm's read-back configuration, as lines (want_ids: the ids of the drones
    in order, default 0..len-1; n: nAgents, default the number of drones)."""
    problems = []
    n = len(states) if n is None else n
    want_ids = list(range(len(states))) if want_ids is None else want_ids
    ids = [s['uwbB.agentId'] for s in states.values()]
    if [int(i) for i in ids] != list(want_ids) or len(set(ids)) != len(ids):
        problems.append('agent ids %s are not %s, each once' % ([int(i) for i in ids], list(want_ids)))
    keys = ['uwbB.nAgents', 'uwbB.protocol', 'uwbB.rateHz', 'uwbB.scheme', 'uwbB.sigmaTwr', 'uwbB.enable']
    if any(s.get('uwbB.protocol') == cfswarm.PROTOCOLS['broadcast'] for s in states.values()):
        keys.append('uwbB.periodMs')  # TDMA ignores it
    for key in keys:
        values = {uri: s[key] for uri, s in states.items()}
        if len(set(values.values())) > 1:
            problems.append('%s differs: %s' % (key, ', '.join('%s=%g' % kv for kv in values.items())))
    for uri, s in states.items():
        if s['uwbB.nAgents'] != n:
            problems.append('%s: uwbB.nAgents = %g, the swarm has %d' % (uri, s['uwbB.nAgents'], n))
        if s.get('deck.uwbPeerB', 1) != 1:
            problems.append('%s: deck.uwbPeerB = 0 (deck B not detected)' % uri)
    return problems


def main(argv=None):
    a = parse(sys.argv[1:] if argv is None else argv)
    uris = cfswarm.read_uris(a.uris)
    ids, n = plan(a, uris)
    key = None
    if a.key_file and not a.check_only:
        key = cfswarm.read_key_file(a.key_file)
    elif a.new_key and not a.check_only:
        key = cfswarm.write_new_key(a.new_key)
    elif not a.check_only:
        print('no --key-file: deck B stays silent until a swarm key is given', file=sys.stderr)
    states = {}
    key_ids = {}
    for k, uri in enumerate(uris):
        scf = cfswarm.connect(uri)
        try:
            if not a.check_only:
                values = {'uwbB.agentId': ids[k], 'uwbB.nAgents': n, 'uwbB.protocol': cfswarm.PROTOCOLS[a.protocol],
                          'uwbB.rateHz': a.rate_hz, 'uwbB.scheme': cfswarm.SCHEMES[a.scheme],
                          'uwbB.sigmaTwr': a.sigma_twr, 'uwbB.enable': 1}
                if a.protocol == 'broadcast':
                    values['uwbB.periodMs'] = a.period_ms
                if a.ant_delay is not None:
                    values['uwbB.antDelay'] = a.ant_delay
                for name, v in values.items():
                    cfswarm.set_and_check(scf, name, v)
                if not a.no_persist:
                    cfswarm.persist(scf, list(values))
                if key is not None:
                    key_ids[uri] = cfswarm.provision_key(scf, key)
            states[uri] = {name: cfswarm.get(scf, name) for name in cfswarm.PERSISTENT + ('deck.uwbPeerB',)}
        finally:
            scf.close_link()
        st = states[uri]
        proto = 'broadcast every %g ms' % st['uwbB.periodMs'] if st['uwbB.protocol'] == 1 else 'tdma'
        print('%s: agent %d of %d, %s, rate %g Hz, scheme %g%s%s' % (
            uri, st['uwbB.agentId'], st['uwbB.nAgents'], proto, st['uwbB.rateHz'],
            st['uwbB.scheme'], '' if a.no_persist or a.check_only else ', stored',
            ', key id %08x' % key_ids[uri] if uri in key_ids else ''))
    problems = check(states, ids, n)
    if problems:
        raise ToolError('swarm inconsistent: ' + '; '.join(problems), status=1)
    print('swarm consistent: %d drones%s' % (len(uris), '' if n == len(uris) else ' of %d' % n))
    return 0


if __name__ == '__main__':
    sys.exit(cfswarm.run(main))
