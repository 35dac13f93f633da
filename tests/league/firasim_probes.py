#!/usr/bin/env python3
"""Record reference responses ("probes") from the league simulator FIRASim.

What it does
    Drives an already running FIRASim through its own UDP protocol and records
    what it answers: for each probe (a robot driving straight, spinning, a ball
    rolled into a wall, a shove, a penalty, ...) it places all six robots and the
    ball still, holds zero wheel speeds for about 0.5 s so that everything
    settles, fires the probe's t = 0 events (wheel commands and/or a ball
    replacement with a velocity), sends the later events on time, and keeps
    every vision frame from t = -0.1 s to the probe's duration.  Each probe is
    run `--repeats` times.  The result is a JSON fixture (see `write_fixture`)
    that coach-rl's Rust tests compare our own simulator against.

    Protobuf is hand-encoded (FIRASim's messages are tiny and flat), so only the
    Python standard library is needed.

Time
    `t` in the fixture is SIMULATED time: the `step` field of FIRASim's vision
    `Environment` messages (milliseconds, +16 per physics step; counted as
    round(step / 16) steps, since FIRASim's int() truncation makes the field
    1 ms short now and then), relative to t = 0, where t = 0 is the step of the first vision frame that arrives after
    the probe's t = 0 events were sent.  Before sending, the client drains the
    vision socket, so the events always go out right after the newest frame.
    A later event at time T is sent right after the frame at the first
    multiple of 16 ms that is >= T - 0.016, i.e. just before the step that
    produces the frame at ceil(T / 0.016) * 0.016.  The wheel commands in force
    are resent after every frame.

How it is run
    Normally through run_firasim_probes.sh beside this file, which does all of
    the following.  By hand, everything runs inside ONE private network
    namespace that has only the loopback link:

        unshare -n sh -c 'ip link set lo up; ip link set lo multicast on;
            ip route add 224.0.0.0/4 dev lo;
            Xvfb :99 -nolisten tcp & sleep 1;
            DISPLAY=:99 /path/to/FIRASim -H & sleep 3;
            python3 tests/league/firasim_probes.py --out fixture.json'

    FIRASim is started with `-H` (headless; it still needs an X server, hence
    Xvfb and DISPLAY) and no other flag: no `--xlr8` (that switches ODE to
    QuickStep) and no `--atkfault`.  Its built-in defaults are used: vision
    noise and vanishing off, send delay 0, vision to multicast 224.0.0.1:10002,
    commands on UDP 20011; its internal referee (`posProcess`) is not called in
    this version.

Network
    It only talks to loopback: it refuses a command address outside
    127.0.0.0/8, a vision group that is not multicast, and a multicast
    interface outside 127.0.0.0/8.
"""

import argparse
import collections
import datetime
import ipaddress
import json
import math
import select
import shlex
import socket
import struct
import sys
import time

STEP_MS = 16
STEP_S = STEP_MS / 1000.0
DEFAULT_COMMIT = "8955749cb4c4f5e4f6fb3db89903742624ad3314"

ROBOT_KEYS = [("yellow", 0), ("yellow", 1), ("yellow", 2), ("blue", 0), ("blue", 1), ("blue", 2)]

# Parking spots for robots a probe does not use: still, heading 0, beside the
# side walls (y = +-0.60; the walls' inner faces are at +-0.65), the same in
# every probe and clear of every probe's paths.
PARK = {
    ("yellow", 0): (0.25, -0.60, 0.0),
    ("yellow", 1): (-0.50, 0.60, 0.0),
    ("yellow", 2): (0.00, 0.60, 0.0),
    ("blue", 0): (-0.50, -0.60, 0.0),
    ("blue", 1): (0.00, -0.60, 0.0),
    ("blue", 2): (0.50, -0.60, 0.0),
}
# Where the ball waits in probes that do not use it.
BALL_PARK = (-0.25, 0.45)

STOP_FRAMES = 12      # zero wheels before placing (brakes what moved in the last run)
PLACE_GAP_FRAMES = 6  # frames between the two identical placements
SETTLE_FRAMES = 31    # zero wheels after the second placement (0.496 s)
PRE_S = 0.1           # frames kept before t = 0


# --------------------------------------------------------------------------
# protobuf wire format (proto3, FIRASim's msg/*.proto)

def _varint(n):
    out = bytearray()
    while True:
        b = n & 0x7F
        n >>= 7
        if n:
            out.append(b | 0x80)
        else:
            out.append(b)
            return bytes(out)


def _key(field, wire):
    return _varint((field << 3) | wire)


def _double(field, v):
    return _key(field, 1) + struct.pack("<d", float(v))


def _uint(field, v):
    return _key(field, 0) + _varint(int(v))


def _msg(field, payload):
    return _key(field, 2) + _varint(len(payload)) + payload


def _read_varint(buf, i):
    shift = 0
    result = 0
    while True:
        b = buf[i]
        i += 1
        result |= (b & 0x7F) << shift
        if not b & 0x80:
            return result, i
        shift += 7


