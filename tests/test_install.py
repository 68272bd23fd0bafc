"""The package outside a checkout: declared dependencies, the wheel, and the README's examples.

The wheel test builds the wheel from a copy of the sources, installs it into a new virtual
environment in a temporary folder (its dependencies come from this environment through a
``.pth`` line, so no network is needed, and this environment's editable install is not
activated there) and runs, from a folder that is not the checkout, the command line and the
README's Python examples. The README test runs the README's commands as printed, in a fresh
folder beside a link to the checkout's ``data/``.
"""

import ast
import os
import re
import shutil
import subprocess
import sys
import sysconfig
import tomllib
import zipfile
from importlib import metadata
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
#: The data folders that stay in the checkout (stored grids and the world benchmark's runs,
#: which only the book reads).
STAYS = ("robustness", "benchmark")
#: The first line of a README Python example that needs a checkout (the wheel test skips it).
CHECKOUT_ONLY = "# needs a checkout"
#: How the README runs the command line, and the same for an installed package.
CLI = ".venv/bin/python -m formation"


def readme_blocks(kind: str) -> list[str]:
    """The README's fenced code blocks of one kind (``python``, ``console``), in order."""
    return re.findall(rf"^```{kind}\n(.*?)^```", README.read_text(), flags=re.M | re.S)


def readme_commands() -> list[str]:
    """The README's ``python -m formation`` commands, continuation lines joined."""
    commands = []
    for block in readme_blocks("console"):
        for line in block.replace("\\\n", " ").splitlines():
            line = re.sub(r"\s+#.*$", "", line).strip()  # a comment after the command
            if line.startswith(CLI):
                commands.append(" ".join(line.split()))
    return commands


def _requirement_names(specs) -> set[str]:
    return {re.split(r"[<>=!~\[ ;]", s, maxsplit=1)[0].lower().replace("_", "-") for s in specs}


def _imports(tree) -> tuple[set[str], set[str]]:
    """Top-level module names imported at module level, and inside functions."""
    top, inner = set(), set()

    def visit(node, in_function):
        for child in ast.iter_child_nodes(node):
            names = []
            if isinstance(child, ast.Import):
                names = [a.name for a in child.names]
            elif isinstance(child, ast.ImportFrom) and child.level == 0 and child.module:
                names = [child.module]
            (inner if in_function else top).update(n.split(".")[0] for n in names)
            visit(child, in_function or isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef))

    visit(tree, False)
    return top, inner


def test_every_runtime_import_is_a_declared_dependency():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    required = _requirement_names(project["dependencies"])
    optional = set().union(*map(_requirement_names, project["optional-dependencies"].values()))
    distributions = metadata.packages_distributions()
    stdlib = sys.stdlib_module_names
    missing = []
    for path in sorted((ROOT / "formation").rglob("*.py")):
        top, inner = _imports(ast.parse(path.read_text()))
        checks = ((top, required, "dependencies"), (inner - top, required | optional, "extras"))
        for names, declared, what in checks:
            for name in sorted(names - stdlib - {"formation"}):
                dists = {d.lower().replace("_", "-") for d in distributions.get(name, [name])}
                if not dists & declared:
                    missing.append(f"{path.relative_to(ROOT)}: {name} ({what})")
    assert not missing, "imports that pyproject.toml does not declare:\n" + "\n".join(missing)


def test_the_import_scan_sees_a_module_level_and_a_lazy_import():
    top, inner = _imports(ast.parse("import numba\nfrom a.b import c\ndef f():\n import skfuzzy"))
    assert (top, inner) == ({"numba", "a"}, {"skfuzzy"})


def test_the_readme_commands_are_found():
    commands = readme_commands()
    assert len(commands) >= 2 and all(c.startswith(CLI + " ") for c in commands)
    assert any(" run " in c for c in commands)


def _run(args, *, cwd, env=None, timeout=900):
    done = subprocess.run(args, cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=timeout, check=False)  # fmt: skip
    assert done.returncode == 0, (
        f"{args} exited {done.returncode}\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}"
    )
    return done.stdout


def _clean_env(**extra) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "FORMATION_DATA")}
    return {**env, "MPLBACKEND": "Agg", **extra}


def _readme_script(*, wheel: bool) -> str:
    blocks = [b for b in readme_blocks("python") if not (wheel and b.startswith(CHECKOUT_ONLY))]
    return "\n".join(blocks) + '\nprint("README examples: done")\n'


