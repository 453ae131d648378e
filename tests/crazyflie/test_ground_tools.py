"""The deck-B ground tools (scripts/crazyflie) on the real cflib against a
fake link at the CRTP level (scripts/crazyflie/fake_link.py): cflib's own
param, log, memory and high-level-commander code runs; the fake drone sees
the writes, stores, log blocks and uploads."""
import csv
import io
import os
import struct
import sys
import tempfile
import unittest
from contextlib import redirect_stderr, redirect_stdout

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), '..', '..'))
os.environ.setdefault('UWB_CF_TOC_CACHE', tempfile.mkdtemp(prefix='uwb-cf-toc-'))
sys.path.insert(0, os.path.join(REPO, 'scripts', 'crazyflie'))

import calibrate_antenna_delay  # noqa: E402
import cfswarm  # noqa: E402
import fake_link  # noqa: E402
import fly_trajectories  # noqa: E402
import log_flight  # noqa: E402
import swarm_config  # noqa: E402
import write_deck_identity  # noqa: E402


def run(main, argv):
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        rc = cfswarm.run(lambda: main(argv))
    return rc, out.getvalue(), err.getvalue()


def drones(*names, **kw):
    ds = [fake_link.FakeDrone(n, **kw) for n in names]
    fake_link.register(*ds)
    return ds


# The reference's 64 SipHash-2-4 vectors (key 00..0f, message 00..len-1), as in
# tests/firmware/test_uwb_auth.cpp: the ground tool's key id must be the firmware's.
SIPHASH_VECTORS = [
    0x726fdb47dd0e0e31, 0x74f839c593dc67fd, 0x0d6c8009d9a94f5a, 0x85676696d7fb7e2d,
    0xcf2794e0277187b7, 0x18765564cd99a68d, 0xcbc9466e58fee3ce, 0xab0200f58b01d137,
    0x93f5f5799a932462, 0x9e0082df0ba9e4b0, 0x7a5dbbc594ddb9f3, 0xf4b32f46226bada7,
    0x751e8fbc860ee5fb, 0x14ea5627c0843d90, 0xf723ca908e7af2ee, 0xa129ca6149be45e5,
    0x3f2acc7f57c29bdb, 0x699ae9f52cbe4794, 0x4bc1b3f0968dd39c, 0xbb6dc91da77961bd,
    0xbed65cf21aa2ee98, 0xd0f2cbb02e3b67c7, 0x93536795e3a33e88, 0xa80c038ccd5ccec8,
    0xb8ad50c6f649af94, 0xbce192de8a85b8ea, 0x17d835b85bbb15f3, 0x2f2e6163076bcfad,
    0xde4daaaca71dc9a5, 0xa6a2506687956571, 0xad87a3535c49ef28, 0x32d892fad841c342,
    0x7127512f72f27cce, 0xa7f32346f95978e3, 0x12e0b01abb051238, 0x15e034d40fa197ae,
    0x314dffbe0815a3b4, 0x027990f029623981, 0xcadcd4e59ef40c4d, 0x9abfd8766a33735c,
    0x0e3ea96b5304a7d0, 0xad0c42d6fc585992, 0x187306c89bc215a9, 0xd4a60abcf3792b95,
    0xf935451de4f21df2, 0xa9538f0419755787, 0xdb9acddff56ca510, 0xd06c98cd5c0975eb,
    0xe612a3cb9ecba951, 0xc766e62cfcadaf96, 0xee64435a9752fe72, 0xa192d576b245165a,
    0x0a8787bf8ecb74b2, 0x81b3e73d20b49b6f, 0x7fa8220ba3b2ecea, 0x245731c13ca42499,
    0xb78dbfaf3a8d83bd, 0xea1ad565322a1a0b, 0x60e61c23a3795013, 0x6606d7e446282b93,
    0x6ca4ecb15c5f91e1, 0x9f626da15c9625f3, 0xe51b38608ef25f57, 0x958a324ceb064572,
]