def _fields(buf):
    i, n = 0, len(buf)
    while i < n:
        key, i = _read_varint(buf, i)
        field, wire = key >> 3, key & 7
        if wire == 0:
            v, i = _read_varint(buf, i)
        elif wire == 1:
            v = struct.unpack_from("<d", buf, i)[0]
            i += 8
        elif wire == 2:
            ln, i = _read_varint(buf, i)
            v = bytes(buf[i:i + ln])
            i += ln
        elif wire == 5:
            v = struct.unpack_from("<f", buf, i)[0]
            i += 4
        else:
            raise ValueError("unsupported wire type %d" % wire)
        yield field, v


def encode_packet(wheels, robots=None, ball=None):
    """fira_message.sim_to_ref.Packet.

    wheels: {(color, id): (left, right)} in rad/s.
    robots: optional list of (color, id, x, y, heading_rad) replacements.
    ball: optional (x, y, vx, vy) ball replacement.
    """
    cmds = b""
    for (color, rid), (left, right) in sorted(wheels.items()):
        cmd = _uint(1, rid) + _uint(2, color == "yellow") + _double(6, left) + _double(7, right)
        cmds += _msg(1, cmd)
    out = _msg(1, cmds)
    if robots or ball is not None:
        rep = b""
        if ball is not None:
            bx, by, bvx, bvy = ball
            rep += _msg(1, _double(1, bx) + _double(2, by) + _double(3, bvx) + _double(4, bvy))
        for color, rid, x, y, heading in robots or []:
            # Replacement orientation is in DEGREES; turnon must be true.
            pos = _uint(1, rid) + _double(2, x) + _double(3, y) + _double(4, math.degrees(heading))
            rep += _msg(2, _msg(1, pos) + _uint(5, color == "yellow") + _uint(6, 1))
        out += _msg(2, rep)
    return out


def _decode_robot(buf):
    r = {1: 0, 2: 0.0, 3: 0.0, 4: 0.0, 5: 0.0, 6: 0.0, 7: 0.0}
    for f, v in _fields(buf):
        r[f] = v
    return r[1], (r[2], r[3], r[4], r[5], r[6], r[7])


def decode_environment(buf):
    """fira_message.sim_to_ref.Environment -> dict (proto3: absent = 0)."""
    env = {"step": 0, "ball": (0.0, 0.0, 0.0, 0.0, 0.0, 0.0), "robots": {}}
    for f, v in _fields(buf):
        if f == 1:
            env["step"] = v
        elif f == 2:
            for ff, vv in _fields(v):
                if ff == 1:
                    b = {1: 0.0, 2: 0.0, 3: 0.0, 4: 0.0, 5: 0.0, 6: 0.0}
                    for fb, vb in _fields(vv):
                        b[fb] = vb
                    env["ball"] = (b[1], b[2], b[3], b[4], b[5], b[6])
                elif ff in (2, 3):
                    rid, state = _decode_robot(vv)
                    env["robots"][("yellow" if ff == 2 else "blue", rid)] = state
    return env


# --------------------------------------------------------------------------
# the link to FIRASim

def _require_loopback(addr, what):
    ip = ipaddress.ip_address(socket.gethostbyname(addr))
    if not ip.is_loopback:
        sys.exit("refusing %s %s: not a loopback address" % (what, addr))


class Link:
    def __init__(self, vision_group, vision_port, vision_iface, cmd_host, cmd_port):
        if not ipaddress.ip_address(vision_group).is_multicast:
            sys.exit("refusing vision group %s: not multicast" % vision_group)
        _require_loopback(vision_iface, "multicast interface")
        _require_loopback(cmd_host, "command address")
        self.vis = socket.socket(socket.AF_INET, socket.SOCK_DGRAM, socket.IPPROTO_UDP)
        self.vis.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.vis.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 21)
        self.vis.bind((vision_group, vision_port))
        mreq = socket.inet_aton(vision_group) + socket.inet_aton(vision_iface)
        self.vis.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP, mreq)
        self.vis.setblocking(False)
        self.cmd = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        # never let anything we send leave through another interface
        self.cmd.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_IF, socket.inet_aton(vision_iface))
        self.cmd_addr = (cmd_host, cmd_port)
        self.last_step = None
        self.gaps = []  # (from_step, to_step) where steps were skipped
        self.wall_gaps = []

    def recv(self, timeout=3.0):
        """Block for a frame, then drain the socket; return the frames in order."""
        ready, _, _ = select.select([self.vis], [], [], timeout)
        if not ready:
            raise TimeoutError("no vision frame from FIRASim in %.1f s" % timeout)
        frames = []
        while True:
            try:
                data = self.vis.recv(65536)
            except BlockingIOError:
                break
            env = decode_environment(data)
            env["n"] = int(round(env["step"] / STEP_MS))
            env["wall"] = time.monotonic()
            frames.append(env)
        return frames

    def send(self, wheels, robots=None, ball=None):
        try:
            self.cmd.sendto(encode_packet(wheels, robots, ball), self.cmd_addr)
        except ConnectionRefusedError:
            pass


