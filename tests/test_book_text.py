"""The book says only what its data show: checks on the book's prose and the package's words.

- The paper prints no width for its footprints of uncertainty; ours (one robot radius, errata F2)
  must never be called the paper's.
- Every finding the introduction states is anchored to a line a chapter prints: an HTML comment
  ``<!-- printed: notebooks/NAME.ipynb | text -->`` after the finding, whose text must appear in
  that notebook's committed outputs. A finding whose data changed no longer finds its line.
- Two chapters that describe the same run quote the same printed table.
- Success has two names, ``arrived`` (collisions allowed) and ``arrived_clean``; every verdict
  says which it uses.
"""

import json
import pathlib
import re

import numpy as np
import pandas as pd
import pytest

from formation.studies import robustness

ROOT = pathlib.Path(__file__).resolve().parents[1]
ANCHOR = re.compile(r"<!--\s*printed:\s*(\S+?\.ipynb)\s*\|\s*(.+?)\s*-->", re.S)
PAPERS_WIDTH = re.compile(
    r"paper'?s\s+(own\s+)?(fou\s+|footprint\s+(of\s+uncertainty\s+)?)?width"
    r"|[×x]\s+the\s+paper'?s\b|the\s+paper'?s\s+(fou|footprints?)\b",
    re.I,
)


def _notebook(path):
    return json.loads((ROOT / path).read_text())


def _outputs(nb):
    """The text a notebook's committed code cells printed, whitespace collapsed."""
    parts = []
    for cell in nb["cells"]:
        for out in cell.get("outputs", []):
            if "text" in out:
                parts.append("".join(out["text"]))
            for key in ("text/plain", "text/html"):
                if key in out.get("data", {}):
                    parts.append("".join(out["data"][key]))
    return " ".join(" ".join(parts).split())


def _texts():
    """(where, text) of every prose the reader meets: book pages, notebook markdown, README,
    data files, and the package's source (docstrings and messages)."""
    for path in sorted((ROOT / "book").glob("*.md")):
        yield path.name, path.read_text()
    yield "README.md", (ROOT / "README.md").read_text()
    for path in sorted((ROOT / "notebooks").glob("*.ipynb")):
        for i, cell in enumerate(_notebook(path)["cells"]):
            yield f"{path.name} cell {i}", "".join(cell["source"])
    for path in sorted((ROOT / "data").rglob("*.toml")):
        yield str(path.relative_to(ROOT)), path.read_text()
    for path in sorted((ROOT / "formation").rglob("*.py")):
        yield str(path.relative_to(ROOT)), path.read_text()


def test_our_fou_width_is_never_called_the_papers():
    found = [f"{where}: {m.group(0)!r}" for where, text in _texts()
             for m in PAPERS_WIDTH.finditer(text)]  # fmt: skip
    assert not found, "the paper prints no FOU width (errata F2):\n" + "\n".join(found)


@pytest.mark.parametrize("text", ["up to the paper's width", "FOU width (× the paper's)",
                                  "the paper's FOU of 17.5 px"])  # fmt: skip
def test_the_width_check_can_fail(text):
    assert PAPERS_WIDTH.search(text)


def _findings(intro):
    """The bullets of the introduction's "What we found" section."""
    section = intro.split("## What we found", 1)[1].split("\n", 1)[1].split("\n## ", 1)[0]
    bullets = re.split(r"\n- ", "\n" + section.strip())[1:]  # the text before the first: none
    return [b.strip() for b in bullets if b.strip()]


def test_every_finding_of_the_introduction_is_printed_by_a_chapter():
    intro = (ROOT / "book" / "intro.md").read_text()
    findings = _findings(intro)
    assert len(findings) >= 4
    missing, absent = [], []
    for bullet in findings:
        anchors = ANCHOR.findall(bullet)
        if not anchors:
            missing.append(bullet[:80])
        for path, text in anchors:
            if " ".join(text.split()) not in _outputs(_notebook(path)):
                absent.append(f"{path}: {text!r}")
    assert not missing, "findings without a printed line behind them:\n" + "\n".join(missing)
    assert not absent, "anchored lines that the chapters no longer print:\n" + "\n".join(absent)


def test_an_anchor_to_a_line_nobody_prints_is_caught():
    bullet = "x <!-- printed: notebooks/08_robustness.ipynb | nothing measurable changes -->"
    ((path, text),) = ANCHOR.findall(bullet)
    assert " ".join(text.split()) not in _outputs(_notebook(path))


def _printed_after(nb, heading):
    """The output of the first code cell whose source starts with ``heading`` in a comment or
    print, as text."""
    for cell in nb["cells"]:
        if cell["cell_type"] == "code" and heading in "".join(cell["source"]):
            return "".join("".join(o.get("text", "")) for o in cell.get("outputs", []))
    raise AssertionError(f"no cell prints {heading!r}")


def test_chapters_4_and_5_quote_the_same_readings_of_the_same_run():
    # Both describe the IT2 leader's chatter before its crash among six obstacles; both must
    # print the same window of the same run (they once quoted 8-113 px and 20-130 px).
    window = "30.0-36.7 s"

    def table(path):  # the six lines of the table printed under the window's heading
        lines = _printed_after(_notebook(path), window).splitlines()
        at = next(i for i, line in enumerate(lines) if window in line)
        return [" ".join(line.split()) for line in lines[at + 1 : at + 8]]

    four, five = table("notebooks/04_trajectories.ipynb"), table("notebooks/05_fuzzy_vs_pid.ipynb")
    assert len(four) == 7 and four == five


def _grid(pairs, n=40):
    rng = np.random.default_rng(0)
    rows = []
    for pair in pairs:
        for level in (0.0, 20.0):
            for seed in range(n):
                arrived = bool(rng.random() < 0.5)
                rows.append({"pair": pair, "env": "open", "sensor_noise": level,
                             "sensor_dropout": 0.0, "actuator_noise": 0.0, "fou_scale": 1.0,
                             "seed": seed, "arrived": arrived, "leader_failed": True,
                             "omega_rate_rms_rad_s2": rng.uniform(1, 9)})  # fmt: skip
    return pd.DataFrame(rows)


def test_every_verdict_says_what_success_means():
    t = _grid(["it2/it2", "t1-8/t1-8", "t1-27/t1-27", "pid/pid"])
    rows = [robustness.check_noise_tolerance(t), robustness.check_non_inferiority(t),
            robustness.check_completes_after_failure(t, pair="it2/it2")]  # fmt: skip
    for row in rows:
        assert "arrived, collisions allowed" in row["test"], row["test"]


def test_no_summary_has_a_column_called_success():
    from formation.studies.scenario import SUMMARY_COLUMNS

    assert "success" not in SUMMARY_COLUMNS
    assert {"arrived", "arrived_clean"} <= set(SUMMARY_COLUMNS)
