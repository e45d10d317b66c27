#!/usr/bin/env python3
"""A gleb beam participant in Python, written from docs/protocol.md (protocol version 6).

The beam is a pinned-pinned Euler-Bernoulli strip described by its first few modes
(phi_k(x) = sin(k pi x / L)), each integrated exactly over a step with the modal force held
constant, so the energy it stores changes by exactly the work of the interface forces.

Scene keys read, all from the beam's own table [beam]: length, width, thickness, youngs_modulus,
density (SI units); optional modes (default 8) and vertices (default 21). Other [beam] keys (a
finite element solver's mesh and integrator) are not used; the end conditions of the scene are
not modelled (always pinned-pinned).

Run by the coordinator as
    beam.py participant --scene FILE --domain PREFIX --name ROLE --out DIR --spin-us US --wait W
"""

import ctypes
import json
import math
import os
import struct
import sys
import threading
import time
import tomllib

import iceoryx2 as iox2

# --- the wire (docs/protocol.md, section 3; interface/include/gleb_wire.h) --------------------

PROTOCOL_VERSION = 6
HEADER_TYPE_NAME = "gleb.wire.Header.v6"
TEXT_CAPACITY = 2048
ADOPT_VERTICES = 0xFFFFFFFF
CAPABILITY_ROUTES = 1

HANDSHAKE, INITIALIZE, ADVANCE, SAMPLE, SAVE, RESTORE, FRAME, TERMINATE, CONNECT = range(1, 10)
OK, DISCARD, ERROR = 100, 101, 102

POSITION, VELOCITY, WINDOW_START, WINDOW_END, FORCE = (1 << k for k in range(5))
FIELD_BITS = [POSITION, VELOCITY, WINDOW_START, WINDOW_END, FORCE]


class Route(ctypes.Structure):
    _fields_ = [
        ("input", ctypes.c_uint32),
        ("source", ctypes.c_uint32),
        ("extrapolate", ctypes.c_uint32),
        ("reserved", ctypes.c_uint32),
        ("seq", ctypes.c_uint64),
    ]


class Header(ctypes.Structure):
    _fields_ = [
        ("protocol", ctypes.c_uint32),
        ("kind", ctypes.c_uint32),
        ("seq", ctypes.c_uint64),
        ("t", ctypes.c_double),
        ("dt", ctypes.c_double),
        ("inputs", ctypes.c_uint32),
        ("outputs", ctypes.c_uint32),
        ("vertices", ctypes.c_uint32),
        ("observables", ctypes.c_uint32),
        ("arg", ctypes.c_uint64),
        ("compute_ns", ctypes.c_uint64),
        ("sent_ns", ctypes.c_uint64),
        ("command_latency_ns", ctypes.c_uint64),
        ("input_wait_ns", ctypes.c_uint64),
        ("idle_ns", ctypes.c_uint64),
        ("source_id", ctypes.c_uint64),
        ("routes", Route * 4),
        ("route_count", ctypes.c_uint32),
        ("text_len", ctypes.c_uint32),
        ("capabilities", ctypes.c_uint32),
        ("secret", ctypes.c_uint32),
        ("text", ctypes.c_uint8 * TEXT_CAPACITY),
    ]

    @staticmethod
    def type_name():
        return HEADER_TYPE_NAME

    def get_text(self):
        n = min(self.text_len, TEXT_CAPACITY)
        return bytes(self.text[:n]).decode("utf-8", "replace")

    def set_text(self, s):
        b = s.encode("utf-8")[:TEXT_CAPACITY]
        ctypes.memmove(self.text, b, len(b))
        self.text_len = len(b)


assert ctypes.sizeof(Header) == 2264 and ctypes.alignment(Header) == 8
assert Header.text.offset == 216 and Header.capabilities.offset == 208
assert Header.secret.offset == 212


def fields_of(mask):
    return [b for b in FIELD_BITS if mask & b]


class SceneError(Exception):
    pass


# --- the model ---------------------------------------------------------------------------------


