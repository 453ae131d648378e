"""A fake Crazyflie behind a cflib link driver, at the CRTP level.

cflib's own code (Crazyflie, SyncCrazyflie, Param, Log, Memory,
HighLevelCommander) runs unchanged against it: `register()` adds
`FakeLinkDriver` to cflib's driver list, and a URI `fake://<name>` then
connects to the `FakeDrone` registered under that name. The drone answers:

* link control and platform version (CRTP protocol 12),
* the param port: TOC v2 (ids, types, read-only and extended bits), reads,
  writes, the extended type (persistent) and persistent store/clear,
* the log port: TOC v2, reset, create/append block v2, start/stop/delete,
  and streams log data packets for started blocks from a thread,
* the memory port: memory count and details, reads and writes (a 1-wire deck
  EEPROM and the high-level commander's trajectory memory),
* the high-level commander port: every command is recorded.

Its deck-B model: peers at fixed distances, so `uwbB.rngK` =
distance + (true antenna delay - uwbB.antDelay) x metres per tick, which is
what the antenna-delay calibration corrects. Used by tests/crazyflie; not
needed to fly.
"""
import queue
import struct
import threading
import time
import zlib

import cflib.crtp
from cflib.crtp.crtpdriver import CRTPDriver
from cflib.crtp.crtpstack import CRTPPacket
from cflib.crtp.exceptions import WrongUriType

METERS_PER_TICK = 299792458.0 / (499.2e6 * 128)

# CRTP type codes (param TOC and log TOC use different numbering).
PARAM_TYPES = {'u8': (0x08, '<B'), 'u16': (0x09, '<H'), 'u32': (0x0A, '<L'), 'i8': (0x00, '<b'),
               'i16': (0x01, '<h'), 'i32': (0x02, '<i'), 'f': (0x06, '<f')}
LOG_TYPES = {'u8': (0x01, '<B'), 'u16': (0x02, '<H'), 'u32': (0x03, '<L'), 'i8': (0x04, '<b'),
             'i16': (0x05, '<h'), 'i32': (0x06, '<i'), 'f': (0x07, '<f')}
LOG_FETCH_FMT = {code: fmt for code, fmt in LOG_TYPES.values()}

MEM_TYPE_1W = 1
MEM_TYPE_TRAJ = 0x12


def _key_id(key):
    """uwb_auth_key_id of the firmware, through the ground tool's SipHash (tested on the reference vectors)."""
    import cfswarm
    return cfswarm.key_id(key)


