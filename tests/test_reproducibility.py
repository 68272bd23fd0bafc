"""The reproducibility contract: the simulated paths give the same bits on every CPU.

Two kinds of check. A static one reads the package's source: no simulated path may call a
function whose last bits depend on the CPU (numpy's transcendental ufuncs, which dispatch to
SVML on AVX-512 and to libm elsewhere; ``math``'s, which are libm; BLAS products; numpy's
ziggurat normals). A dynamic one runs the sensitive paths in fresh processes under emulated
CPUs and compares the digests of their outputs.
"""

import ast
import json
import os
import pathlib
import platform
import subprocess
import sys
import textwrap

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "formation"

#: numpy functions whose float64 results depend on the CPU or on BLAS.
NUMPY_FORBIDDEN = {
    "sin", "cos", "tan", "arcsin", "arccos", "arctan", "arctan2", "sinh", "cosh", "tanh",
    "arcsinh", "arccosh", "arctanh", "exp", "exp2", "expm1", "log", "log2", "log10", "log1p",
    "logaddexp", "logaddexp2", "hypot", "sinc", "power", "float_power", "cbrt", "matmul",
    "dot", "vdot", "inner", "outer", "einsum", "tensordot", "kron", "linalg",
}  # fmt: skip
#: math functions (the C library's libm, with CPU-dependent variants).
MATH_FORBIDDEN = {
    "sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sinh", "cosh", "tanh", "asinh",
    "acosh", "atanh", "exp", "exp2", "expm1", "log", "log2", "log10", "log1p", "hypot", "pow",
    "dist", "erf", "erfc", "gamma", "lgamma", "cbrt",
}  # fmt: skip
#: Generator methods that call libm (the ziggurat's wedge and tail).
RNG_FORBIDDEN = {"standard_normal", "normal", "lognormal", "standard_exponential",
                 "exponential", "gamma", "standard_gamma", "beta", "vonmises"}  # fmt: skip
#: A line may opt out with this marker when its value never reaches a simulation (a p-value,
#: an interval bound printed rounded); the reason goes after it.
MARKER = "# cpu: "
#: Folders and files outside the simulated paths (drawing, the command line's own text).
EXEMPT = {"plotting", "numerics.py", "bench.py"}


def _modules():
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE)
        if rel.parts[0] in EXEMPT or rel.name in EXEMPT:
            continue
        yield path


def _violations(path):
    source = path.read_text()
    lines = source.splitlines()
    tree = ast.parse(source)
    found = []

    def report(node, what):
        line = lines[node.lineno - 1]
        if MARKER not in line:
            found.append(
                (node.lineno, node.col_offset, f"{path.relative_to(ROOT)}:{node.lineno}: {what}")
            )

    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name):
            owner, name = node.value.id, node.attr
            if owner in ("np", "numpy") and name in NUMPY_FORBIDDEN:
                report(node, f"np.{name}")
            elif owner == "math" and name in MATH_FORBIDDEN:
                report(node, f"math.{name}")
        if isinstance(node, ast.Attribute) and node.attr in RNG_FORBIDDEN:
            if not (isinstance(node.value, ast.Name) and node.value.id == "numerics"):
                report(node, f".{node.attr} (numpy's ziggurat: use formation.numerics)")
        if isinstance(node, ast.BinOp) and isinstance(node.op, ast.MatMult):
            report(node, "the @ operator (BLAS)")
        if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Pow):
            int_base = isinstance(node.left, ast.Constant) and isinstance(node.left.value, int)
            if not int_base:  # float ** y is libm's pow for Python and numpy scalars
                report(node, "** on a float (libm pow)")
    return [text for *_, text in sorted(found)]


def test_no_simulated_path_calls_a_cpu_dependent_function():
    found = [v for path in _modules() for v in _violations(path)]
    assert not found, "CPU-dependent calls (use formation.numerics):\n" + "\n".join(found)


