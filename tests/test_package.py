"""Meta-tests: the package's public surface is documented and importable."""

import importlib
import inspect
import pkgutil
import subprocess
import sys

import pytest

import formation


def _public_modules():
    yield formation
    for info in pkgutil.walk_packages(formation.__path__, prefix="formation."):
        if info.name.split(".")[-1].startswith("_"):
            continue
        yield importlib.import_module(info.name)


def _public_callables():
    for module in _public_modules():
        for name, obj in vars(module).items():
            if name.startswith("_"):
                continue
            if not (inspect.isfunction(obj) or inspect.isclass(obj)):
                continue
            if getattr(obj, "__module__", None) != module.__name__:
                continue  # re-exported: checked where it is defined
            yield f"{module.__name__}.{name}", obj


@pytest.mark.parametrize("module", list(_public_modules()), ids=lambda m: m.__name__)
def test_module_has_docstring(module):
    assert inspect.getdoc(module), f"module {module.__name__} has no docstring"


@pytest.mark.parametrize(("name", "obj"), list(_public_callables()), ids=lambda v: str(v)[:60])
def test_public_callable_has_docstring(name, obj):
    doc = inspect.getdoc(obj)
    assert doc, f"{name} has no docstring"
    assert len(doc.splitlines()[0]) <= 99, f"{name}: the summary line is too long"


def test_all_names_exist():
    for name in formation.__all__:
        assert hasattr(formation, name), f"formation.__all__ lists {name!r}, which is missing"


def test_cli_version_exits_zero():
    result = subprocess.run(
        [sys.executable, "-m", "formation", "--version"], capture_output=True, text=True
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == f"formation {formation.__version__}"


def test_cli_unknown_argument_exits_two():
    result = subprocess.run(
        [sys.executable, "-m", "formation", "--no-such-option"], capture_output=True, text=True
    )
    assert result.returncode == 2
    assert "--no-such-option" in result.stderr