# --------------------------------------------------------------------------
# probes

def robot(color, rid, x, y, heading=0.0):
    return {"color": color, "id": rid, "x": x, "y": y, "heading": heading}


def wheels_ev(t, color, rid, left, right):
    return {"t": t, "wheels": [{"color": color, "id": rid, "left": float(left), "right": float(right)}]}


def ball_ev(t, x, y, vx, vy):
    return {"t": t, "ball": {"x": x, "y": y, "vx": vx, "vy": vy}}


def setup(ball, *used):
    """All six robots: `used` ones where given, the rest parked."""
    given = {(r["color"], r["id"]): r for r in used}
    robots = []
    for key in ROBOT_KEYS:
        if key in given:
            robots.append(given[key])
        else:
            x, y, h = PARK[key]
            robots.append(robot(key[0], key[1], x, y, h))
    return {"ball": {"x": ball[0], "y": ball[1]}, "robots": robots}


def probe(name, description, setup_, events, duration):
    return {"name": name, "description": description, "setup": setup_, "events": events, "duration": duration}


def build_probes():
    P = []
    half_pi = math.pi / 2
    for w in (10, 20, 40, 60):
        P.append(probe(
            "straight_w%d" % w,
            "yellow0 from (-0.65, 0) heading 0, wheels (%d, %d) rad/s from t=0, (0, 0) from t=1.2" % (w, w),
            setup(BALL_PARK, robot("yellow", 0, -0.65, 0.0, 0.0)),
            [wheels_ev(0.0, "yellow", 0, w, w), wheels_ev(1.2, "yellow", 0, 0, 0)], 2.0))
    P.append(probe(
        "straight_w100",
        "yellow0 from (-0.68, -0.3) heading 0, wheels (100, 100) rad/s from t=0, (0, 0) from t=0.9: is there a speed clamp?",
        setup(BALL_PARK, robot("yellow", 0, -0.68, -0.3, 0.0)),
        [wheels_ev(0.0, "yellow", 0, 100, 100), wheels_ev(0.9, "yellow", 0, 0, 0)], 1.5))
    for w in (10, 30):
        P.append(probe(
            "spin_w%d" % w,
            "yellow0 at (0, 0) heading 0, wheels left -%d right +%d rad/s from t=0, (0, 0) from t=1.5" % (w, w),
            setup(BALL_PARK, robot("yellow", 0, 0.0, 0.0, 0.0)),
            [wheels_ev(0.0, "yellow", 0, -w, w), wheels_ev(1.5, "yellow", 0, 0, 0)], 2.0))
    P.append(probe(
        "turn_30_60",
        "yellow0 from (-0.5, -0.35) heading 0, wheels left 30 right 60 rad/s from t=0, (0, 0) from t=1.5",
        setup(BALL_PARK, robot("yellow", 0, -0.5, -0.35, 0.0)),
        [wheels_ev(0.0, "yellow", 0, 30, 60), wheels_ev(1.5, "yellow", 0, 0, 0)], 2.0))
    P.append(probe(
        "ball_roll_1.0",
        "ball replaced at t=0 at (-0.6, 0.3) with velocity (1.0, 0); rolls free, then meets the +x end wall beside the goal",
        setup((-0.6, 0.3)), [ball_ev(0.0, -0.6, 0.3, 1.0, 0.0)], 3.0))
    P.append(probe(
        "ball_roll_0.5",
        "ball replaced at t=0 at (-0.6, 0.3) with velocity (0.5, 0); rolls free",
        setup((-0.6, 0.3)), [ball_ev(0.0, -0.6, 0.3, 0.5, 0.0)], 6.0))
    P.append(probe(
        "ball_wall_oblique",
        "ball replaced at t=0 at (0.0, 0.2) with velocity (0.6, 0.8) into the side wall y=+0.65",
        setup((0.0, 0.2)), [ball_ev(0.0, 0.0, 0.2, 0.6, 0.8)], 2.0))
    P.append(probe(
        "ball_goal_back",
        "ball replaced at t=0 at (0.5, 0.0) with velocity (1.0, 0) into the +x goal (back wall inner face at x=0.85)",
        setup((0.5, 0.0)), [ball_ev(0.0, 0.5, 0.0, 1.0, 0.0)], 1.5))
    P.append(probe(
        "robot_into_ball",
        "yellow0 from (-0.65, 0) heading 0, wheels (50, 50) from t=0 to 2.0, into a still ball at (0.1, 0)",
        setup((0.1, 0.0), robot("yellow", 0, -0.65, 0.0, 0.0)),
        [wheels_ev(0.0, "yellow", 0, 50, 50), wheels_ev(2.0, "yellow", 0, 0, 0)], 2.0))
    P.append(probe(
        "ball_into_robot_side",
        "yellow0 still at (0.2, 0) heading pi/2 (broadside); ball replaced at t=0 at (-0.4, 0) with velocity (0.8, 0)",
        setup((-0.4, 0.0), robot("yellow", 0, 0.2, 0.0, half_pi)),
        [ball_ev(0.0, -0.4, 0.0, 0.8, 0.0)], 1.5))
    for name, h, what in (("shove_front", 0.0, "heading 0 (pushed from behind)"),
                          ("shove_side", half_pi, "heading pi/2 (pushed on its side)")):
        P.append(probe(
            name,
            "yellow0 from (-0.65, 0) heading 0, wheels (60, 60) from t=0 to 2.5, into blue0 still (zero wheels) at (-0.3, 0) %s" % what,
            setup(BALL_PARK, robot("yellow", 0, -0.65, 0.0, 0.0), robot("blue", 0, -0.3, 0.0, h)),
            [wheels_ev(0.0, "yellow", 0, 60, 60), wheels_ev(2.5, "yellow", 0, 0, 0)], 2.5))
    P.append(probe(
        "robot_wall",
        "yellow0 from (0.3, 0.4) heading 0, wheels (60, 60) from t=0 into the +x end wall beside the goal, (0, 0) from t=1.5",
        setup(BALL_PARK, robot("yellow", 0, 0.3, 0.4, 0.0)),
        [wheels_ev(0.0, "yellow", 0, 60, 60), wheels_ev(1.5, "yellow", 0, 0, 0)], 2.0))
    for y in (0.0, 0.06, 0.12):
        P.append(probe(
            "penalty_y%g" % y if y else "penalty_y0",
            "blue0 keeper still (zero wheels) at (0.71, %g) heading pi/2; ball at (0.40, 0); yellow0 kicker from (0.31, 0) heading 0, wheels (60, 60) from t=0 to 2.0" % y,
            setup((0.40, 0.0), robot("yellow", 0, 0.31, 0.0, 0.0), robot("blue", 0, 0.71, y, half_pi)),
            [wheels_ev(0.0, "yellow", 0, 60, 60), wheels_ev(2.0, "yellow", 0, 0, 0)], 2.0))
    # extras
    P.append(probe(
        "brake_reverse_w60",
        "extra: yellow0 from (-0.65, 0) heading 0, wheels (60, 60) from t=0, (-60, -60) from t=0.6, (0, 0) from t=1.2",
        setup(BALL_PARK, robot("yellow", 0, -0.65, 0.0, 0.0)),
        [wheels_ev(0.0, "yellow", 0, 60, 60), wheels_ev(0.6, "yellow", 0, -60, -60),
         wheels_ev(1.2, "yellow", 0, 0, 0)], 2.0))
    P.append(probe(
        "ball_roll_2.0",
        "extra: ball replaced at t=0 at (-0.6, 0.3) with velocity (2.0, 0); square bounce off the +x end wall beside the goal",
        setup((-0.6, 0.3)), [ball_ev(0.0, -0.6, 0.3, 2.0, 0.0)], 2.0))
    for w in (60, 100):
        P.append(probe(
            "spin_w%d" % w,
            "extra: yellow0 at (0, 0) heading 0, wheels left -%d right +%d rad/s from t=0, (0, 0) from t=1.5%s"
            % (w, w, " (a clamp on wheel speed would show here)" if w == 100 else ""),
            setup(BALL_PARK, robot("yellow", 0, 0.0, 0.0, 0.0)),
            [wheels_ev(0.0, "yellow", 0, -w, w), wheels_ev(1.5, "yellow", 0, 0, 0)], 2.0))
    P.append(probe(
        "arc_0_60",
        "extra: yellow0 from (0, -0.2) heading 0, wheels left 0 right 60 (pivot on the left wheel) from t=0, (0, 0) from t=1.0",
        setup(BALL_PARK, robot("yellow", 0, 0.0, -0.2, 0.0)),
        [wheels_ev(0.0, "yellow", 0, 0, 60), wheels_ev(1.0, "yellow", 0, 0, 0)], 1.5))
    # squeezes: a driven robot pins the ball against a wall or a still robot. FIRASim's robot is
    # wider across its wheels (0.085 m) than along its body (0.075 m): balls are placed clear of both.
    for w in (30, 60):
        P.append(probe(
            "squeeze_wall_w%d" % w,
            "extra: yellow0 from (0.3, 0.05) heading pi/2, wheels (%d, %d) from t=0 to 1.5, into a still ball at "
            "(0.31, 0.6285) resting against the side wall y=+0.65" % (w, w),
            setup((0.31, 0.6285), robot("yellow", 0, 0.3, 0.05, half_pi)),
            [wheels_ev(0.0, "yellow", 0, w, w), wheels_ev(1.5, "yellow", 0, 0, 0)], 2.0))
    P.append(probe(
        "squeeze_wall_wedge",
        "extra: yellow0 from (-0.111, 0.0475) heading 1.09 (its front 0.48 rad off the side wall), wheels (53, 53) "
        "from t=0 to 1.5, into a still ball at (0.2, 0.6285) resting against the side wall y=+0.65",
        setup((0.2, 0.6285), robot("yellow", 0, -0.111, 0.0475, 1.09)),
        [wheels_ev(0.0, "yellow", 0, 53, 53), wheels_ev(1.5, "yellow", 0, 0, 0)], 2.0))
    P.append(probe(
        "squeeze_robot_w60",
        "extra: yellow0 from (-0.5, 0) heading 0, wheels (60, 60) from t=0 to 1.5, into a still ball at (0.038, 0.01) "
        "3 mm from the back of blue0, still (zero wheels) at (0.1, 0) heading 0",
        setup((0.038, 0.01), robot("yellow", 0, -0.5, 0.0, 0.0), robot("blue", 0, 0.1, 0.0, 0.0)),
        [wheels_ev(0.0, "yellow", 0, 60, 60), wheels_ev(1.5, "yellow", 0, 0, 0)], 2.0))
    P.append(probe(
        "squeeze_robot_wedge",
        "extra: yellow0 from (-0.228, 0.385) heading -0.4824, wheels (53, 53) from t=0 to 1.5, a still ball at "
        "(-0.1737, 0.3485) 6 mm ahead of its front and 7 mm right of its axis, carried into the wheel of blue0, still "
        "(zero wheels) at (0.42, 0.082) heading pi/2 (as in a FIRASim match: the ball left at 2.1 m/s)",
        setup((-0.1737, 0.3485), robot("yellow", 0, -0.228, 0.385, -0.4824), robot("blue", 0, 0.42, 0.082, half_pi)),
        [wheels_ev(0.0, "yellow", 0, 53, 53), wheels_ev(1.5, "yellow", 0, 0, 0)], 2.0))
    for name, left, right in (("carry_turn_gentle", 45, 55), ("carry_turn_sharp", 35, 60)):
        P.append(probe(
            name,
            "extra: yellow0 from (-0.6, -0.3) heading 0, a still ball at (-0.5365, -0.3) 2 mm ahead of its front; "
            "wheels (50, 50) from t=0 (it carries the ball), (%d, %d) from t=1.2 (an arc), (0, 0) from t=2.2" % (left, right),
            setup((-0.5365, -0.3), robot("yellow", 0, -0.6, -0.3, 0.0)),
            [wheels_ev(0.0, "yellow", 0, 50, 50), wheels_ev(1.2, "yellow", 0, left, right),
             wheels_ev(2.2, "yellow", 0, 0, 0)], 3.0))
    P.append(probe(
        "kick_by_spin_w30",
        "extra: yellow0 at (0, 0) heading 0, wheels left -30 right +30 from t=0 to 1.0, a still ball at (0, 0.068) "
        "beside its left wheel, in reach of its corners",
        setup((0.0, 0.068), robot("yellow", 0, 0.0, 0.0, 0.0)),
        [wheels_ev(0.0, "yellow", 0, -30, 30), wheels_ev(1.0, "yellow", 0, 0, 0)], 2.0))
    return P


