"""The build fails loudly, and the book's API reference covers the package.

The first tests build a two-page throwaway book with the Jupyter Book flags the Makefile uses,
once with a notebook that runs and once with one that raises, and run nbval on the same
notebooks. The passing case shows the harness itself works, so the failing case can only fail
for the reason under test.

The others read the API pages (``book/api/*.md``) as text, without building them: every room
has its ``automodule``, every public name of a room stands in an ``autosummary`` table, and
no deprecated module and no private one is documented.
"""

import importlib
import inspect
import pkgutil
import re
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest

import formation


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


@pytest.mark.slow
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


@pytest.mark.slow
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


# --- the API reference ------------------------------------------------------------------------

_DIRECTIVE = re.compile(r"^\.\. (?:py:)?([a-z]+)::\s*(\S*)\s*$")


def _api_pages(root: Path) -> list[Path]:
    return sorted((root / "book" / "api").glob("*.md"))


def _read_api(root: Path) -> tuple[set[str], set[str]]:
    """The modules the API pages document (``automodule``) and the dotted names they list
    (``autosummary`` entries, relative to the current module, and ``py:data``)."""
    modules, listed = set(), set()
    for page in _api_pages(root):
        current, in_table = None, False
        for line in page.read_text().splitlines():
            match = _DIRECTIVE.match(line)
            if match:
                kind, argument = match.groups()
                in_table = kind == "autosummary"
                if kind in ("automodule", "currentmodule", "module"):
                    current = argument
                    if kind == "automodule":
                        modules.add(argument)
                elif kind == "data":
                    listed.add(f"{current}.{argument}")
            elif in_table and line.startswith("   ") and not line.strip().startswith(":"):
                name = line.strip().lstrip("~")
                listed.add(name if name.startswith("formation.") else f"{current}.{name}")
            elif in_table and line.strip() and not line.startswith(" "):
                in_table = False
    return modules, listed


def _rooms() -> set[str]:
    """Every module of the package but the private ones and the old names kept for a release."""
    names = {"formation"} | {
        m.name for m in pkgutil.walk_packages(formation.__path__, "formation.")
    }
    moved = {f"formation.{name}" for name in formation._MOVED}
    return {n for n in names - moved if not any(p.startswith("_") for p in n.split("."))}


def _public(module) -> list[str]:
    """A module's ``__all__``, or the public names it defines when it has none."""
    if hasattr(module, "__all__"):
        return list(module.__all__)
    return [
        name
        for name, value in vars(module).items()
        if not name.startswith("_")
        and not inspect.ismodule(value)
        and getattr(value, "__module__", module.__name__) == module.__name__
    ]


def _resolve(dotted: str):
    module, _, name = dotted.rpartition(".")
    return getattr(importlib.import_module(module), name)


def test_api_pages_are_in_the_toc(repo_root):
    toc = (repo_root / "book" / "_toc.yml").read_text()
    pages = _api_pages(repo_root)
    assert pages, "no API page in book/api/"
    missing = [p.name for p in pages if f"file: book/api/{p.stem}\n" not in toc]
    assert not missing, f"API pages not in book/_toc.yml (so not built): {missing}"


def test_every_room_has_an_api_page_and_nothing_else_does(repo_root):
    documented, _ = _read_api(repo_root)
    rooms = _rooms()
    assert rooms - documented == set(), "rooms without an automodule on an API page"
    assert documented - rooms == set(), "documented modules that are private, moved or unknown"


def test_no_deprecated_or_private_module_is_named_on_an_api_page(repo_root):
    old = "|".join(sorted(formation._MOVED))
    named = re.compile(rf"\bformation\.(?:(?:{old})\b|(?:\w+\.)*_(?!_))")
    for page in _api_pages(repo_root):
        for line in page.read_text().splitlines():
            if _DIRECTIVE.match(line) or line.startswith("   "):
                assert not named.search(line), f"{page.name}: {line.strip()}"


def test_every_public_name_stands_in_an_api_table(repo_root):
    documented, listed = _read_api(repo_root)
    objects = {id(_resolve(name)) for name in listed}
    for modname in sorted(documented):
        module = importlib.import_module(modname)
        is_package = hasattr(module, "__path__")
        for name in _public(module):
            if f"{modname}.{name}" in listed:
                continue
            value = getattr(module, name)
            # A package re-exports its modules' names: each must be listed where it is defined.
            if inspect.ismodule(value):
                assert value.__name__ in documented, f"{modname}.{name}: module not documented"
            else:
                assert is_package and id(value) in objects, f"{modname}.{name}: in no API table"
