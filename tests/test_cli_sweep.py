"""Tests of `python -m formation sweep` and `python -m formation plot` (issue 6, issue 7)."""

import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from formation.cli import main
from formation.studies.sweep import (
    RESULT_COLUMNS,
    InProcessExecutor,
    load_sweep,
    run_chunk,
    run_sweep,
)

SWEEP = """
[sweep]
name = "cli"
seeds = 2
chunk_size = 1

[base]
env = "open"
follower = "it2"
t_max = 3.0

[grid]
leader = ["it2", "pid"]
sensor_noise = [0.0, 6.0]
"""


def _cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "formation", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=600)  # fmt: skip


def _main(capsys, *args):
    """Run the command line in this process: (exit status, stdout, stderr)."""
    try:
        code = main([str(a) for a in args])
    except SystemExit as exit_:
        code = exit_.code
    out, err = capsys.readouterr()
    return code, out, err


def _files(directory) -> dict[str, bytes]:
    root = Path(directory)
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*"))
            if p.is_file() and p.suffix != ".png"}  # fmt: skip


@pytest.fixture
def sweep_file(tmp_path):
    path = tmp_path / "cli.toml"
    path.write_text(SWEEP)
    return path


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The same sweep run in this process, uninterrupted."""
    root = tmp_path_factory.mktemp("cli-reference")
    (root / "cli.toml").write_text(SWEEP)
    run_sweep(load_sweep(root / "cli.toml"), root / "out", executor=InProcessExecutor())
    return root / "out"


def test_sweep_command_in_another_process_writes_the_same_bytes(sweep_file, tmp_path, reference):
    # `reference` was written by this process, in process; this is another process, with a
    # pool of two workers.
    a = _cli("sweep", str(sweep_file), "--out", str(tmp_path / "a"), "--workers", "2")
    assert a.returncode == 0, a.stderr
    assert "8 runs of 4 configurations in 8 chunks: 8 ran now" in a.stdout
    assert "run/s" in a.stderr  # the progress bar
    assert _files(tmp_path / "a") == _files(reference)
    table = pd.read_csv(tmp_path / "a" / "results.csv")
    assert list(table.columns) == list(RESULT_COLUMNS) and len(table) == 8


def test_sweep_command_resumes_in_installments_and_plots_a_partial_sweep(
    sweep_file, tmp_path, reference, capsys
):
    out = tmp_path / "o"
    code, stdout, err = _main(capsys, "sweep", sweep_file, "--out", out, "--max-chunks", "3",
                              "--workers", "1")  # fmt: skip
    assert code == 0, err
    assert "3 ran now, 0 were done before; 5 chunks still missing" in stdout
    code, stdout, err = _main(capsys, "plot", out, "--x", "sensor_noise")
    assert code == 0, err
    assert "3 runs (partial: 5 of 8 chunks missing)" in stdout
    code, stdout, err = _main(capsys, "sweep", sweep_file, "--out", out, "--workers", "2",
                              "--no-progress")  # fmt: skip
    assert code == 0 and err == "", err  # no progress bar
    assert "5 ran now, 3 were done before" in stdout
    assert _files(out) == _files(reference)


def test_sweep_command_killed_then_rerun_gives_the_same_bytes(
    sweep_file, tmp_path, reference, capsys
):
    out = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-m", "formation", "sweep", str(sweep_file),
                             "--out", str(out), "--workers", "1", "--no-progress"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if len(list((out / "chunks").glob("*.csv"))) >= 2:
            break
        time.sleep(0.02)
    proc.kill()  # SIGKILL: no clean-up at all
    proc.wait()
    assert not (out / "results.csv").exists() or proc.returncode == 0
    code, _, err = _main(capsys, "sweep", sweep_file, "--out", out, "--workers", "1")
    assert code == 0, err
    assert _files(out) == _files(reference)
    assert not list(out.rglob("*.tmp"))


def _default_sigint():
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_sweep_command_interrupted_exits_130_with_one_line(tmp_path):
    # A sweep far longer than the time from its first saved chunk to the interrupt (400
    # chunks; the first lands after about a second, the rest would take tens of seconds), so
    # that the interrupt always finds work left; the saved chunks are checked against the
    # same chunks run in this process.
    path = tmp_path / "long.toml"
    path.write_text(SWEEP.replace("seeds = 2", "seeds = 100"))
    out = tmp_path / "ctrl-c"
    # SIGINT back to its default in the child: a job started in the background by a
    # non-interactive shell (nohup ... &, some CI runners) ignores it, and Python then never
    # turns it into KeyboardInterrupt.
    proc = subprocess.Popen([sys.executable, "-m", "formation", "sweep", str(path),
                             "--out", str(out), "--workers", "2", "--no-progress"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=_default_sigint)  # fmt: skip
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if list((out / "chunks").glob("*.csv")):
            break
        time.sleep(0.02)
    assert proc.poll() is None, "the sweep ended before it was interrupted"
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("interrupted: ") and "rerun" in lines[0], err
    # What was saved is complete: each chunk file is that chunk's rows, byte for byte.
    sweep = load_sweep(path)
    saved = {p.stem: p.read_text() for p in (out / "chunks").glob("*.csv")}
    assert 1 <= len(saved) < len(sweep.chunks()) and not (out / "results.csv").exists()
    for chunk in sweep.chunks():
        if chunk.key in saved:
            assert saved[chunk.key] == run_chunk(chunk).to_csv(index=False, lineterminator="\n")
    assert not list(out.rglob("*.tmp"))


def test_plot_command_writes_the_standard_figures(reference, tmp_path, capsys):
    out = tmp_path / "plotted"
    out.mkdir()
    for name, data in _files(reference).items():
        (out / name).parent.mkdir(exist_ok=True)
        (out / name).write_bytes(data)
    code, stdout, err = _main(capsys, "plot", out)
    assert code == 0, err
    for name in ("success_rate.png", "time_to_target.png", "collisions.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
        assert name in stdout


BAD_SWEEP = SWEEP.replace("sensor_noise = [0.0, 6.0]", "sensor_noise = [0.0, -6.0]")


@pytest.mark.parametrize(
    ("args", "named"),
    [
        (["sweep", "missing.toml", "--out", "o"], "missing.toml"),
        (["sweep", "bad.toml", "--out", "o"], "bad.toml: [grid] `sensor_noise`"),
        (["sweep", "cli.toml", "--out", "o", "--workers", "0"], "--workers"),
        (["sweep", "cli.toml", "--out", "o", "--max-chunks", "x"], "--max-chunks"),
        (["sweep", "cli.toml"], "--out"),
        (["sweep", "cli.toml", "--out", "other"], "--out"),
        (["plot", "o"], "DIR"),
        (["plot", "empty"], "no finished run"),
        (["plot", "done", "--x", "t_max"], "--x"),
    ],
    ids=["no-file", "bad-field", "workers", "max-chunks", "no-out", "other-sweep", "plot-no-dir",
         "plot-empty", "plot-x"],
)  # fmt: skip
def test_bad_sweep_arguments_exit_two_with_one_line(tmp_path, args, named, capsys, monkeypatch):
    (tmp_path / "cli.toml").write_text(SWEEP)
    (tmp_path / "bad.toml").write_text(BAD_SWEEP)
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "sweep.json").write_text('{"name": "something else"}')
    (tmp_path / "empty").mkdir()
    header = "chunk,key,config,first_seed,last_seed,runs,first_run,file\n"
    (tmp_path / "empty" / "manifest.csv").write_text(header)
    (tmp_path / "done").mkdir()
    (tmp_path / "done" / "manifest.csv").write_text(header)
    (tmp_path / "done" / "results.csv").write_text(
        "env,leader,follower,sensor_noise,success\nopen,it2,it2,0.0,True\n"
    )
    monkeypatch.chdir(tmp_path)
    code, stdout, err = _main(capsys, *args)  # in process: any exception would fail the test
    assert code == 2, stdout + err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and named in lines[0], err
    assert not (tmp_path / "o").exists()
    assert [p.name for p in (tmp_path / "other").iterdir()] == ["sweep.json"]


def test_a_resume_after_a_world_file_changed_is_refused_naming_the_file(tmp_path, capsys):
    world = tmp_path / "w.toml"
    world.write_text((Path(__file__).resolve().parents[1] / "data" / "environments"
                      / "open.toml").read_text())  # fmt: skip
    config = tmp_path / "s.toml"
    config.write_text(SWEEP.replace('env = "open"', f'env = "{world}"'))
    out = tmp_path / "out"
    code, _, err = _main(capsys, "sweep", config, "--out", out, "--max-chunks", "1",
                         "--workers", "1", "--no-progress")  # fmt: skip
    assert code == 0, err
    before = _files(out)
    world.write_text(world.read_text().replace("x = 420", "x = 405"))  # the target moves 15 px
    code, _, err = _main(capsys, "sweep", config, "--out", out, "--workers", "1",
                         "--no-progress")  # fmt: skip
    line = err.strip()
    assert code == 2 and len(line.splitlines()) == 1, line
    assert f"the content of world file {world}" in line and "--out" in line, line
    assert _files(out) == before  # nothing mixed in


def test_chunk_keys_cover_the_content_of_the_inputs(tmp_path):
    world = tmp_path / "w.toml"
    text = (
        Path(__file__).resolve().parents[1] / "data" / "environments" / "open.toml"
    ).read_text()
    world.write_text(text)
    config = tmp_path / "s.toml"
    config.write_text(SWEEP.replace('env = "open"', f'env = "{world}"'))
    keys = [c.key for c in load_sweep(config).chunks()]
    world.write_text(text.replace("x = 420", "x = 405"))
    assert not set(keys) & {c.key for c in load_sweep(config).chunks()}
    world.write_text(text)
    assert [c.key for c in load_sweep(config).chunks()] == keys


def test_a_sweep_whose_formation_does_not_fit_its_world_is_refused_before_any_run(
        tmp_path, capsys):  # fmt: skip
    config = tmp_path / "s.toml"
    config.write_text(SWEEP.replace('follower = "it2"', 'follower = "it2"\nn_followers = 2'))
    out = tmp_path / "out"
    code, _, err = _main(capsys, "sweep", config, "--out", out, "--workers", "1",
                         "--no-progress")  # fmt: skip
    line = err.strip()
    assert code == 2 and len(line.splitlines()) == 1 and "Traceback" not in err, err
    assert "configuration 1 (open)" in line and "`start_poses`" in line, line
    assert not out.exists()  # nothing was prepared or run


def test_a_damaged_chunk_is_run_again_and_a_damaged_results_file_rebuilt(sweep_file, tmp_path,
                                                                         capsys):  # fmt: skip
    out = tmp_path / "out"
    args = ("sweep", sweep_file, "--out", out, "--workers", "1", "--no-progress")
    assert _main(capsys, *args)[0] == 0
    reference = _files(out)
    chunk = sorted((out / "chunks").glob("*.csv"))[1]
    chunk.write_text(chunk.read_text()[:40])  # truncated after it was written
    code, stdout, _ = _main(capsys, *args)
    assert code == 0 and "1 ran now" in stdout, stdout
    assert _files(out) == reference
    results = out / "results.csv"
    results.write_bytes(results.read_bytes()[:300])
    code, _, err = _main(capsys, "plot", out)
    line = err.strip()
    assert code == 2 and len(line.splitlines()) == 1 and "results.csv" in line, err
    code, stdout, _ = _main(capsys, *args)
    assert code == 0 and "0 ran now" in stdout
    assert _files(out) == reference