# --------------------------------------------------------------------------
# running

def _r(v):
    v = round(float(v), 5)
    return 0.0 if v == 0 else v


def frame_record(env, t):
    bx, by, _bz, bvx, bvy, _bvz = env["ball"]
    robots = {}
    for color, rid in ROBOT_KEYS:
        s = env["robots"].get((color, rid))
        if s is not None:
            robots["%s%d" % (color, rid)] = [_r(v) for v in s]
    return {"t": _r(t), "ball": [_r(bx), _r(by), _r(bvx), _r(bvy)], "robots": robots}


class RunFailed(Exception):
    pass


def run_once(link, pr, log):
    wheels = {k: (0.0, 0.0) for k in ROBOT_KEYS}
    placement = [(r["color"], r["id"], r["x"], r["y"], r["heading"]) for r in pr["setup"]["robots"]]
    ball_still = (pr["setup"]["ball"]["x"], pr["setup"]["ball"]["y"], 0.0, 0.0)

    def frames_for(n, robots=None, ball=None):
        got = []
        link.send(wheels, robots, ball)
        while len(got) < n:
            got.extend(link.recv())
            link.send(wheels)
        return got

    frames_for(STOP_FRAMES)
    frames_for(PLACE_GAP_FRAMES, placement, ball_still)
    pre = collections.deque(maxlen=SETTLE_FRAMES + 8)
    pre.extend(frames_for(SETTLE_FRAMES, placement, ball_still))
    # drain anything that came meanwhile so the events follow the newest frame
    while True:
        ready, _, _ = select.select([link.vis], [], [], 0)
        if not ready:
            break
        pre.extend(link.recv())

    events = sorted(pr["events"], key=lambda e: e["t"])
    pending = list(events)

    def fire(due):
        ball = None
        for ev in due:
            for w in ev.get("wheels", []):
                wheels[(w["color"], w["id"])] = (w["left"], w["right"])
            if "ball" in ev:
                b = ev["ball"]
                ball = (b["x"], b["y"], b["vx"], b["vy"])
        link.send(wheels, None, ball)

    # Steps are counted as n = round(step / 16): FIRASim fills `step` with
    # int(n * 0.016 * 1000), which floating-point truncation now and then makes
    # 1 ms short (..., 64096, 64111, 64128, ...).
    sent_after = pre[-1]["n"]
    due = [e for e in pending if e["t"] <= 1e-9]
    pending = [e for e in pending if e["t"] > 1e-9]
    fire(due)

    frames = []
    n0 = None
    fired_after = sent_after
    while True:
        got = link.recv()
        if fired_after is not None and got[0]["n"] != fired_after + 1:
            raise RunFailed("the frame after an event is step #%d, not #%d" % (got[0]["n"], fired_after + 1))
        fired_after = None
        if n0 is None:
            n0 = got[0]["n"]
        frames.extend(got)
        rel = got[-1]["n"] - n0
        t_last = rel * STEP_S
        if t_last >= pr["duration"] - 1e-9:
            break
        due = [e for e in pending if e["t"] <= t_last + STEP_S + 1e-9]
        pending = [e for e in pending if e["t"] > t_last + STEP_S + 1e-9]
        if due:
            for e in due:
                # the frame this event must follow: first multiple of 16 ms >= T - 0.016
                want = max(0, math.ceil((e["t"] - STEP_S) / STEP_S - 1e-6))
                if rel != want:
                    raise RunFailed("event at t=%g sent after the frame at %g s, not %g s"
                                    % (e["t"], rel * STEP_S, want * STEP_S))
            fire(due)
            fired_after = got[-1]["n"]
        else:
            link.send(wheels)

    if n0 != sent_after + 1:
        raise RunFailed("t=0 frame is step #%d, not the step after #%d" % (n0, sent_after))
    lo = n0 - int(math.floor(PRE_S / STEP_S + 1e-9))
    kept = [f for f in pre if f["n"] >= lo] + frames
    ns = [f["n"] for f in kept]
    for a, b in zip(ns, ns[1:]):
        if b - a != 1:
            raise RunFailed("vision steps jump from #%d to #%d" % (a, b))
    walls = [f["wall"] for f in kept]
    wall_gap = max(b - a for a, b in zip(walls, walls[1:]))
    rec = [frame_record(f, (f["n"] - n0) * STEP_S) for f in kept
           if (f["n"] - n0) * STEP_S <= pr["duration"] + 1e-9]
    log("  %s: %d frames, t0 step %d, largest wall-clock gap %.0f ms"
        % (pr["name"], len(rec), kept[len(kept) - len(frames)]["step"], wall_gap * 1000))
    return {"frames": rec}, wall_gap


