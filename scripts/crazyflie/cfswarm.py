"""Shared pieces of the deck-B ground tools (cflib from PyPI, project venv
.venv-crazyflie/, made by scripts/crazyflie/setup_venv.sh).

Errors a user can fix (bad file, bad option, unreachable drone, inconsistent
swarm) raise ToolError: one line on stderr, exit status 2 (bad input) or 1
(the swarm or a drone is not as it should be)."""
import os
import sys
import threading
import time

import cflib.crtp
from cflib.crazyflie import Crazyflie
from cflib.crazyflie.syncCrazyflie import SyncCrazyflie

SCHEMES = {'off': 0, 'simple': 1, 'cu': 2, 'cicu': 3, 'pairwise': 4, 'ci': 5}
# Deck B keeps the pairwise factors in static RAM for UWB_PW_MAX_AGENTS (default 8) agents.
PAIRWISE_MAX_AGENTS = 8
# uwbB.protocol (firmware/include/uwb_peer_twr.h, UWB_PROTOCOL_*).
PROTOCOLS = {'tdma': 0, 'broadcast': 1}
# uwbB.periodMs: UWB_SR_MIN_PERIOD_MS .. UWB_SR_MAX_PERIOD_MS (uwb_swarm_ranging.h), default 50.
PERIOD_MS_MIN, PERIOD_MS_MAX, PERIOD_MS_DEFAULT = 5, 1000, 50
# Each broadcasting drone needs this much of a period clear of the others (uwb_peer_twr.h,
# UWB_BCAST_GUARD_US: the 1.3 ms lead of its delayed frame + two 314 us air times).
BCAST_GUARD_MS = 1.928
BCAST_GUARD_US, BCAST_AIRTIME_US, AUTO_PERIOD_MS_MIN = 1928, 314, 20


def derived_period_ms(n):
    """uwb_sr_period_ms (uwb_swarm_ranging.h), the simulator's bcast_period_ms = 0: N x max(6 air times, the
    guard), rounded up to a millisecond, within [20, 1000] (docs/ranging.md, the channel-load rule)."""
    per_us = max(6 * BCAST_AIRTIME_US, BCAST_GUARD_US)
    ms = (n * per_us + 999) // 1000
    return min(PERIOD_MS_MAX, max(AUTO_PERIOD_MS_MIN, ms))
# The persistent configuration of deck B (firmware/README.md, "Parameters").
PERSISTENT = ('uwbB.enable', 'uwbB.scheme', 'uwbB.agentId', 'uwbB.nAgents', 'uwbB.rateHz', 'uwbB.sigmaTwr',
              'uwbB.antDelay', 'uwbB.protocol', 'uwbB.periodMs')
# UWB_MAX_AGENTS (firmware/include/uwb_schedule.h).
MAX_AGENTS = 32
LOGGED_PEERS = 8


class ToolError(Exception):
    def __init__(self, message, status=2):
        super().__init__(message)
        self.status = status


def run(main):
    """Call main(), turning ToolError into one line and its exit status."""
    try:
        return main() or 0
    except ToolError as e:
        print('error: %s' % e, file=sys.stderr)
        return e.status


def init_drivers():
    if not cflib.crtp.CLASSES:
        cflib.crtp.init_drivers()


def read_uris(args):
    """URIs from the command line; an argument that is a file gives one URI a line ('#' comments)."""
    uris = []
    for a in args:
        if '://' in a:
            uris.append(a)
            continue
        try:
            with open(a, encoding='utf-8') as f:
                for lineno, line in enumerate(f, 1):
                    line = line.split('#', 1)[0].strip()
                    if not line:
                        continue
                    if '://' not in line:
                        raise ToolError('%s:%d: expected a radio URI such as radio://0/80/2M/E7E7E7E701, got %r'
                                        % (a, lineno, line))
                    uris.append(line)
        except OSError as e:
            raise ToolError('%s: cannot read the URI list (%s)' % (a, e.strerror)) from None
    if not uris:
        raise ToolError('no radio URI given')
    if len(set(uris)) != len(uris):
        raise ToolError('a URI is listed twice')
    return uris


def toc_cache_dir():
    """Where cflib caches log/param TOCs by CRC (faster reconnects)."""
    d = os.environ.get('UWB_CF_TOC_CACHE') or os.path.join(os.path.expanduser('~'), '.cache', 'uwb-crazyflie-toc')
    os.makedirs(d, exist_ok=True)
    return d


def connect(uri):
    """An open SyncCrazyflie with its parameters fetched (use as a context manager)."""
    init_drivers()
    scf = SyncCrazyflie(uri, cf=Crazyflie(rw_cache=toc_cache_dir()))
    try:
        scf.open_link()
    except Exception as e:  # cflib raises plain Exception on a failed link
        raise ToolError('%s: cannot connect (%s)' % (uri, e), status=1) from None
    scf.wait_for_params()
    return scf


def get(scf, name):
    return float(scf.cf.param.get_value(name))