class SwarmKey(unittest.TestCase):
    def test_siphash_matches_the_reference_vectors_and_the_firmware_key_id(self):
        key = bytes(range(16))
        for n, want in enumerate(SIPHASH_VECTORS):
            self.assertEqual(cfswarm.siphash24(key, bytes(range(n))), want, n)
        # uwb_auth_key_id of the fake swarms' key (bytes 0x10..0x1f), printed by the C code
        self.assertEqual(cfswarm.key_id(bytes(range(16, 32))), 0x53b8067b)
        self.assertEqual(cfswarm.key_id(bytes(16)), 0)

    def test_key_given_write_only_to_every_drone_and_never_stored_as_a_param(self):
        a, b = drones('key_a', 'key_b', swarm_key=None)  # freshly booted: no key yet
        self.assertEqual(a.log_value('uwbB.health', 0), 4)
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, 'swarm.key')
            rc, out, err = run(swarm_config.main, ['fake://key_a', 'fake://key_b', '--new-key', path])
            self.assertEqual(rc, 0, err)
            self.assertEqual(os.stat(path).st_mode & 0o777, 0o600)
            key = cfswarm.read_key_file(path)
            kid = '%08x' % cfswarm.key_id(key)
            self.assertEqual(out.count('key id ' + kid), 2, out)
            self.assertNotIn(key.hex(), out + err)
            for drone in (a, b):
                self.assertEqual(drone.log_value('uwbB.keyId', 0), cfswarm.key_id(key))
                self.assertEqual(drone.log_value('uwbB.health', 0), 0)
                self.assertNotIn(key, b''.join(struct.pack('<d', float(v)) for _, v in drone.param_writes))
                self.assertFalse(any('key' in n.lower() for n in drone.params), 'no parameter holds the key')
                drone.reboot()
                self.assertEqual(drone.log_value('uwbB.keyId', 0), 0, 'the key is gone at power-off')
            # an existing key file is never overwritten; the same key given again from it
            rc, out, err = run(swarm_config.main, ['fake://key_a', 'fake://key_b', '--new-key', path])
            self.assertEqual(rc, 2)
            self.assertIn('never overwritten', err)
            rc, out, err = run(swarm_config.main, ['fake://key_a', 'fake://key_b', '--key-file', path])
            self.assertEqual(rc, 0, err)
            self.assertEqual(a.log_value('uwbB.keyId', 0), cfswarm.key_id(key))

    def test_bad_key_files_are_refused_with_exit_2(self):
        drones('kb_a', 'kb_b')
        with tempfile.TemporaryDirectory() as d:
            for text in ('00' * 16, 'abc', '11' * 17, 'zz' * 16):
                path = os.path.join(d, 'k')
                with open(path, 'w') as f:
                    f.write(text)
                rc, out, err = run(swarm_config.main, ['fake://kb_a', 'fake://kb_b', '--key-file', path])
                self.assertEqual(rc, 2, text)
                self.assertIn('32 hex digits', err)
            rc, out, err = run(swarm_config.main, ['fake://kb_a', 'fake://kb_b', '--key-file', os.path.join(d, 'none')])
            self.assertEqual(rc, 2)
            self.assertIn('cannot read the key file', err)