# --------------------------------------------------------------------------
# summaries that go into the fixture's text

def _at(frames, t):
    return min(frames, key=lambda f: abs(f["t"] - t))


def measure_latency(probes):
    """How many frames after t=0 the commands show; from the recorded data."""
    out = {}
    wheel_lat = []
    for pr in probes:
        if not pr["name"].startswith("straight_"):
            continue
        for run in pr["runs"]:
            fr = [f for f in run["frames"] if f["t"] >= -1e-9]
            for i, f in enumerate(fr):
                vx, vy = f["robots"]["yellow0"][3:5]
                if math.hypot(vx, vy) > 0.01:
                    wheel_lat.append(i)
                    break
    out["wheels"] = collections.Counter(wheel_lat)
    ratio0, ratio1, ratio3 = [], [], []
    for pr in probes:
        evs = [e for e in pr["events"] if "ball" in e and e["t"] == 0.0]
        if not evs:
            continue
        b = evs[0]["ball"]
        v = math.hypot(b["vx"], b["vy"])
        for run in pr["runs"]:
            f0 = _at(run["frames"], 0.0)
            f1 = _at(run["frames"], STEP_S)
            ratio0.append(math.hypot(f0["ball"][2], f0["ball"][3]) / v)
            ratio1.append(math.hypot(f1["ball"][2], f1["ball"][3]) / v)
            f3 = _at(run["frames"], 3 * STEP_S)
            ratio3.append(math.hypot(f3["ball"][2], f3["ball"][3]) / v)
    out["ball_ratio_t0"] = (min(ratio0), max(ratio0)) if ratio0 else None
    out["ball_ratio_t1"] = (min(ratio1), max(ratio1)) if ratio1 else None
    out["ball_ratio_t3"] = (min(ratio3), max(ratio3)) if ratio3 else None
    return out


