#!/usr/bin/env python3
"""Configure deck B on a swarm: agent ids in list order, nAgents, rate and
scheme on every drone, read everything back, check the swarm is consistent
(ids 0..N-1 unique, the same nAgents, rateHz, scheme and sigmaTwr on all) and
store it in each drone's persistent parameters (firmware/README.md); give every
drone the swarm key (--key-file, or a fresh one with --new-key) over the app
channel, write-only: deck B never sends it back, only its id, which must match
(docs/security.md, "On the drone"). Deck B stays silent without a key and
forgets it at power-off: run this again after a reboot.

    swarm_config.py URI_OR_FILE... [--rate-hz 10] [--scheme cicu] [--sigma-twr 0.16]
                    [--ant-delay TICKS] [--key-file KEY | --new-key KEY]
                    [--no-persist] [--check-only]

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
    return a


def check(states):
    """Problems with a swarm's read-back configuration, as lines."""
    problems = []
    n = len(states)
    ids = [s['uwbB.agentId'] for s in states.values()]
    if sorted(ids) != list(range(n)):
        problems.append('agent ids %s are not 0..%d, each once' % (sorted(int(i) for i in ids), n - 1))
    for key in ('uwbB.nAgents', 'uwbB.rateHz', 'uwbB.scheme', 'uwbB.sigmaTwr', 'uwbB.enable'):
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
    if not 2 <= len(uris) <= cfswarm.MAX_AGENTS:
        raise ToolError('%d URIs: a swarm has 2 .. %d drones' % (len(uris), cfswarm.MAX_AGENTS))
    if a.scheme == 'pairwise' and len(uris) > cfswarm.PAIRWISE_MAX_AGENTS:
        raise ToolError('%d URIs: --scheme pairwise takes at most %d drones (the firmware\'s UWB_PW_MAX_AGENTS; '
                        'rebuild with EXTRA_CFLAGS=-DUWB_PW_MAX_AGENTS=k and raise PAIRWISE_MAX_AGENTS)'
                        % (len(uris), cfswarm.PAIRWISE_MAX_AGENTS))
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
                values = {'uwbB.agentId': k, 'uwbB.nAgents': len(uris), 'uwbB.rateHz': a.rate_hz,
                          'uwbB.scheme': cfswarm.SCHEMES[a.scheme], 'uwbB.sigmaTwr': a.sigma_twr, 'uwbB.enable': 1}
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
        print('%s: agent %d of %d, rate %g Hz, scheme %g%s%s' % (
            uri, states[uri]['uwbB.agentId'], states[uri]['uwbB.nAgents'], states[uri]['uwbB.rateHz'],
            states[uri]['uwbB.scheme'], '' if a.no_persist or a.check_only else ', stored',
            ', key id %08x' % key_ids[uri] if uri in key_ids else ''))
    problems = check(states)
    if problems:
        raise ToolError('swarm inconsistent: ' + '; '.join(problems), status=1)
    print('swarm consistent: %d drones' % len(uris))
    return 0


if __name__ == '__main__':
    sys.exit(cfswarm.run(main))