class SwarmConfig(unittest.TestCase):
    def test_sets_checks_and_persists_every_drone(self):
        a, b, c = drones('cfg_a', 'cfg_b', 'cfg_c')
        rc, out, err = run(swarm_config.main, ['fake://cfg_a', 'fake://cfg_b', 'fake://cfg_c', '--rate-hz', '8',
                                               '--scheme', 'cu'])
        self.assertEqual(rc, 0, err)
        self.assertIn('swarm consistent: 3 drones', out)
        for k, d in enumerate((a, b, c)):
            writes = dict(d.param_writes)
            self.assertEqual(writes['uwbB.agentId'], k)
            self.assertEqual(writes['uwbB.nAgents'], 3)
            self.assertAlmostEqual(writes['uwbB.rateHz'], 8.0)
            self.assertEqual(writes['uwbB.scheme'], 2)
            self.assertEqual(d.persistent_store['uwbB.agentId'], k)
            d.reboot()  # stored values come back at power-on
            self.assertEqual(d.value('uwbB.agentId'), k)
            self.assertEqual(d.value('uwbB.nAgents'), 3)

    def test_pairwise_scheme_is_written_and_capped_at_the_firmware_limit(self):
        a, b = drones('pw_a', 'pw_b')
        rc, out, err = run(swarm_config.main, ['fake://pw_a', 'fake://pw_b', '--scheme', 'pairwise'])
        self.assertEqual(rc, 0, err)
        for d in (a, b):
            self.assertEqual(dict(d.param_writes)['uwbB.scheme'], 4)
        many = drones(*['pw_m%d' % k for k in range(9)])
        rc, out, err = run(swarm_config.main, ['fake://pw_m%d' % k for k in range(9)] + ['--scheme', 'pairwise'])
        self.assertEqual(rc, 2)
        self.assertIn('UWB_PW_MAX_AGENTS', err)
        self.assertTrue(all(d.param_writes == [] for d in many), 'a refused swarm gets no writes')

    def test_ci_scheme_is_written_on_tdma_and_on_broadcast(self):
        a, b = drones('ci_a', 'ci_b')
        for proto, value in ((['--protocol', 'broadcast'], 1), ([], 0)):
            rc, out, err = run(swarm_config.main, ['fake://ci_a', 'fake://ci_b', '--scheme', 'ci'] + proto)
            self.assertEqual(rc, 0, err)
            self.assertIn('swarm consistent', out)
            for d in (a, b):
                writes = dict(d.param_writes)
                self.assertEqual(writes['uwbB.scheme'], 5)
                self.assertEqual(writes['uwbB.protocol'], value)
                self.assertEqual(d.persistent_store['uwbB.scheme'], 5)

    def test_broadcast_protocol_period_and_ids_are_written_and_stored(self):
        a, b, c = drones('bc_a', 'bc_b', 'bc_c')
        rc, out, err = run(swarm_config.main, ['fake://bc_a', 'fake://bc_b', 'fake://bc_c', '--protocol', 'broadcast',
                                               '--period-ms', '60', '--n-agents', '5', '--ids', '4,0,2'])
        self.assertEqual(rc, 0, err)
        self.assertIn('swarm consistent: 3 drones of 5', out)
        self.assertIn('broadcast every 60 ms', out)
        for k, d in zip((4, 0, 2), (a, b, c)):
            writes = dict(d.param_writes)
            self.assertEqual(writes['uwbB.agentId'], k)
            self.assertEqual(writes['uwbB.nAgents'], 5)
            self.assertEqual(writes['uwbB.protocol'], 1)
            self.assertEqual(writes['uwbB.periodMs'], 60)
            d.reboot()
            self.assertEqual(d.value('uwbB.protocol'), 1)
            self.assertEqual(d.value('uwbB.periodMs'), 60)
        # back to TDMA: the protocol is written, the period left as stored
        rc, out, err = run(swarm_config.main, ['fake://bc_a', 'fake://bc_b'])
        self.assertEqual(rc, 0, err)
        self.assertEqual(dict(a.param_writes)['uwbB.protocol'], 0)
        self.assertIn('tdma', out)
        # a swarm of 32 (the firmware's UWB_MAX_AGENTS), its last two drones configured here
        rc, out, err = run(swarm_config.main, ['fake://bc_a', 'fake://bc_b', '--protocol', 'broadcast',
                                               '--period-ms', '70', '--n-agents', '32', '--ids', '30,31'])
        self.assertEqual(rc, 0, err)
        self.assertEqual(dict(b.param_writes)['uwbB.agentId'], 31)
        self.assertNotIn('warning', err)
        rc, out, err = run(swarm_config.main, ['fake://bc_a', 'fake://bc_b', '--protocol', 'broadcast',
                                               '--period-ms', '50', '--n-agents', '32', '--ids', '30,31'])
        self.assertEqual(rc, 0, err)
        self.assertIn('warning: 32 drones x 1.93 ms exceed --period-ms 50', err)
        # no --period-ms: the simulator's derived period (uwb_sr_period_ms), 62 ms for 32, 20 for 8
        for n, ms in ((32, 62), (16, 31), (8, 20), (2, 20)):
            rc, out, err = run(swarm_config.main, ['fake://bc_a', 'fake://bc_b', '--protocol', 'broadcast',
                                                   '--n-agents', str(n), '--ids', '0,1'])
            self.assertEqual(rc, 0, err)
            self.assertEqual(dict(a.param_writes)['uwbB.periodMs'], ms)
            self.assertNotIn('warning', err)

    def test_bad_protocol_period_count_and_ids_exit_2_before_any_write(self):
        names = ['bad_a', 'bad_b', 'bad_c']
        ds = drones(*names)
        uris = ['fake://' + n for n in names]
        cases = [
            (['--protocol', 'broadcast', '--period-ms', '4'], '--period-ms 4: expected 5 .. 1000'),
            (['--protocol', 'broadcast', '--period-ms', '1001'], '--period-ms 1001'),
            (['--protocol', 'broadcast', '--period-ms', '5x'], "--period-ms '5x': expected an integer"),
            (['--period-ms', '50'], 'only with --protocol broadcast'),
            (['--protocol', 'broadcast', '--scheme', 'pairwise'], 'TDMA only'),
            (['--scheme', 'cix'], 'invalid choice'),
            (['--protocol', 'aloha'], 'invalid choice'),
            (['--n-agents', '33'], '--n-agents 33: expected 2 .. 32'),
            (['--n-agents', '2'], '3 URIs but --n-agents 2'),
            (['--ids', '0,1,1'], 'an id given twice'),
            (['--ids', '0,1,3'], '--ids 3: expected ids 0 .. 2'),
            (['--ids', '0,1'], '--ids gives 2 ids for 3 URIs'),
            (['--ids', '0,one,2'], 'expected comma-separated integers'),
            (['--n-agents', '9', '--scheme', 'pairwise'], 'UWB_PW_MAX_AGENTS'),
        ]
        for extra, message in cases:
            with self.subTest(extra=extra):
                rc, out, err = run(swarm_config.main, uris + extra) if message != 'invalid choice' else \
                    self._argparse_exit(uris + extra)
                self.assertEqual(rc, 2, err)
                self.assertIn(message, err)
        self.assertTrue(all(d.param_writes == [] for d in ds), 'refused configurations write nothing')
        rc, out, err = run(swarm_config.main, ['fake://x%d' % k for k in range(33)])
        self.assertEqual(rc, 2)
        self.assertIn('33 URIs: a swarm has 2 .. 32 drones', err)

    @staticmethod
    def _argparse_exit(argv):
        """argparse's own refusals exit 2 through SystemExit with its message on stderr."""
        err = io.StringIO()
        try:
            with redirect_stderr(err), redirect_stdout(io.StringIO()):
                swarm_config.main(argv)
        except SystemExit as e:
            return e.code, '', err.getvalue()
        return 0, '', err.getvalue()

    def test_inconsistent_swarm_is_reported(self):
        a, b = drones('inc_a', 'inc_b')
        a.params['uwbB.agentId'][1], a.params['uwbB.nAgents'][1] = 0, 2
        b.params['uwbB.agentId'][1], b.params['uwbB.nAgents'][1] = 0, 3
        rc, out, err = run(swarm_config.main, ['fake://inc_a', 'fake://inc_b', '--check-only'])
        self.assertEqual(rc, 1)
        self.assertIn('agent ids', err)
        self.assertIn('uwbB.nAgents differs', err)
        self.assertEqual(a.param_writes, [], 'check-only writes nothing')

    def test_bad_uri_file_names_file_and_line(self):
        with tempfile.NamedTemporaryFile('w', suffix='.txt', delete=False) as f:
            f.write('# swarm\nradio://0/80/2M/E7E7E7E701\nnot-a-uri\n')
        try:
            rc, out, err = run(swarm_config.main, [f.name])
        finally:
            os.remove(f.name)
        self.assertEqual(rc, 2)
        self.assertIn('%s:3:' % f.name, err)


