"""Tests of the studies' writers: a file or a folder is the old one or the new one, never a mix."""

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from formation.studies import _execution
from formation.studies._execution import write_atomically, write_folder_atomically


def _files(folder):
    return {p.name: p.read_text() for p in sorted(folder.iterdir())}


@pytest.mark.parametrize("swap", [True, False], ids=["renameat2", "two-renames"])
def test_a_folder_is_replaced_as_a_whole(tmp_path, monkeypatch, swap):
    if not swap:
        monkeypatch.setattr(_execution, "_exchange", lambda a, b: False)
    out = tmp_path / "run"
    write_folder_atomically(out, {"a.csv": "old a", "b.csv": "old b"})
    write_folder_atomically(out, {"a.csv": "new a", "c.json": "new c"})
    assert _files(out) == {"a.csv": "new a", "c.json": "new c"}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]  # nothing left aside
    assert all((out / n).stat().st_mode & 0o777 == 0o644 for n in ("a.csv", "c.json"))


def test_a_failed_write_keeps_the_old_folder_and_leaves_nothing(tmp_path):
    out = tmp_path / "run"
    write_folder_atomically(out, {"a.csv": "old"})
    with pytest.raises(TypeError):
        write_folder_atomically(out, {"a.csv": "new", "b.csv": 3.5})  # not text or bytes
    assert _files(out) == {"a.csv": "old"}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


@pytest.mark.parametrize("name", ["", ".", "..", "sub/a.csv"])
def test_file_names_must_be_plain(tmp_path, name):
    with pytest.raises(ValueError, match="`files`"):
        write_folder_atomically(tmp_path / "run", {name: "x"})
    assert not (tmp_path / "run").exists()


def test_a_file_is_not_replaced_by_a_folder(tmp_path):
    (tmp_path / "run").write_text("mine")
    with pytest.raises(NotADirectoryError):
        write_folder_atomically(tmp_path / "run", {"a.csv": "x"})
    assert (tmp_path / "run").read_text() == "mine"


def test_write_atomically_keeps_the_old_file_on_failure(tmp_path):
    path = tmp_path / "a.csv"
    write_atomically(path, "old")
    with pytest.raises(TypeError):
        write_atomically(path, 3.5)
    assert path.read_text() == "old" and sorted(p.name for p in tmp_path.iterdir()) == ["a.csv"]


@pytest.mark.slow
@pytest.mark.parametrize("swap", [True, False], ids=["renameat2", "two-renames"])
def test_sigkill_at_any_moment_leaves_an_old_or_a_new_folder(tmp_path, swap):
    # A process rewrites a folder of 20 files again and again, alternating two contents; it
    # is killed (SIGKILL) at 40 moments. Each time the folder holds all of one content.
    script = textwrap.dedent(f"""
        import sys
        from formation.studies import _execution
        if not {swap}:
            _execution._exchange = lambda a, b: False
        out = sys.argv[1]
        contents = [{{f"f{{i}}.csv": tag * 2000 for i in range(20)}} for tag in "AB"]
        _execution.write_folder_atomically(out, contents[0])
        print("ready", flush=True)
        k = 0
        while True:
            k += 1
            _execution.write_folder_atomically(out, contents[k % 2])
    """)
    out = tmp_path / "run"
    delays = [0.0005 * k for k in range(40)]
    for delay in delays:
        proc = subprocess.Popen([sys.executable, "-c", script, str(out)], stdout=subprocess.PIPE,
                                text=True)  # fmt: skip
        assert proc.stdout.readline().strip() == "ready"
        time.sleep(delay)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        proc.stdout.close()
        if out.exists():
            tags = {text[0] for text in _files(out).values()}
            assert len(_files(out)) == 20 and len(tags) == 1, tags
        else:  # only between the two renames of the fallback; the old folder is aside
            assert not swap
            aside = [p for p in tmp_path.iterdir() if p.name.endswith(".old.tmp")]
            assert len(aside) == 1 and len(_files(aside[0])) == 20
            os.rename(aside[0], out)
        for leftover in tmp_path.glob(".run.*.tmp"):  # a half-written temporary: ignore it
            _execution.shutil.rmtree(leftover)