def test_the_source_check_can_fail(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text(
        textwrap.dedent("""\
        import math
        import numpy as np
        a = np.sin(1.0) + math.exp(2.0)
        b = np.ones((2, 2)) @ np.ones(2)
        c = rng.standard_normal(3)
        d = 1.5 ** 2
        e = np.exp(1.0)  # cpu: a comment with the marker is allowed
        f = 2 ** 10
    """)
    )
    found = [v.split(": ", 1)[1] for v in _violations_of(bad)]
    assert found == ["np.sin", "math.exp", "the @ operator (BLAS)",
                     ".standard_normal (numpy's ziggurat: use formation.numerics)",
                     "** on a float (libm pow)"]  # fmt: skip


def _violations_of(path):
    # _violations reports paths relative to the repository; a tmp file is not under it
    global ROOT
    saved, ROOT = ROOT, path.parent
    try:
        return _violations(path)
    finally:
        ROOT = saved


# --- the sensitive paths under emulated CPUs ----------------------------------------------

#: Each digest is of a path where one ulp anywhere changes the result: the saturating PID
#: formation (chaotic: its turn rate switches like on-off), noisy IT2 runs in a batch and alone
#: (batch composition must not matter), a world with every primitive, a robustness cell, and the
#: fuzzy controllers on random readings.
SCRIPT = textwrap.dedent("""\
    import hashlib, json
    import numpy as np
    from formation.studies.scenario import run_scenario
    from formation.fuzzy import paper_flc
    from formation.studies.robustness import run_grid
    from formation.sim import SimConfig

    def digest(*arrays):
        h = hashlib.sha256()
        for a in arrays:
            h.update(np.ascontiguousarray(a).tobytes())
        return h.hexdigest()[:16]

    out = {}
    pid = run_scenario("open", leader="pid", follower="pid", config=SimConfig(t_max=30.0))
    out["pid-open"] = digest(pid.result.poses, pid.result.velocity)
    pid6 = run_scenario("six-obstacles", leader="pid", follower="pid",
                        config=SimConfig(t_max=90.0))
    out["pid-six"] = digest(pid6.result.poses)
    noisy = dict(sensor_noise=5.0, actuator_noise=0.05, config=SimConfig(t_max=40.0))
    batch = run_scenario("six-obstacles", leader="it2", follower="it2", seeds=range(6), **noisy)
    alone = run_scenario("six-obstacles", leader="it2", follower="it2", seeds=[4], **noisy)
    out["it2-noisy-batch"] = digest(batch.result.poses)
    out["it2-noisy-alone-equals-batch"] = bool(
        np.array_equal(alone.result.poses[:, 0], batch.result.poses[: len(alone.result.poses), 4]))
    t1 = run_scenario("oval", leader="t1-27", follower="t1-8", config=SimConfig(t_max=30.0))
    out["t1-oval"] = digest(t1.result.poses, t1.result.ranges)
    grid = run_grid(["circle"], [("it2", "desai")], runs=4, n_worlds=2, sensor_noise=[10.0],
                    config=SimConfig(t_max=30.0))
    out["grid-cell"] = digest(grid.select_dtypes("number").to_numpy(dtype=float))
    x = np.random.default_rng(0).uniform(0.0, 300.0, size=(5000, 3))
    out["flc"] = digest(*(paper_flc(k).infer(x) for k in ("it2", "t1-8", "t1-27")))
    print(json.dumps(out))
""")

#: Emulated CPUs: numpy's baseline kernels (no AVX2/FMA3), numba code for a generic x86-64,
#: OpenBLAS's Sandybridge kernels (no FMA), glibc's non-FMA libm variants.
SETTINGS = {
    "default": {},
    "numpy-baseline": {"NPY_DISABLE_CPU_FEATURES": "X86_V3"},
    "numba-generic": {"NUMBA_CPU_NAME": "generic"},
    "openblas-sandybridge": {"OPENBLAS_CORETYPE": "Sandybridge"},
    "glibc-no-fma": {"GLIBC_TUNABLES": "glibc.cpu.hwcaps=-AVX2,-FMA,-AVX"},
}


def _run(script, settings, cache_dir):
    env = {k: v for k, v in os.environ.items()
           if not k.startswith(("NPY_", "NUMBA_", "OPENBLAS_", "GLIBC_"))}  # fmt: skip
    env.update(settings)
    if "NUMBA_CPU_NAME" in settings:  # code for another CPU must not land in the shared cache
        env["NUMBA_CACHE_DIR"] = str(cache_dir)
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          env=env, cwd=ROOT, timeout=1800)  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def digests(tmp_path_factory):
    # numba code compiled for the generic CPU is kept between test sessions (it takes a
    # minute to compile); elsewhere the package's own cache is used
    cache = ROOT / ".venv" / "numba-cache-generic"
    cache = cache if cache.parent.is_dir() else tmp_path_factory.mktemp("numba-generic")
    return {name: _run(SCRIPT, s, cache) for name, s in SETTINGS.items()}


@pytest.mark.slow
@pytest.mark.parametrize("setting", [s for s in SETTINGS if s != "default"])
def test_sensitive_paths_give_the_same_bits_on_an_emulated_cpu(digests, setting):
    base, other = digests["default"], digests[setting]
    assert base["it2-noisy-alone-equals-batch"] is True
    differ = {k: (base[k], other[k]) for k in base if base[k] != other[k]}
    assert not differ, f"{setting} changes {differ}"


EMULATION_WORKS = textwrap.dedent("""\
    import hashlib, json
    import numpy as np
    x = np.random.default_rng(0).uniform(-4.0, 4.0, 200_000)
    a = np.random.default_rng(1).normal(size=(37, 16))
    b = np.random.default_rng(2).normal(size=(16, 24))
    full = a @ b
    rows = bool(np.array_equal(full[5:17], a[5:17] @ b) and np.array_equal(full, np.vstack(
        [a[i:i + 3] @ b for i in range(0, 37, 3)])))
    print(json.dumps({"np.sin": hashlib.sha256(np.sin(x).tobytes()).hexdigest()[:16],
                      "blas-rows-independent": rows}))
""")


_GLIBC = platform.libc_ver()[0] == "glibc" and platform.machine() in ("x86_64", "AMD64")


@pytest.mark.slow
@pytest.mark.skipif(not _GLIBC, reason="the emulations are glibc's and x86's")
def test_the_libm_emulation_changes_numpys_sin(tmp_path):
    # The check above could pass because an emulation does nothing: glibc's non-FMA variants
    # must change numpy's own np.sin on some of 200,000 angles.
    base = _run(EMULATION_WORKS, {}, tmp_path)
    libm = _run(EMULATION_WORKS, SETTINGS["glibc-no-fma"], tmp_path)
    assert libm["np.sin"] != base["np.sin"], "GLIBC_TUNABLES did not change np.sin"


@pytest.mark.slow
@pytest.mark.skipif(not _GLIBC, reason="the emulations are glibc's and x86's")
def test_the_blas_emulation_changes_a_products_bits(tmp_path):
    # OpenBLAS's Haswell kernels (also chosen on AMD Zen) give a row other bits in a matrix of
    # another height; its Sandybridge kernels do not. The package's fixed-order products
    # (formation.numerics.matmul) give the same bits under both.
    rows = {core: _run(EMULATION_WORKS, {"OPENBLAS_CORETYPE": core}, tmp_path)
            for core in ("Haswell", "Sandybridge")}  # fmt: skip
    assert [r["blas-rows-independent"] for r in rows.values()] == [False, True], rows
