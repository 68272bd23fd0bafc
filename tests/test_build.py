"""The build fails loudly: a notebook cell that raises breaks both `make book` and nbval.

These tests build a two-page throwaway book with the Jupyter Book flags the Makefile uses, once
with a notebook that runs and once with one that raises, and run nbval on the same notebooks.
The passing case shows the harness itself works, so the failing case can only fail for the
reason under test.
"""

import re
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest

pytestmark = pytest.mark.slow


def _makefile_jb_flags(root: Path) -> list[str]:
    text = (root / "Makefile").read_text()
    match = re.search(r"^JB_FLAGS\s*:=\s*(.+)$", text, flags=re.MULTILINE)
    assert match, "Makefile defines no JB_FLAGS"
    return match.group(1).split()


def _write_notebook(path: Path, source: str) -> None:
    nb = nbformat.v4.new_notebook()
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3"}
    nb.cells = [nbformat.v4.new_markdown_cell("# Page"), nbformat.v4.new_code_cell(source)]
    nbformat.write(nb, path)


def _tiny_book(tmp_path: Path, source: str) -> Path:
    book = tmp_path / "book"
    book.mkdir()
    (book / "_config.yml").write_text(
        "title: t\nexecute:\n  execute_notebooks: force\n  allow_errors: false\n"
    )
    (book / "_toc.yml").write_text("format: jb-book\nroot: intro\nchapters:\n  - file: page\n")
    (book / "intro.md").write_text("# Intro\n")
    _write_notebook(book / "page.ipynb", source)
    return book


def _jupyter_book(book: Path, flags: list[str]) -> subprocess.CompletedProcess:
    exe = Path(sys.executable).with_name("jupyter-book")
    return subprocess.run(
        [str(exe), "build", str(book), *flags], capture_output=True, text=True, timeout=600
    )


def _nbval(notebook: Path) -> subprocess.CompletedProcess:
    ini = notebook.parent / "pytest.ini"
    ini.write_text("[pytest]\n")
    return subprocess.run(
        [sys.executable, "-m", "pytest", "-c", str(ini), "-p", "no:cacheprovider",
         "--nbval-lax", "--nbval-current-env", str(notebook)],
        capture_output=True, text=True, timeout=600, cwd=notebook.parent,
    )  # fmt: skip


@pytest.mark.parametrize(
    ("source", "should_pass"),
    [("print(1 + 1)", True), ("raise RuntimeError('deliberate failure')", False)],
    ids=["passing-cell", "failing-cell"],
)
def test_book_build_exit_status_follows_cells(tmp_path, repo_root, source, should_pass):
    book = _tiny_book(tmp_path, source)
    result = _jupyter_book(book, _makefile_jb_flags(repo_root))
    log = result.stdout + result.stderr
    assert (result.returncode == 0) == should_pass, log[-3000:]
    if not should_pass:
        assert "deliberate failure" in log or "page.ipynb" in log


@pytest.mark.parametrize(
    ("source", "should_pass"),
    [("print(1 + 1)", True), ("raise RuntimeError('deliberate failure')", False)],
    ids=["passing-cell", "failing-cell"],
)
def test_nbval_exit_status_follows_cells(tmp_path, source, should_pass):
    notebook = tmp_path / "page.ipynb"
    _write_notebook(notebook, source)
    result = _nbval(notebook)
    assert (result.returncode == 0) == should_pass, (result.stdout + result.stderr)[-3000:]
    if not should_pass:
        assert "deliberate failure" in result.stdout