class LogFlight(unittest.TestCase):
    def test_csv_rows_decoded_from_log_packets(self):
        a, b = drones('log_a', 'log_b')
        for k, d in enumerate((a, b)):
            d.params['uwbB.agentId'][1], d.params['uwbB.nAgents'][1] = k, 2
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, 'flight.csv')
            rc, out, err = run(log_flight.main, ['fake://log_a', 'fake://log_b', '--out', path,
                                                 '--duration-s', '1.5', '--period-ms', '20'])
            self.assertEqual(rc, 0, err)
            with open(path, encoding='utf-8') as f:
                self.assertTrue(f.readline().startswith('#'))
                rows = list(csv.DictReader(f))
        self.assertEqual(list(rows[0].keys()), log_flight.COLUMNS)
        self.assertEqual(log_flight.COLUMNS[:16], log_flight.SIM_COLUMNS)
        for agent in ('0', '1'):
            mine = [r for r in rows if r['id'] == agent]
            self.assertGreater(len(mine), 18, 'about 75 rows at 50 Hz in 1.5 s (fewer on a loaded machine)')
            last = mine[-1]
            # the fake's model: x = 1 + 0.1 t, y = -2, varX = 0.01, rng0 = 2 m + 40 ticks of delay error
            self.assertAlmostEqual(float(last['est_y_m']), -2.0, places=5)
            self.assertGreater(float(last['est_x_m']), 1.0)
            self.assertAlmostEqual(float(last['pxx_m2']), 0.01, places=6)
            self.assertAlmostEqual(float(last['pxy_m2']), 0.002, places=6)
            self.assertAlmostEqual(float(last['rng0_m']), 2.0 + 40 * fake_link.METERS_PER_TICK, places=4)
            self.assertAlmostEqual(float(last['rng1_m']), 3.0 + 40 * fake_link.METERS_PER_TICK, places=4)
            self.assertEqual(last['true_x_m'], '', 'no ground truth on a drone')
            self.assertEqual(last['health'], '0')
            # the replay columns (swarmulator --replay): the initial state on the first row, then the
            # prediction interval since the drone's previous row; no TDOA pairs or per-range peer states
            self.assertEqual(mine[0]['init_x_m'], mine[0]['est_x_m'])
            self.assertEqual(mine[0]['pred_dt_s'], '')
            self.assertEqual(last['init_x_m'], '')
            self.assertAlmostEqual(float(last['pred_dt_s']), float(last['t_s']) - float(mine[-2]['t_s']), places=9)
            self.assertGreater(float(last['pred_dt_s']), 0.0)
            self.assertEqual(last['twr'], '')
        times = [float(r['t_s']) for r in rows]
        self.assertEqual(times, sorted(times))

    def test_out_in_missing_folder_is_bad_input(self):
        drones('log_c')
        rc, out, err = run(log_flight.main, ['fake://log_c', '--out', '/nonexistent/dir/f.csv'])
        self.assertEqual(rc, 2)
        self.assertIn('--out', err)