class ModalBeam:
    """Pinned-pinned strip: modal coordinates q_k, velocities p_k; sample positions and
    velocities at `vertices` points spread over [0, L] on the line y = 0."""

    OBSERVABLES = ["kinetic_energy", "elastic_energy", "interface_work", "w_mid"]

    def __init__(self, scene):
        beam = scene.get("beam")
        if not isinstance(beam, dict):
            raise SceneError("python-beam needs a [beam] table (length, width, thickness, "
                             "youngs_modulus, density)")
        try:
            length = float(beam["length"])
            width = float(beam["width"])
            thickness = float(beam["thickness"])
            e = float(beam["youngs_modulus"])
            rho = float(beam["density"])
        except KeyError as k:
            raise SceneError(f"beam.{k.args[0]}: missing (python-beam needs it)")
        for name, v in [("length", length), ("width", width), ("thickness", thickness),
                        ("youngs_modulus", e), ("density", rho)]:
            if not (v > 0 and math.isfinite(v)):
                raise SceneError(f"beam.{name}: must be positive, got {v}")
        self.modes = int(beam.get("modes", 8))
        self.vertices = int(beam.get("vertices", 21))
        if self.modes < 1 or self.vertices < 3:
            raise SceneError("beam.modes must be >= 1 and beam.vertices >= 3")
        self.length = length
        area = width * thickness
        inertia = width * thickness**3 / 12.0
        self.modal_mass = rho * area * length / 2.0
        self.omega = [((k * math.pi / length) ** 2) * math.sqrt(e * inertia / (rho * area))
                      for k in range(1, self.modes + 1)]
        self.x = [length * i / (self.vertices - 1) for i in range(self.vertices)]
        self.phi = [[math.sin((k + 1) * math.pi * xi / length) for k in range(self.modes)]
                    for xi in self.x]
        self.phi_mid = [math.sin((k + 1) * math.pi / 2.0) for k in range(self.modes)]
        self.q = [0.0] * self.modes
        self.p = [0.0] * self.modes
        self.force = [0.0] * (2 * self.vertices)
        self.interface_work = 0.0

    def deflection(self, coords):
        return [sum(f * c for f, c in zip(row, coords)) for row in self.phi]

    def positions(self):
        w = self.deflection(self.q)
        out = []
        for xi, wi in zip(self.x, w):
            out += [xi, wi]
        return out

    def velocities(self):
        out = []
        for vi in self.deflection(self.p):
            out += [0.0, vi]
        return out

    def step(self, dt):
        fy = self.force[1::2]
        before = self.positions()
        m = self.modal_mass
        for k in range(self.modes):
            f = sum(fy[i] * self.phi[i][k] for i in range(self.vertices))
            w = self.omega[k]
            qs = f / (m * w * w)
            c, s = math.cos(w * dt), math.sin(w * dt)
            q0, p0 = self.q[k], self.p[k]
            self.q[k] = qs + (q0 - qs) * c + p0 / w * s
            self.p[k] = -(q0 - qs) * w * s + p0 * c
        after = self.positions()
        self.interface_work += sum(f * (b - a) for f, a, b in zip(self.force, before, after))

    def observe(self):
        m = self.modal_mass
        kinetic = sum(0.5 * m * p * p for p in self.p)
        elastic = sum(0.5 * m * w * w * q * q for q, w in zip(self.q, self.omega))
        w_mid = sum(f * q for f, q in zip(self.phi_mid, self.q))
        return [kinetic, elastic, self.interface_work, w_mid]

    def save(self):
        return json.dumps({"format": "python-beam/1", "modes": self.modes,
                           "vertices": self.vertices,
                           "q": [struct.pack("<d", v).hex() for v in self.q],
                           "p": [struct.pack("<d", v).hex() for v in self.p],
                           "force": [struct.pack("<d", v).hex() for v in self.force],
                           "work": struct.pack("<d", self.interface_work).hex()})

    def restore(self, text):
        try:
            s = json.loads(text)
        except (ValueError, UnicodeDecodeError):
            raise ValueError("not a python-beam state")
        if not isinstance(s, dict) or s.get("format") != "python-beam/1":
            raise ValueError("not a python-beam state")
        if s["modes"] != self.modes or s["vertices"] != self.vertices:
            raise ValueError("a state of another python-beam set-up")
        unpack = lambda h: struct.unpack("<d", bytes.fromhex(h))[0]  # noqa: E731
        self.q = [unpack(h) for h in s["q"]]
        self.p = [unpack(h) for h in s["p"]]
        self.force = [unpack(h) for h in s["force"]]
        self.interface_work = unpack(s["work"])


# --- the participant ---------------------------------------------------------------------------


class Refused(Exception):
    """A command answered with Error (or Discard)."""

    def __init__(self, text, kind=ERROR):
        super().__init__(text)
        self.kind = kind