@pytest.mark.slow
def test_readme_commands_and_examples_run_as_printed(tmp_path):
    """Every ``python -m formation`` command and every Python example of the README."""
    (tmp_path / "data").symlink_to(ROOT / "data")
    env = _clean_env()
    for command in readme_commands():
        args = [sys.executable, "-m", "formation", *command[len(CLI) :].split()]
        _run(args, cwd=tmp_path, env=env)
    (tmp_path / "examples.py").write_text(_readme_script(wheel=False))
    out = _run([sys.executable, "examples.py"], cwd=tmp_path, env=env)
    assert out.rstrip().endswith("README examples: done")


@pytest.fixture(scope="module")
def installed_wheel(tmp_path_factory):
    """A new virtual environment outside the checkout with the package's wheel installed."""
    tmp = tmp_path_factory.mktemp("wheel")
    src = tmp / "src"
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", *STAYS)
    src.mkdir()
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy2(ROOT / name, src / name)
    shutil.copytree(ROOT / "data", src / "data", ignore=ignore)
    shutil.copytree(ROOT / "formation", src / "formation", symlinks=True, ignore=ignore)
    _run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "--no-build-isolation",
          "--wheel-dir", str(tmp / "dist"), str(src)], cwd=tmp)  # fmt: skip
    (wheel,) = (tmp / "dist").glob("formation-*.whl")
    venv = tmp / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", str(venv)], cwd=tmp)
    python = venv / "bin" / "python"
    _run([sys.executable, "-m", "pip", "--python", str(python), "install", "--quiet",
          "--no-deps", "--no-index", str(wheel)], cwd=tmp)  # fmt: skip
    # The dependencies: this environment's site-packages as plain path lines, appended to
    # sys.path after the new environment's own (its .pth files, the editable install's
    # finder among them, are not run).
    site = Path(_run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()"
                      "['purelib'])"], cwd=tmp).strip())  # fmt: skip
    paths = sorted({sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]})
    (site / "formation_test_dependencies.pth").write_text("\n".join(paths) + "\n")
    user = tmp / "user"
    user.mkdir()
    return {"wheel": wheel, "venv": venv, "python": python, "user": user, "site": site}


@pytest.mark.slow
def test_the_wheel_ships_the_package_data_and_nothing_of_the_checkout(installed_wheel):
    names = set(zipfile.ZipFile(installed_wheel["wheel"]).namelist())
    data = ROOT / "data"
    files = [p for p in data.rglob("*") if p.is_file() and p.parts[-2] not in STAYS]
    shipped = [f"formation/data/{p.relative_to(data).as_posix()}" for p in files]
    assert shipped and not set(shipped) - names
    assert not [n for n in names if n.startswith(("tests/", "notebooks/", "data/", "book/"))]
    assert not [n for n in names if n.startswith("formation/data/")
                and any(f"/{folder}/" in n for folder in STAYS)]  # fmt: skip
    modules = {f"formation/{p.relative_to(ROOT / 'formation').as_posix()}"
               for p in (ROOT / "formation").rglob("*.py")}  # fmt: skip
    assert not modules - names


@pytest.mark.slow
def test_the_installed_wheel_runs_the_cli_and_the_readme_examples(installed_wheel):
    python, user = str(installed_wheel["python"]), installed_wheel["user"]
    env = _clean_env()
    where = _run([python, "-c", "import formation; print(formation.__file__)"], cwd=user, env=env)
    assert Path(where.strip()).is_relative_to(installed_wheel["site"]), where
    script = str(installed_wheel["venv"] / "bin" / "formation")
    assert "run" in _run([script, "--help"], cwd=user, env=env)
    for command in readme_commands():
        if "data/" not in command:  # a checkout's study inputs are not the package's
            _run([script, *command[len(CLI) :].split()], cwd=user, env=env)
    # a user's own world file, by path
    own = user / "my-world.toml"
    own.write_bytes((ROOT / "data" / "environments" / "circle.toml").read_bytes())
    out = _run([script, "run", "--env", str(own), "--leader", "it2", "--follower", "it2",
                "--t-max", "10", "--out", str(user / "own")], cwd=user, env=env)  # fmt: skip
    assert "1 run(s)" in out and (user / "own" / "summary.csv").is_file()
    (user / "examples.py").write_text(_readme_script(wheel=True))
    out = _run([python, "examples.py"], cwd=user, env=env)
    assert out.rstrip().endswith("README examples: done")


@pytest.mark.slow
def test_the_installed_wheel_says_where_the_stored_grids_are(installed_wheel):
    code = ("from formation.studies.stored import stored_grids\n"
            "try:\n    stored_grids(['fail'])\nexcept FileNotFoundError as err:\n"
            "    print(err)\n")  # fmt: skip
    out = _run([str(installed_wheel["python"]), "-c", code], cwd=installed_wheel["user"],
               env=_clean_env())  # fmt: skip
    assert "checkout of the repository" in out