class Calibration(unittest.TestCase):
    def test_antenna_delay_corrected_and_stored(self):
        (d,) = drones('cal_a', true_antenna_delay_ticks=32951 + 40)
        d.params['uwbB.agentId'][1], d.params['uwbB.nAgents'][1] = 1, 2
        self.assertEqual(calibrate_antenna_delay.corrected_delay(32951, 2.0 + 40 * fake_link.METERS_PER_TICK, 2.0),
                         32991)
        rc, out, err = run(calibrate_antenna_delay.main, ['fake://cal_a', '--peer', '0', '--distance-m', '2.0',
                                                          '--duration-s', '1.2', '--min-samples', '5'])
        self.assertEqual(rc, 0, err)
        self.assertEqual(d.value('uwbB.antDelay'), 32991)
        self.assertEqual(d.persistent_store['uwbB.antDelay'], 32991)
        self.assertAlmostEqual(d.log_value('uwbB.rng0', 0.0), 2.0, places=6)

    def test_implausible_correction_refused(self):
        (d,) = drones('cal_b', true_antenna_delay_ticks=32951 + 40)
        d.params['uwbB.agentId'][1], d.params['uwbB.nAgents'][1] = 1, 2
        rc, out, err = run(calibrate_antenna_delay.main, ['fake://cal_b', '--peer', '0', '--distance-m', '40',
                                                          '--duration-s', '1.0', '--min-samples', '5'])
        self.assertEqual(rc, 1)
        self.assertEqual(d.value('uwbB.antDelay'), 32951, 'nothing written')


def decode_pieces(mem, n):
    out = []
    for i in range(n):
        vals = struct.unpack('<33f', mem[i * 132:(i + 1) * 132])
        out.append((vals[0:8], vals[8:16], vals[16:24], vals[32]))
    return out


def poly(c, t):
    return sum(ci * t ** i for i, ci in enumerate(c))