class Participant:
    def __init__(self, beam, out):
        self.beam = beam
        self.out = out
        self.vertices = None
        self.terminated = False

    def handle(self, cmd, payload):
        """Returns (reply header, reply payload) for command `cmd` with its payload."""
        reply = Header()
        reply.protocol = PROTOCOL_VERSION
        reply.kind = OK
        reply.seq, reply.t, reply.dt = cmd.seq, cmd.t, cmd.dt
        data = []
        start = time.perf_counter_ns()
        try:
            if cmd.protocol != PROTOCOL_VERSION:
                raise Refused(f"protocol mismatch: the coordinator speaks version "
                              f"{cmd.protocol}, python-beam version {PROTOCOL_VERSION}")
            data = self.dispatch(cmd, payload, reply)
        except Refused as r:
            reply.kind = r.kind
            reply.outputs = reply.vertices = reply.observables = 0
            reply.set_text(str(r))
            data = []
        reply.compute_ns = time.perf_counter_ns() - start
        return reply, data

    def dispatch(self, cmd, payload, reply):
        b = self.beam
        kind = cmd.kind
        if kind == HANDSHAKE:
            reply.arg = PROTOCOL_VERSION
            reply.vertices = b.vertices
            reply.inputs = FORCE
            reply.outputs = POSITION | VELOCITY
            reply.observables = len(b.OBSERVABLES)
            reply.capabilities = 0  # this example completes no routed inputs
            reply.set_text("\n".join(["python-beam"] + b.OBSERVABLES))
            return []
        if kind == INITIALIZE:
            if cmd.arg != b.vertices:
                raise Refused(f"asked to initialize with {cmd.arg} interface vertices, "
                              f"but it defines {b.vertices}")
            self.vertices = b.vertices
            return []
        if kind in (ADVANCE, SAMPLE):
            if self.vertices is None:
                raise Refused("stepped before it was initialized")
            if cmd.route_count != 0:
                raise Refused("python-beam takes no routed inputs")
            n = self.vertices
            if cmd.vertices != n:
                raise Refused(f"command for {cmd.vertices} vertices, initialized with {n}")
            if cmd.inputs & ~FORCE or cmd.outputs & ~(POSITION | VELOCITY):
                raise Refused("the coordinator used a field python-beam does not need/provide")
            inputs = fields_of(cmd.inputs)
            if len(payload) != len(inputs) * 2 * n:
                raise Refused(f"command payload holds {len(payload)} values, its header "
                              f"announces {len(inputs) * 2 * n}")
            if cmd.inputs & FORCE:
                b.force = list(payload[0:2 * n])
            if kind == ADVANCE:
                if not (cmd.dt > 0 and math.isfinite(cmd.dt)):
                    raise Refused(f"step {cmd.dt} is not positive", DISCARD)
                b.step(cmd.dt)
            data = []
            for f in fields_of(cmd.outputs):
                data += b.positions() if f == POSITION else b.velocities()
            obs = b.observe()
            reply.outputs, reply.vertices, reply.observables = cmd.outputs, n, len(obs)
            return data + obs
        if kind == SAVE:
            path = cmd.get_text()
            try:
                with open(path, "w") as f:
                    f.write(b.save())
            except OSError as e:
                raise Refused(f"cannot write state to {path}: {e}")
            return []
        if kind == RESTORE:
            path = cmd.get_text()
            try:
                with open(path, "rb") as f:
                    b.restore(f.read().decode("utf-8", "replace"))
            except (OSError, ValueError, KeyError, TypeError) as e:
                raise Refused(f"cannot restore from {path}: {e}")
            return []
        if kind == FRAME:
            return []
        if kind == TERMINATE:
            self.terminated = True
            if self.out:
                figures = {"modes": b.modes, "first_frequency_hz": b.omega[0] / (2 * math.pi)}
                with open(os.path.join(self.out, "python-beam.json"), "w") as f:
                    json.dump(figures, f)
            return []
        if kind == CONNECT:
            raise Refused("python-beam takes no routed inputs (capabilities 0)")
        raise Refused(f"unknown command kind {kind}")


# --- transport (docs/protocol.md, sections 2 and 10) -------------------------------------------


def remove_domain_files(prefix):
    for top in ("/dev/shm", "/tmp/iceoryx2"):
        for root, dirs, files in os.walk(top, topdown=False):
            for name in files + dirs:
                if name.startswith(prefix):
                    path = os.path.join(root, name)
                    try:
                        if os.path.isdir(path) and not os.path.islink(path):
                            import shutil
                            shutil.rmtree(path, ignore_errors=True)
                        else:
                            os.remove(path)
                    except OSError:
                        pass


def watch_coordinator(prefix):
    expected = int(os.environ.get("GLEB_COORDINATOR_PID", os.getppid()))

    def watch():
        while True:
            if os.getppid() != expected:
                print("python-beam: the coordinator is gone; exiting", file=sys.stderr)
                remove_domain_files(prefix)
                os._exit(1)
            time.sleep(0.05)

    threading.Thread(target=watch, daemon=True).start()


