"""Speed of the paper's fuzzy controllers, against pyit2fls and scikit-fuzzy, in one process.

Run from the repository root:

    .venv/bin/python benchmarks/bench_fuzzy.py [--batch 100000] [--repeats 7]

Prints evaluations per second of
- ours: the IT2 8-rule controller batched over ``--batch`` random readings, and one
  unbatched call (in microseconds); the type-1 8-rule controller, centre of sets and
  centroid;
- pyit2fls 0.9 (pure Python; its C backend is not installed): ``IT2Mamdani`` with CoSet type
  reduction and KM, output domains of 1001 points, one reading per call;
- scikit-fuzzy 0.5: the type-1 8-rule controller, one reading per call and in its array mode;
and the ratios between them, all measured in this run. BLAS is held to one thread so that
"one core" means one core. Timings take the best of ``--repeats`` runs (the machine is
shared); the medians are printed beside them.
"""

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from formation.fuzzy import paper_flc  # noqa: E402
from formation.fuzzy._reference import pyit2fls_controller, skfuzzy_controller  # noqa: E402


def _timed(function, repeats):
    """Best and median wall time of ``repeats`` calls of ``function()``."""
    function()  # warm up
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return min(times), statistics.median(times)


def _rate(n, times):
    best, median = times
    return n / best, n / median


def main(argv=None):
    """Run the benchmark and print its table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batch", type=int, default=100_000, help="batched readings")
    parser.add_argument("--repeats", type=int, default=7, help="timing repeats (best is kept)")
    parser.add_argument("--single", type=int, default=2_000, help="unbatched calls per repeat")
    parser.add_argument("--reference-calls", type=int, default=200, help="pyit2fls calls")
    args = parser.parse_args(argv)

    rng = np.random.default_rng(20261214)
    x = rng.uniform(0.0, 300.0, size=(args.batch, 3))
    it2 = paper_flc("it2")
    t1_cos = paper_flc("t1-8")
    t1_centroid = paper_flc("t1-8", t_norm="minimum", defuzzifier="centroid")
    rows = {}

    rows["ours IT2, batched"] = _rate(args.batch, _timed(lambda: it2.infer(x), args.repeats))
    one = x[0]

    def single_calls():
        for _ in range(args.single):
            it2.infer(one)

    rows["ours IT2, one call"] = _rate(args.single, _timed(single_calls, args.repeats))
    rows["ours T1 (CoS), batched"] = _rate(
        args.batch, _timed(lambda: t1_cos.infer(x), args.repeats)
    )
    n_centroid = min(args.batch, 20_000)
    rows["ours T1 (centroid), batched"] = _rate(
        n_centroid, _timed(lambda: t1_centroid.infer(x[:n_centroid]), max(2, args.repeats // 2))
    )

    pyit2fls = pyit2fls_controller(algorithm="KM")
    calls = x[: args.reference_calls]
    rows["pyit2fls IT2 (CoSet, KM)"] = _rate(
        len(calls), _timed(lambda: [pyit2fls(r) for r in calls], 2)
    )
    skfuzzy = skfuzzy_controller()
    rows["scikit-fuzzy T1, one call"] = _rate(
        len(calls), _timed(lambda: [skfuzzy(r) for r in calls], 2)
    )
    n_array = 2_000
    rows["scikit-fuzzy T1, array mode"] = _rate(n_array, _timed(lambda: skfuzzy(x[:n_array]), 2))

    print(f"{'controller':32s} {'evals/s (best)':>16s} {'(median)':>14s}")
    for name, (best, median) in rows.items():
        print(f"{name:32s} {best:16,.0f} {median:14,.0f}")
    single_us = 1e6 / rows["ours IT2, one call"][0]
    print(f"\nours IT2, one unbatched call: {single_us:.1f} us (best), "
          f"{1e6 / rows['ours IT2, one call'][1]:.1f} us (median)")  # fmt: skip

    def ratio(a, b):
        return rows[a][0] / rows[b][0]

    print("\nratios (best / best, same run):")
    pairs = [
        ("ours IT2, batched", "pyit2fls IT2 (CoSet, KM)"),
        ("ours IT2, one call", "pyit2fls IT2 (CoSet, KM)"),
        ("ours T1 (CoS), batched", "scikit-fuzzy T1, one call"),
        ("ours T1 (centroid), batched", "scikit-fuzzy T1, one call"),
        ("ours T1 (centroid), batched", "scikit-fuzzy T1, array mode"),
    ]
    for a, b in pairs:
        print(f"  {a} / {b}: {ratio(a, b):,.0f}x")
    targets = [
        ("IT2 batched >= 1,000,000 evals/s", rows["ours IT2, batched"][0] >= 1e6),
        ("IT2 one call <= 50 us", single_us <= 50.0),
        ("IT2 batched >= 10,000 x pyit2fls", ratio(*pairs[0]) >= 1e4),
    ]
    print("\ntargets:")
    for name, met in targets:
        print(f"  {name}: {'met' if met else 'NOT met'}")


if __name__ == "__main__":
    main()
