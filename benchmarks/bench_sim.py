"""Throughput of the batched simulator against a per-run Python loop, measured in one process.

The issue's target: at least 1,000,000 robot-steps per second on one core for 1,000 batched
runs of two robots with three range sensors each in the six-obstacle world, controllers
excluded (a constant controller). Sensing, swept collision checks, the actuator limits and the
run bookkeeping are all included; so is the set-up (world compilation, distance table).

The baseline is the same code path, ``simulate``, called once per run in a Python loop (what a
user without batching would write). Robot-steps are counted from the steps each run actually
took (``summary().steps`` times the number of robots).

Run with ``.venv/bin/python benchmarks/bench_sim.py`` (about a minute); ``--quick`` for a
smaller check.
"""

import argparse
import os
import time

import numpy as np

from formation.sensors import SensorModel
from formation.sim import ConstantController, SimConfig, simulate
from formation.world import load_world


def _run(world, seeds, config, record):
    ctrl = ConstantController(9.0, 0.2)  # the paper's cruise speed, a gentle turn
    t0 = time.perf_counter()
    res = simulate(world, leader=ctrl, follower=ctrl, seeds=seeds, config=config, record=record)
    elapsed = time.perf_counter() - t0
    return elapsed, int(res.summary().steps.sum()) * 2


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=1000)
    parser.add_argument("--t-max", type=float, default=60.0, help="horizon per run, s")
    parser.add_argument("--baseline-runs", type=int, default=10)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args(argv)
    if args.quick:
        args.runs, args.t_max, args.baseline_runs, args.repeats = 200, 10.0, 3, 1

    world = load_world("six-obstacles")
    seeds = list(range(args.runs))
    plain = SimConfig(t_max=args.t_max)
    noisy = SimConfig(
        t_max=args.t_max,
        actuator_noise=0.05,
        sensor=SensorModel(noise_sigma=2.0, bias=0.5, dropout_prob=0.05),
    )
    print(f"six-obstacles, {args.runs} runs x 2 robots x 3 sensors, t_max {args.t_max:g} s, "
          f"dt 0.1 s; pid {os.getpid()}, {os.cpu_count()} cpus visible")  # fmt: skip
    rows = []
    for label, config, record in (
        ("batched, noise off, record=False", plain, False),
        ("batched, noise off, record=True", plain, True),
        ("batched, sensor+actuator noise", noisy, False),
    ):
        best, steps = np.inf, 0
        for _ in range(args.repeats):
            elapsed, steps = _run(world, seeds, config, record)
            best = min(best, elapsed)
        rows.append((label, best, steps, steps / best))

    base_time, base_steps = 0.0, 0
    for seed in seeds[: args.baseline_runs]:
        elapsed, steps = _run(world, [seed], plain, False)
        base_time += elapsed
        base_steps += steps
    base_rate = base_steps / base_time
    rows.append((f"per-run loop ({args.baseline_runs} runs)", base_time, base_steps, base_rate))

    print(f"{'mode':40s} {'time s':>8s} {'robot-steps':>12s} {'robot-steps/s':>14s} {'ratio':>7s}")
    for label, elapsed, steps, rate in rows:
        print(f"{label:40s} {elapsed:8.3f} {steps:12d} {rate:14,.0f} {rate / base_rate:7.1f}")
    target = rows[0][3]
    verdict = "meets" if target >= 1e6 else "misses"
    print(f"target 1,000,000 robot-steps/s (noise off, record=False): {verdict} ({target:,.0f})")


if __name__ == "__main__":
    main()