class FlyTrajectories(unittest.TestCase):
    def test_upload_received_per_agent_file(self):
        a, b = drones('fly_a', 'fly_b')
        shared = os.path.join(REPO, 'trajectories', 'greenhouse_small', 'xytrajectory.txt')
        rc, out, err = run(fly_trajectories.main, ['fake://fly_a', 'fake://fly_b', '--trajectory', shared,
                                                   '--height-m', '1.2', '--upload-only'])
        self.assertEqual(rc, 0, err)
        for k, d in enumerate((a, b)):
            pts = fly_trajectories.read_waypoints(fly_trajectories.trajectory_for(shared, k))
            self.assertTrue(fly_trajectories.trajectory_for(shared, k).endswith('xytrajectory%d.txt' % k))
            if len(pts) == 1:  # a hovering relay: one constant piece
                pts = [pts[0], (pts[0][0] + 1.0, pts[0][1], pts[0][2])]
            defines = [c for c in d.hl_commands if c[0] == 6]
            self.assertEqual(len(defines), 1)
            cmd, tid, loc, typ, offset, n = struct.unpack('<BBBBIB', defines[0])  # cflib's define_trajectory
            self.assertEqual(offset, 0)
            self.assertEqual(n, len(pts) - 1)
            self.assertEqual(tid, fly_trajectories.TRAJECTORY_ID)
            pieces = decode_pieces(d.mem_bytes(fake_link.MEM_TYPE_TRAJ), n)
            for i, (x, y, z, dur) in enumerate(pieces):  # the spline passes through every way-point
                self.assertAlmostEqual(dur, pts[i + 1][0] - pts[i][0], places=4)
                self.assertAlmostEqual(poly(x, 0), pts[i][1], places=4)
                self.assertAlmostEqual(poly(y, dur), pts[i + 1][2], places=3)
                self.assertAlmostEqual(poly(z, 0.5 * dur), 1.2, places=6)

    def test_full_flight_sequence(self):
        (d,) = drones('fly_c')
        with tempfile.NamedTemporaryFile('w', suffix='.txt', delete=False) as f:
            f.write('0 0 0\n0.3 1 0\n0.6 1 1\n')
        try:
            rc, out, err = run(fly_trajectories.main, ['fake://fly_c', '--trajectory', f.name, '--settle-s', '0.1'])
        finally:
            os.remove(f.name)
        self.assertEqual(rc, 0, err)
        self.assertEqual(d.value('commander.enHighLevel'), 1)
        kinds = [c[0] for c in d.hl_commands]
        for k in (6, 7, 12, 13, 8, 3):  # define, takeoff, go_to, start_trajectory, land, stop
            self.assertIn(k, kinds)
        self.assertLess(kinds.index(7), kinds.index(13))
        self.assertLess(kinds.index(13), kinds.index(8))

    def test_bad_trajectory_file_named_with_line(self):
        drones('fly_d')
        with tempfile.NamedTemporaryFile('w', suffix='.txt', delete=False) as f:
            f.write('0 0 0\n0 1 0\n')
        try:
            rc, out, err = run(fly_trajectories.main, ['fake://fly_d', '--trajectory', f.name])
        finally:
            os.remove(f.name)
        self.assertEqual(rc, 2)
        self.assertIn('%s:2:' % f.name, err)


class DeckIdentity(unittest.TestCase):
    def test_identity_written_through_the_one_wire_memory(self):
        stock = write_deck_identity.encode_ow(0xBC, 0x06, {'Board name': 'Loco deck'})
        (d,) = drones('ow_a', ow_image=stock)
        rc, out, err = run(write_deck_identity.main, ['fake://ow_a'])
        self.assertEqual(rc, 1, 'a stock deck is not rewritten without --force')
        self.assertIn('0xBC', err)
        rc, out, err = run(write_deck_identity.main, ['fake://ow_a', '--force'])
        self.assertEqual(rc, 0, err)
        mem = d.mem_bytes(fake_link.MEM_TYPE_1W)
        want = write_deck_identity.encode_ow(0, 0, {'Board revision': 'B', 'Board name': 'uwbPeerB'})
        self.assertEqual(mem[:8], want[:8], 'header: VID 0, PID 0, CRC')
        self.assertIn(b'uwbPeerB', mem)


if __name__ == '__main__':
    unittest.main(verbosity=2)