class FakeDrone:
    """State of one fake Crazyflie with deck B; tests read and steer it."""

    def __init__(self, name, peer_distances_m=(2.0, 3.0), true_antenna_delay_ticks=32951 + 40,
                 ow_image=b'', traj_mem_size=4096, swarm_key=bytes(range(16, 32))):
        self.name = name
        self.lock = threading.RLock()
        self.peer_distances_m = list(peer_distances_m)
        self.true_antenna_delay_ticks = true_antenna_delay_ticks
        self.param_writes = []          # (group.name, value) in arrival order
        self.persistent_store = {}      # group.name -> value stored (survives reboot())
        self.hl_commands = []           # raw high-level commander packets
        # deck B's key (RAM only: gone at reboot, in no param or log); a drone in flight has been given one
        self._swarm_key = swarm_key
        self.app_packets = []           # app-channel packets received (tests check the key never leaks back)
        self.t0 = time.monotonic()
        # params: name -> [type, value, read_only, persistent]
        self.params = {}
        for name_, typ, val, ro, pers in (
                ('uwbB.enable', 'u8', 1, False, True), ('uwbB.scheme', 'u8', 3, False, True),
                ('uwbB.agentId', 'u8', 255, False, True), ('uwbB.nAgents', 'u8', 255, False, True),
                ('uwbB.rateHz', 'f', 10.0, False, True), ('uwbB.sigmaTwr', 'f', 0.16, False, True),
                ('uwbB.antDelay', 'u32', 32951, False, True), ('deck.uwbPeerB', 'u8', 1, True, False),
                ('uwbB.protocol', 'u8', 0, False, True), ('uwbB.periodMs', 'u16', 50, False, True),
                ('deck.bcLoco', 'u8', 1, True, False), ('deck.bcFlow2', 'u8', 1, True, False),
                ('commander.enHighLevel', 'u8', 0, False, False), ('kalman.resetEstimation', 'u8', 0, False, False)):
            self.params[name_] = [typ, val, ro, pers]
        self.param_ids = list(self.params)
        # log variables: name -> type; values come from log_value()
        self.log_vars = {}
        for k in range(8):
            self.log_vars['uwbB.rng%d' % k] = 'f'
        for k in range(8):
            self.log_vars['uwbB.R%d' % k] = 'f'
        for n in ('nOk', 'nTimeout', 'nLateTx', 'nRxFail', 'nBadFrm'):
            self.log_vars['uwbB.' + n] = 'u32'
        self.log_vars['uwbB.health'] = 'u8'
        self.log_vars['uwbB.keyId'] = 'u32'
        self.log_vars['uwbB.pxy'] = 'f'
        for n in ('stateEstimate.x', 'stateEstimate.y', 'stateEstimate.vx', 'stateEstimate.vy', 'kalman.varX',
                  'kalman.varY', 'ctrltarget.x', 'ctrltarget.y', 'acc.x', 'acc.y'):
            self.log_vars[n] = 'f'
        self.log_ids = list(self.log_vars)
        self.blocks = {}  # id -> {'vars': [(log id, fetch code)], 'period_ms': int, 'started': bool, 'next': t}
        # memories: list of (type, bytearray, 8-byte address)
        self.mems = [(MEM_TYPE_1W, bytearray(ow_image.ljust(112, b'\xff')), bytes(range(1, 9))),
                     (MEM_TYPE_TRAJ, bytearray(traj_mem_size), bytes(8))]

    # ---- model ----
    def value(self, name):
        return self.params[name][1]

    def log_value(self, name, t_s):
        n_agents = self.value('uwbB.nAgents')
        configured = self.value('uwbB.agentId') != 255 and n_agents != 255
        if name.startswith('uwbB.rng'):
            k = int(name[8:])
            if not configured or k >= len(self.peer_distances_m):
                return 0.0
            bias_ticks = self.true_antenna_delay_ticks - self.value('uwbB.antDelay')
            return self.peer_distances_m[k] + bias_ticks * METERS_PER_TICK
        if name.startswith('uwbB.R'):
            k = int(name[6:])
            return 0.0356 if configured and k < len(self.peer_distances_m) else 0.0
        if name == 'uwbB.nOk':
            return int(10 * t_s) if configured else 0
        if name == 'uwbB.health':
            return (0 if self._swarm_key else 5) if configured else 4
        if name == 'uwbB.keyId':
            return _key_id(self._swarm_key) if self._swarm_key else 0
        if name == 'stateEstimate.x':
            return 1.0 + 0.1 * t_s
        if name == 'stateEstimate.y':
            return -2.0
        if name == 'stateEstimate.vx':
            return 0.1
        if name in ('kalman.varX', 'kalman.varY'):
            return 0.01
        if name == 'uwbB.pxy':
            return 0.002
        return 0 if self.log_vars[name] != 'f' else 0.0

    def reboot(self):
        """Power cycle: non-persistent state back to defaults, stored values loaded."""
        with self.lock:
            fresh = FakeDrone(self.name, self.peer_distances_m, self.true_antenna_delay_ticks)
            self.params = fresh.params
            self._swarm_key = None
            for k, v in self.persistent_store.items():
                self.params[k][1] = v
            self.blocks = {}

    def mem_bytes(self, mem_type):
        for typ, data, _ in self.mems:
            if typ == mem_type:
                return bytes(data)
        raise KeyError(mem_type)

    # ---- CRTP ----
    def handle(self, pk, out):
        with self.lock:
            port, ch, d = pk.port, pk.channel, bytes(pk.data)
            if port == 0x0F and ch == 1:  # link service source: magic string -> protocol versioning
                out(0x0F, 1, b'Bitcraze Crazyflie'.ljust(28, b'\x00'))
            elif port == 0x0D and ch == 2:  # app channel: deck B's swarm key packet (uwb_deck_b.h)
                self.app_packets.append(d)
                if d[:2] == b'UK':
                    status = 1
                    if len(d) == 19 and d[2] == 1 and d[3:] != bytes(16):
                        self._swarm_key = d[3:]
                        status = 0
                    kid = _key_id(self._swarm_key) if self._swarm_key else 0
                    out(0x0D, 2, b'UK' + bytes([status]) + struct.pack('<I', kid))
            elif port == 0x0D and ch == 1 and d[:1] == b'\x00':  # platform: protocol version
                out(0x0D, 1, bytes([0, 12]))
            elif port == 0x02:
                self._param(ch, d, out)
            elif port == 0x05:
                self._log(ch, d, out)
            elif port == 0x04:
                self._mem(ch, d, out)
            elif port == 0x08:
                self.hl_commands.append(d)

    @staticmethod
    def _toc(ch, d, names, entry, out, port):
        if ch != 0:
            return False
        if d[0] == 3:  # CMD_TOC_INFO_V2
            crc = zlib.crc32(''.join(names).encode())
            out(port, 0, struct.pack('<BHI', 3, len(names), crc))
        elif d[0] == 2:  # CMD_TOC_ITEM_V2
            idx = struct.unpack('<H', d[1:3])[0]
            if idx < len(names):
                group, name = names[idx].split('.')
                out(port, 0, struct.pack('<BH', 2, idx) + bytes([entry(names[idx])]) +
                    group.encode() + b'\x00' + name.encode() + b'\x00')
        return True

    def _param_type_byte(self, name):
        typ, _, ro, pers = self.params[name]
        return PARAM_TYPES[typ][0] | (0x40 if ro else 0) | (0x10 if pers else 0)

    def _param(self, ch, d, out):
        if self._toc(ch, d, self.param_ids, self._param_type_byte, out, 0x02):
            return
        if ch == 1:  # read
            idx = struct.unpack('<H', d[:2])[0]
            name = self.param_ids[idx]
            typ, val = self.params[name][:2]
            out(0x02, 1, struct.pack('<HB', idx, 0) + struct.pack(PARAM_TYPES[typ][1], val))
        elif ch == 2:  # write
            idx = struct.unpack('<H', d[:2])[0]
            name = self.param_ids[idx]
            typ, _, ro, _ = self.params[name]
            if not ro:
                self.params[name][1] = struct.unpack(PARAM_TYPES[typ][1], d[2:])[0]
                self.param_writes.append((name, self.params[name][1]))
            out(0x02, 2, struct.pack('<H', idx) + struct.pack(PARAM_TYPES[typ][1], self.params[name][1]))
        elif ch == 3:
            cmd, idx = d[0], struct.unpack('<H', d[1:3])[0]
            name = self.param_ids[idx]
            if cmd == 7:  # extended type v2: [cmd, id, status, type]
                out(0x02, 3, struct.pack('<BHBB', 7, idx, 0, 1 if self.params[name][3] else 0))
            elif cmd == 3:  # persistent store
                ok = self.params[name][3]
                if ok:
                    self.persistent_store[name] = self.params[name][1]
                out(0x02, 3, struct.pack('<BHB', 3, idx, 0 if ok else 2))
            elif cmd == 5:  # persistent clear
                self.persistent_store.pop(name, None)
                out(0x02, 3, struct.pack('<BHB', 5, idx, 0))

    def _log(self, ch, d, out):
        if self._toc(ch, d, self.log_ids, lambda n: LOG_TYPES[self.log_vars[n]][0], out, 0x05):
            return
        if ch != 1:
            return
        cmd = d[0]
        if cmd == 5:  # reset
            self.blocks = {}
            out(0x05, 1, bytes([5, 0, 0]))
        elif cmd in (6, 7):  # create / append v2: [cmd, id, (storage<<4|fetch, id lo, id hi)...]
            bid = d[1]
            if cmd == 6:
                self.blocks[bid] = {'vars': [], 'period_ms': 100, 'started': False, 'next': 0.0}
            items = d[2:]
            for i in range(0, len(items) - 2, 3):
                fetch = items[i] & 0x0F
                self.blocks[bid]['vars'].append((struct.unpack('<H', items[i + 1:i + 3])[0], fetch))
            out(0x05, 1, bytes([cmd, bid, 0]))
        elif cmd == 3:  # start: [cmd, id, period in 10 ms]
            bid = d[1]
            status = 0 if bid in self.blocks else 2
            if bid in self.blocks:
                self.blocks[bid]['period_ms'] = 10 * d[2]
                self.blocks[bid]['started'] = True
            out(0x05, 1, bytes([3, bid, status]))
        elif cmd in (2, 4):  # delete / stop
            bid = d[1]
            if bid in self.blocks:
                if cmd == 2:
                    del self.blocks[bid]
                else:
                    self.blocks[bid]['started'] = False
            out(0x05, 1, bytes([cmd, bid, 0]))

    def stream(self, out):
        """Log data packets due now: [block id, 24-bit ms timestamp, values]."""
        with self.lock:
            now = time.monotonic()
            t_s = now - self.t0
            ms = int(t_s * 1000) & 0xFFFFFF
            for bid, b in self.blocks.items():
                if b['started'] and now >= b['next']:
                    b['next'] = now + b['period_ms'] / 1000.0
                    data = bytes([bid]) + struct.pack('<I', ms)[:3]
                    for vid, fetch in b['vars']:
                        v = self.log_value(self.log_ids[vid], t_s)
                        fmt = LOG_FETCH_FMT[fetch]
                        data += struct.pack(fmt, int(v) if fmt != '<f' else float(v))
                    out(0x05, 2, data)

    def _mem(self, ch, d, out):
        if ch == 0:
            if d[0] == 1:
                out(0x04, 0, bytes([1, len(self.mems)]))
            elif d[0] == 2 and d[1] < len(self.mems):
                typ, data, addr = self.mems[d[1]]
                out(0x04, 0, bytes([2, d[1], typ]) + struct.pack('<I', len(data)) + addr)
        elif ch == 1:  # read [id, addr, len] -> [id, addr, status, data]
            mid, addr, n = struct.unpack('<BIB', d[:6])
            data = self.mems[mid][1]
            out(0x04, 1, struct.pack('<BIB', mid, addr, 0) + bytes(data[addr:addr + n]))
        elif ch == 2:  # write [id, addr, data] -> [id, addr, status]
            mid, addr = struct.unpack('<BI', d[:5])
            payload = d[5:]
            data = self.mems[mid][1]
            ok = addr + len(payload) <= len(data)
            if ok:
                data[addr:addr + len(payload)] = payload
            out(0x04, 2, struct.pack('<BIB', mid, addr, 0 if ok else 1))