def pubsub(node, name):
    return (node.service_builder(iox2.ServiceName.new(name))
            .publish_subscribe(iox2.Slice[ctypes.c_double])
            .user_header(Header)
            .max_publishers(1)
            .max_subscribers(2)
            .history_size(0)
            .subscriber_max_buffer_size(8)
            .enable_safe_overflow(True)
            .open())


def event(node, name):
    return node.service_builder(iox2.ServiceName.new(name)).event().open()


def serve(participant, prefix, role, secret):
    cfg = iox2.config.default()
    cfg.global_cfg.prefix = iox2.FileName.new(prefix)
    node = (iox2.NodeBuilder.new()
            .name(iox2.NodeName.new(f"participant-{role}"))
            .config(cfg)
            .signal_handling_mode(iox2.SignalHandlingMode.Disabled)
            .create(iox2.ServiceType.Ipc))
    command = pubsub(node, f"gleb/{role}/command")
    reply = pubsub(node, f"gleb/{role}/reply")
    command_event = event(node, f"gleb/{role}/command-event")
    reply_event = event(node, f"gleb/{role}/reply-event")
    subscriber = command.subscriber_builder().create()
    listener = command_event.listener_builder().create()
    publisher = (reply.publisher_builder()
                 .initial_max_slice_len(4096)
                 .allocation_strategy(iox2.AllocationStrategy.PowerOfTwo)
                 .create())
    notifier = reply_event.notifier_builder().create()
    timeout = iox2.Duration.from_millis(20)
    while not participant.terminated:
        sample = subscriber.receive()
        if sample is None:
            listener.timed_wait(timeout)  # then receive again: receive first, then wait
            continue
        cmd = Header.from_buffer_copy(sample.user_header().contents)
        if cmd.secret != secret:
            # Not the coordinator of this run (section 10): read nothing of it, stop.
            raise RuntimeError(f"a command on gleb/{role}/command without the run's secret "
                               f"(kind {cmd.kind}, seq {cmd.seq}): refused")
        # The number of doubles is in the iceoryx2 sample header (in 0.10 the Python Slice of
        # a received sample counts bytes).
        n = sample.header.number_of_elements
        payload = list((ctypes.c_double * n).from_address(sample.payload_ptr)) if n else []
        sample.delete()
        out_header, data = participant.handle(cmd, payload)
        out = publisher.loan_slice_uninit(len(data))
        out_header.sent_ns = time.time_ns()
        out_header.secret = secret
        ctypes.memmove(out.user_header_ptr, ctypes.addressof(out_header),
                       ctypes.sizeof(Header))
        if data:
            buf = (ctypes.c_double * len(data))(*data)
            ctypes.memmove(out.payload_ptr, buf, ctypes.sizeof(buf))
        out.assume_init().send()
        notifier.notify()


def main(argv):
    if not argv or argv[0] != "participant":
        print("usage: beam.py participant --scene FILE --domain PREFIX --name ROLE "
              "[--out DIR] [--spin-us US] [--wait poll|spin]", file=sys.stderr)
        return 2
    opts = {}
    args = argv[1:]
    if len(args) % 2:
        print(f"participant: `{args[-1]}` needs a value", file=sys.stderr)
        return 2
    for flag, value in zip(args[::2], args[1::2]):
        if flag not in ("--scene", "--domain", "--name", "--out", "--spin-us", "--wait"):
            print(f"participant: unknown option `{flag}`", file=sys.stderr)
            return 2
        opts[flag] = value
    if not all(k in opts for k in ("--scene", "--domain", "--name")):
        print("participant: --scene, --domain and --name are required", file=sys.stderr)
        return 2
    # The run's secret (section 10): in the environment, never on the command line.
    try:
        secret = int(os.environ["GLEB_RUN_SECRET"], 16)
    except (KeyError, ValueError):
        print("participant: GLEB_RUN_SECRET (8 hex digits) is not set: a participant is started "
              "by the coordinator", file=sys.stderr)
        return 2
    watch_coordinator(opts["--domain"])
    try:
        with open(opts["--scene"], "rb") as f:
            scene = tomllib.load(f)
        beam = ModalBeam(scene)
    except (OSError, tomllib.TOMLDecodeError, SceneError, ValueError) as e:
        print(f"{opts['--scene']}: {e}", file=sys.stderr)
        return 2
    try:
        serve(Participant(beam, opts.get("--out")), opts["--domain"], opts["--name"], secret)
    except Exception as e:  # a transport failure: say so, exit 1
        print(f"participant {opts['--name']}: {type(e).__name__}: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
