#!/usr/bin/env python3
"""Measure the speed of rSim, RoboCIn's VSSS physics simulator, from Python.

What it measures
    rSim (PyPI package ``rc-robosim``, module ``robosim``; the C++/ODE physics under
    rSoccer's VSS gym) stepping a 3 v 3 VSS match (field type 0, Division B), built
    and stepped the way rSoccer's ``VSS-v0`` does it: ``robosim.VSS(field_type,
    n_blue, n_yellow, time_step_ms, ball, blue, yellow)``, then ``step(commands)``
    with one ``[left, right]`` wheel speed in rad/s per robot (blue first), then
    ``get_state()`` (rSoccer reads the state after every step; ``--no-state`` skips
    it). Each run simulates ``--seconds`` of game time in steps of ``--step-ms``.

    This is physics only: seeded random wheel commands (uniform within the motors'
    limit, +-rbt_motor_max_rpm, as rSoccer clips them), changed every 20 steps, as
    in coach-host's own physics benchmark. No strategy, no referee, no gym, no
    observation or reward code. Building the simulator and drawing the commands are
    not timed; the Python call overhead of ``step``/``get_state`` is (it is part of
    what any Python user of rSim pays).

    rSim always does 5 ODE sub-steps per step whatever the step length, so the cost
    of a step hardly depends on ``--step-ms``: longer steps give a higher real-time
    factor. ``--step-ms`` is an integer (rSim takes whole milliseconds): 16 is about
    one 60 fps vision frame (the default here), 25 is rSoccer VSS's default.

Output
    One JSON line on stdout: {"simulator": "rSim", "package": "rc-robosim",
    "version": ..., "step_ms": ..., "steps_per_sec": median, "real_time_factor":
    median, "runs": [...], ...}. real_time_factor = simulated seconds / wall seconds.

Installing rc-robosim
    ``bash coach-host/bench/install-rsim.sh [VENV]`` (default ``target/rsim-venv``),
    then run this script with that venv's python. PyPI has rc-robosim 1.2 wheels for
    CPython 3.6-3.10 only; on 3.11+ pip builds the sdist, which needs ODE 0.16.2
    (Debian: libode-dev), a C++ compiler, and pybind11 found locally instead of the
    GitHub download its CMakeLists asks for. The install script handles all that.

Usage
    target/rsim-venv/bin/python coach-host/bench/rsim_speed.py [--step-ms 16]
        [--seconds 60] [--runs 3] [--seed 1] [--no-state]

Uses no network. Exits 2 with a message on stderr if ``robosim`` cannot be imported.
"""

import argparse
import json
import math
import os
import platform
import random
import statistics
import sys
import time

N_BLUE = 3
N_YELLOW = 3
COMMAND_EVERY = 20  # steps between new random wheel commands


def import_robosim():
    try:
        import robosim  # noqa: F401
    except ImportError as e:
        sys.stderr.write(
            "rsim_speed.py: cannot import the rSim module 'robosim' (PyPI package "
            "rc-robosim) with %s: %s\n"
            "Install it with: bash coach-host/bench/install-rsim.sh target/rsim-venv\n"
            "then run: target/rsim-venv/bin/python coach-host/bench/rsim_speed.py\n"
            % (sys.executable, e)
        )
        sys.exit(2)
    return robosim


def package_version():
    try:
        from importlib.metadata import version

        return version("rc-robosim")
    except Exception:
        return "unknown"


def initial_positions(rng, field):
    """Random placement like rSoccer VSS-v0's _get_initial_positions_frame."""
    hl, hw = field["length"] / 2, field["width"] / 2

    def xy():
        return (rng.uniform(-hl + 0.1, hl - 0.1), rng.uniform(-hw + 0.1, hw - 0.1))

    ball = xy()
    placed = [ball]
    robots = []
    for _ in range(N_BLUE + N_YELLOW):
        p = xy()
        while min(math.dist(p, q) for q in placed) < 0.1:
            p = xy()
        placed.append(p)
        robots.append([p[0], p[1], rng.uniform(0, 360)])
    return [ball[0], ball[1], 0.0, 0.0], robots[:N_BLUE], robots[N_BLUE:]


def one_run(robosim, args, field):
    rng = random.Random(args.seed)
    ball, blue, yellow = initial_positions(rng, field)
    sim = robosim.VSS(args.field_type, N_BLUE, N_YELLOW, args.step_ms, ball, blue, yellow)
    max_wheel = field["rbt_motor_max_rpm"] / 60.0 * 2.0 * math.pi  # rad/s
    steps = max(1, round(args.seconds * 1000.0 / args.step_ms))
    commands = [
        [[rng.uniform(-max_wheel, max_wheel), rng.uniform(-max_wheel, max_wheel)]
         for _ in range(N_BLUE + N_YELLOW)]
        for _ in range((steps + COMMAND_EVERY - 1) // COMMAND_EVERY)
    ]
    step = sim.step
    get_state = sim.get_state
    read_state = not args.no_state
    state = None
    start = time.perf_counter()
    for i in range(steps):
        step(commands[i // COMMAND_EVERY])
        if read_state:
            state = get_state()
    wall = time.perf_counter() - start
    if state is None:
        state = get_state()
    if not all(math.isfinite(v) for v in state):
        sys.stderr.write("rsim_speed.py: warning: non-finite values in rSim's final state\n")
    sim_seconds = steps * args.step_ms / 1000.0
    return {
        "steps": steps,
        "wall_s": round(wall, 4),
        "steps_per_sec": round(steps / wall, 1),
        "real_time_factor": round(sim_seconds / wall, 2),
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=60.0, help="simulated seconds per run (60)")
    ap.add_argument("--step-ms", type=int, default=16, help="step length in whole ms (16; rSoccer VSS uses 25)")
    ap.add_argument("--runs", type=int, default=3, help="repeats; medians are reported (3)")
    ap.add_argument("--seed", type=int, default=1, help="seed for placements and wheel commands (1)")
    ap.add_argument("--field-type", type=int, default=0, help="0 = Division B (3 v 3), as VSS-v0 (0)")
    ap.add_argument("--no-state", action="store_true", help="do not call get_state() after each step")
    args = ap.parse_args()
    if args.step_ms <= 0 or args.runs <= 0 or not args.seconds > 0:
        ap.error("--step-ms, --runs and --seconds must be positive")

    robosim = import_robosim()
    probe = robosim.VSS(args.field_type, N_BLUE, N_YELLOW, args.step_ms, [0.0, 0.0, 0.0, 0.0],
                        [[-0.2 * i, 0.0, 0.0] for i in range(1, N_BLUE + 1)],
                        [[0.2 * i, 0.0, 0.0] for i in range(1, N_YELLOW + 1)])
    field = probe.get_field_params()
    del probe

    load_before = os.getloadavg()
    runs = [one_run(robosim, args, field) for _ in range(args.runs)]
    out = {
        "simulator": "rSim",
        "package": "rc-robosim",
        "version": package_version(),
        "step_ms": args.step_ms,
        "steps_per_sec": round(statistics.median(r["steps_per_sec"] for r in runs), 1),
        "real_time_factor": round(statistics.median(r["real_time_factor"] for r in runs), 2),
        "runs": runs,
        "robots": [N_BLUE, N_YELLOW],
        "field_type": args.field_type,
        "seconds_per_run": args.seconds,
        "command_every_steps": COMMAND_EVERY,
        "seed": args.seed,
        "reads_state": not args.no_state,
        "python": platform.python_version(),
        "loadavg_1m_before": round(load_before[0], 2),
    }
    print(json.dumps(out), flush=True)


if __name__ == "__main__":
    main()