DRONES = {}


class FakeLinkDriver(CRTPDriver):
    """cflib link driver for URIs fake://<name> (see register())."""

    def __init__(self):
        super().__init__()
        self.uri = ''
        self.drone = None
        self.rx = queue.Queue()
        self._stop = threading.Event()
        self._thread = None

    def connect(self, uri, radio_link_statistics_callback, link_error_callback):
        if not uri.startswith('fake://'):
            raise WrongUriType('Not a fake link URI')
        name = uri[len('fake://'):]
        if name not in DRONES:
            raise WrongUriType('No fake drone named ' + name)
        self.uri = uri
        self.drone = DRONES[name]
        self._thread = threading.Thread(target=self._streamer, daemon=True)
        self._thread.start()

    def _out(self, port, channel, data):
        pk = CRTPPacket()
        pk.set_header(port, channel)
        pk.data = bytearray(data)
        self.rx.put(pk)

    def _streamer(self):
        while not self._stop.is_set():
            self.drone.stream(self._out)
            time.sleep(0.005)

    def send_packet(self, pk):
        self.drone.handle(pk, self._out)

    def receive_packet(self, wait=0):
        try:
            if wait == 0:
                return self.rx.get(block=False)
            return self.rx.get(timeout=None if wait < 0 else wait)
        except queue.Empty:
            return None

    def get_status(self):
        return 'fake link'

    def get_name(self):
        return 'fake'

    def scan_interface(self, address=None):
        return [['fake://' + n, ''] for n in DRONES]

    def close(self):
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=1)

    def get_link_address(self):
        return 0


def register(*drones):
    """Make fake://<name> reach each drone through cflib's driver list."""
    for d in drones:
        DRONES[d.name] = d
    if not cflib.crtp.CLASSES:
        cflib.crtp.init_drivers()
    if FakeLinkDriver not in cflib.crtp.CLASSES:
        cflib.crtp.CLASSES.insert(0, FakeLinkDriver)