def run_spread(pr):
    """Largest difference of any x or y (ball or robot) between runs, same t."""
    worst = 0.0
    first = pr["runs"][0]["frames"]
    for run in pr["runs"][1:]:
        for a, b in zip(first, run["frames"]):
            worst = max(worst, abs(a["ball"][0] - b["ball"][0]), abs(a["ball"][1] - b["ball"][1]))
            for k, ra in a["robots"].items():
                rb = b["robots"][k]
                worst = max(worst, abs(ra[0] - rb[0]), abs(ra[1] - rb[1]))
    return worst


def penalty_outcome(pr):
    parts = []
    for i, run in enumerate(pr["runs"]):
        fr = run["frames"]
        goal = next((f["t"] for f in fr if f["ball"][0] > 0.75 + 0.0215 and abs(f["ball"][1]) < 0.2), None)
        k0 = _at(fr, 0.0)["robots"]["blue0"]
        kx = [f["robots"]["blue0"][0] for f in fr if f["t"] >= 0]
        kend = fr[-1]["robots"]["blue0"]
        parts.append("run %d: %s, keeper pushed %+.3f m in x at most and moved (%+.3f, %+.3f) m by the end" % (
            i + 1, "goal (ball past x=0.7715, |y|<0.2) at t=%.3f" % goal if goal is not None else "no goal",
            max(kx) - k0[0], kend[0] - k0[0], kend[1] - k0[1]))
    return "Recorded: " + "; ".join(parts) + "."