def set_and_check(scf, name, value, timeout_s=3.0):
    """Write a parameter and wait until the drone's acknowledged value equals it."""
    scf.cf.param.set_value(name, value)
    deadline = time.monotonic() + timeout_s
    close = lambda g: abs(g - float(value)) <= 1e-6 * max(1.0, abs(float(value)))
    got = get(scf, name)
    while not close(got) and time.monotonic() < deadline:
        time.sleep(0.01)
        got = get(scf, name)
    if not close(got):
        raise ToolError('%s: %s reads %g after writing %g' % (scf.cf.link_uri, name, got, float(value)), status=1)


def persist(scf, names, timeout_s=5.0):
    """cflib's persistent_store for each name; a failure is an error."""
    for name in names:
        done = threading.Event()
        result = {}

        def cb(complete_name, ok):
            result['ok'] = ok
            done.set()

        scf.cf.param.persistent_store(name, cb)
        if not done.wait(timeout_s) or not result.get('ok'):
            raise ToolError('%s: could not store %s' % (scf.cf.link_uri, name), status=1)


# ---- the swarm key (issue 24; firmware/include/uwb_auth.h, uwb_deck_b.h) ----
KEY_BYTES = 16
KEY_PACKET_SET = b'UK\x01'
KEY_REPLY_OK = 0
_MASK64 = (1 << 64) - 1


def _rotl(x, b):
    return ((x << b) | (x >> (64 - b))) & _MASK64


def siphash24(key, data):
    """SipHash-2-4 (Aumasson, Bernstein 2012) of bytes under a 16-byte key: the 64-bit output."""
    k0 = int.from_bytes(key[:8], 'little')
    k1 = int.from_bytes(key[8:16], 'little')
    v = [k0 ^ 0x736f6d6570736575, k1 ^ 0x646f72616e646f6d, k0 ^ 0x6c7967656e657261, k1 ^ 0x7465646279746573]

    def rnd():
        v[0] = (v[0] + v[1]) & _MASK64
        v[1] = _rotl(v[1], 13) ^ v[0]
        v[0] = _rotl(v[0], 32)
        v[2] = (v[2] + v[3]) & _MASK64
        v[3] = _rotl(v[3], 16) ^ v[2]
        v[0] = (v[0] + v[3]) & _MASK64
        v[3] = _rotl(v[3], 21) ^ v[0]
        v[2] = (v[2] + v[1]) & _MASK64
        v[1] = _rotl(v[1], 17) ^ v[2]
        v[2] = _rotl(v[2], 32)

    n = len(data) - len(data) % 8
    words = [int.from_bytes(data[i:i + 8], 'little') for i in range(0, n, 8)]
    words.append(int.from_bytes(data[n:], 'little') | ((len(data) & 0xFF) << 56))
    for m in words:
        v[3] ^= m
        rnd()
        rnd()
        v[0] ^= m
    v[2] ^= 0xFF
    for _ in range(4):
        rnd()
    return v[0] ^ v[1] ^ v[2] ^ v[3]


def key_id(key):
    """The drone's uwbB.keyId of a key (uwb_auth_key_id): says nothing about the key."""
    if key == bytes(KEY_BYTES):
        return 0
    i = siphash24(key, b'uwbB key id') & 0xFFFFFFFF
    return i if i else 1


def read_key_file(path):
    """The 16-byte swarm key from a file of 32 hex digits (whitespace ignored)."""
    try:
        with open(path, encoding='ascii') as f:
            text = ''.join(f.read().split())
    except (OSError, UnicodeDecodeError) as e:
        raise ToolError('%s: cannot read the key file (%s)' % (path, e)) from None
    try:
        key = bytes.fromhex(text)
    except ValueError:
        key = b''
    if len(key) != KEY_BYTES or key == bytes(KEY_BYTES):
        raise ToolError('%s: expected 32 hex digits (a 128-bit key, not all zero)' % path)
    return key


def write_new_key(path):
    """A fresh random key in a new file readable by its owner only; refuses an existing file."""
    import secrets
    key = secrets.token_bytes(KEY_BYTES)
    try:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except OSError as e:
        raise ToolError('%s: cannot create the key file (%s; an existing key is never overwritten)' % (path, e)) from None
    with os.fdopen(fd, 'w', encoding='ascii') as f:
        f.write(key.hex() + '\n')
    return key


def provision_key(scf, key, timeout_s=3.0):
    """Send the key to deck B over the app channel (write-only: it is never read back) and
    check the drone's reply names the same key id. Returns the id."""
    got = {}
    done = threading.Event()

    def cb(data):
        data = bytes(data)
        if data[:2] == b'UK' and len(data) >= 7:
            got['status'] = data[2]
            got['id'] = int.from_bytes(data[3:7], 'little')
            done.set()

    scf.cf.appchannel.packet_received.add_callback(cb)
    try:
        scf.cf.appchannel.send_packet(KEY_PACKET_SET + bytes(key))
        ok = done.wait(timeout_s)
    finally:
        scf.cf.appchannel.packet_received.remove_callback(cb)
    if not ok:
        raise ToolError('%s: no reply to the swarm key (deck B firmware without authentication?)'
                        % scf.cf.link_uri, status=1)
    want = key_id(key)
    if got['status'] != KEY_REPLY_OK or got['id'] != want:
        raise ToolError('%s: the swarm key was refused (status %d, key id %08x, expected %08x)'
                        % (scf.cf.link_uri, got['status'], got['id'], want), status=1)
    return want