# --------------------------------------------------------------------------
# output

def write_fixture(path, doc):
    """JSON with one frame per line, to keep the file small and diffable."""
    with open(path, "w") as f:
        f.write("{\n")
        for key in ("simulator", "commit", "made_by", "recorded", "step_seconds", "notes"):
            f.write("  %s: %s,\n" % (json.dumps(key), json.dumps(doc[key])))
        f.write('  "probes": [\n')
        for pi, pr in enumerate(doc["probes"]):
            f.write("    {\n")
            for key in ("name", "description", "setup", "events", "duration"):
                f.write("      %s: %s,\n" % (json.dumps(key), json.dumps(pr[key])))
            f.write('      "runs": [\n')
            for ri, run in enumerate(pr["runs"]):
                f.write('        { "frames": [\n')
                lines = [json.dumps(fr, separators=(",", ":")) for fr in run["frames"]]
                f.write(",\n".join("          " + ln for ln in lines))
                f.write("\n        ] }%s\n" % ("," if ri + 1 < len(pr["runs"]) else ""))
            f.write("      ]\n")
            f.write("    }%s\n" % ("," if pi + 1 < len(doc["probes"]) else ""))
        f.write("  ]\n}\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", required=True, help="fixture JSON to write")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--vision-group", default="224.0.0.1")
    ap.add_argument("--vision-port", type=int, default=10002)
    ap.add_argument("--vision-iface", default="127.0.0.1", help="interface address to join the group on")
    ap.add_argument("--cmd-host", default="127.0.0.1")
    ap.add_argument("--cmd-port", type=int, default=20011)
    ap.add_argument("--commit", default=DEFAULT_COMMIT, help="FIRASim commit the binary was built from")
    ap.add_argument("--flags", default="-H", help="the flags FIRASim was started with (for the notes)")
    ap.add_argument("--made-by", default=None, help="command line to record (default: this one)")
    ap.add_argument("--only", default=None, help="comma-separated probe names (for trying things out)")
    ap.add_argument("--wait", type=float, default=20.0, help="seconds to wait for FIRASim's first frame")
    args = ap.parse_args()

    def log(msg):
        print(msg, file=sys.stderr, flush=True)

    link = Link(args.vision_group, args.vision_port, args.vision_iface, args.cmd_host, args.cmd_port)
    first = link.recv(timeout=args.wait)[-1]
    log("FIRASim is up: step %d, robots seen %s" % (first["step"], sorted(first["robots"])))
    if len(first["robots"]) != 6:
        sys.exit("expected 6 robots in vision, saw %d" % len(first["robots"]))

    probes = build_probes()
    if args.only:
        wanted = set(args.only.split(","))
        probes = [p for p in probes if p["name"] in wanted]
    max_gap = 0.0
    retries = 0
    for pr in probes:
        log("probe %s" % pr["name"])
        pr["runs"] = []
        while len(pr["runs"]) < args.repeats:
            try:
                run, gap = run_once(link, pr, log)
            except RunFailed as e:
                retries += 1
                if retries > 20:
                    sys.exit("too many failed runs; last: %s" % e)
                log("  run discarded (%s); again" % e)
                continue
            max_gap = max(max_gap, gap)
            pr["runs"].append(run)
        if pr["name"].startswith("penalty_"):
            pr["description"] += ". " + penalty_outcome(pr)
    # leave everything still
    link.send({k: (0.0, 0.0) for k in ROBOT_KEYS})

    lat = measure_latency(probes)

    sp = [(run_spread(pr), pr["name"]) for pr in probes if len(pr["runs"]) > 1]
    big = ["%s %.4f m" % (n, v) for v, n in sp if v >= 1e-4]
    spreads = (", ".join(big) + "; all other probes below 0.0001 m") if big else "below 0.0001 m in every probe"

    def rng(r):
        return "n/a" if r is None else "%.3f-%.3f" % r

    wl = ", ".join("%d frame(s) after t=0 in %d run(s)" % (k, v) for k, v in sorted(lat["wheels"].items()))
    notes = (
        "Recorded from FIRASim %s started as `FIRASim %s` (headless under Xvfb; no --xlr8, so ODE uses dWorldStep; "
        "no --atkfault) with its built-in defaults: vision noise and vanishing off, send delay 0, vision multicast "
        "224.0.0.1:10002, commands to UDP 20011, its internal referee (posProcess) not called in this version, Division B "
        "3v3 field, robot settings from config/Parsian.ini. Everything ran in a private network namespace on loopback only. "
        "Physics: 16 ms per vision frame in 5 ODE substeps, paced by a 17 ms Qt timer (about 0.94x real time); "
        "commands are applied when their datagram arrives, between steps. "
        "Time: t is simulated time from the vision `step` field relative to t=0, and t=0 is the step of the first vision "
        "frame after the probe's t=0 events were sent. FIRASim fills `step` with int(n*0.016*1000) for step count n, which "
        "floating-point truncation now and then makes 1 ms short (64096, 64111, 64128), so t = (n - n0)*0.016 with "
        "n = round(step/16): every frame is exactly 16 ms after the previous one. "
        "The client drains the vision socket before sending, so the events always follow the newest frame and the t=0 frame "
        "is the very next step; runs where that did not hold for any event, or where a step was missing, were discarded and "
        "redone (%d such runs). An event at T>0 is sent right after the frame at the first multiple of 16 ms >= T-0.016, "
        "so it acts from the step that produces the frame at ceil(T/0.016)*0.016 (T=1.5 acts from 1.504, T=0.9 from 0.912). "
        "The wheel commands in force (all six robots, zeros unless an event says otherwise) are resent after every frame. "
        "Latency, measured: a ball replacement sent after frame k is applied before the physics of the step that makes frame k+1, "
        "so the t=0 frame already shows the placed ball moving (vision speed / requested speed at t=0: %s). Wheel commands take "
        "one step longer: FIRASim stores the speeds on arrival but hands them to the ODE motors only at the END of a step "
        "(CRobot::step after the 5 substeps), so a command sent after frame k first moves the robot in the step that makes "
        "frame k+2; the t=0 frame still shows the old speeds and the first motion is at t=0.016 (a t=0 wheel command showed as "
        "robot speed > 0.01 m/s %s). A replaced ball starts sliding with no spin and ground friction turns that into rolling "
        "within one or two steps: its speed is %s of the requested one at t=0.016 and %s at t=0.048 (5/7 = 0.714 for a "
        "solid sphere). "
        "Runs of a probe are deterministic given the same history: run 1 of each probe follows the previous probe, runs 2 "
        "and 3 follow the same probe and come out identical; what differs with history is mostly braking and contacts. "
        "Run-to-run spread, the largest difference of any x or y between runs at the same t: %s. "
        "Each run: zero wheels for %d frames, replacement of all six robots and the ball (still), %d frames, the same replacement "
        "again, %d frames (%.3f s) of zero wheels, then the t=0 events; frames are kept from t=-0.096 (the first step >= -0.1 s) "
        "to `duration`. FIRASim quirks: replacement headings are in degrees (the fixture is in radians throughout); a robot "
        "replacement sets position and heading but does NOT reset the robot's velocities (hence the settling); BallReplacement "
        "does honour vx/vy (it sets the ball's linear velocity, zeroes its spin and puts it at z = 1.2 x radius, so it drops "
        "4 mm and rolls); FIRASim zeroes a ball slower than 0.01 m/s; a robot that tips over (body z axis < 0.9) is reset to "
        "heading 0 with zero wheel speeds (ResetTurnOver). Vision robot vx, vy are world-frame chassis velocities (m/s), "
        "omega is the chassis angular speed about z (rad/s, counter-clockwise positive); ball vx, vy likewise. "
        "Frames: ball [x, y, vx, vy]; robots [x, y, heading, vx, vy, omega]. Unused robots are parked still, heading 0, at "
        "yellow0 (0.25, -0.60), yellow1 (-0.50, 0.60), yellow2 (0.00, 0.60), blue0 (-0.50, -0.60), blue1 (0.00, -0.60), "
        "blue2 (0.50, -0.60); an unused ball waits at (-0.25, 0.45). Largest wall-clock gap between two recorded frames: "
        "%.0f ms (simulated time has no gaps)."
        % (args.commit[:7], args.flags, retries, rng(lat["ball_ratio_t0"]), wl, rng(lat["ball_ratio_t1"]), rng(lat["ball_ratio_t3"]), spreads, STOP_FRAMES, PLACE_GAP_FRAMES,
           SETTLE_FRAMES, SETTLE_FRAMES * STEP_S, max_gap * 1000))
    doc = {
        "simulator": "FIRASim",
        "commit": args.commit,
        "made_by": args.made_by or shlex.join([sys.executable] + sys.argv),
        "recorded": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "step_seconds": STEP_S,
        "notes": notes,
        "probes": probes,
    }
    write_fixture(args.out, doc)
    log("wrote %s" % args.out)


if __name__ == "__main__":
    main()
