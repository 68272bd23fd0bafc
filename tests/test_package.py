"""Meta-tests: the package's public surface is documented and importable."""

import importlib
import inspect
import pkgutil
import subprocess
import sys

import pytest

import formation
from formation import metrics


def _public_modules():
    yield formation
    for info in pkgutil.walk_packages(formation.__path__, prefix="formation."):
        if info.name.split(".")[-1].startswith("_"):
            continue
        if info.name.removeprefix("formation.") in formation._MOVED:
            continue  # old names kept for one release (they warn): tested below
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


@pytest.mark.parametrize("name", formation._MOVED)
def test_moved_rooms_keep_their_old_names_and_warn(name):
    # A room that moved keeps its old module for one release: every name of its __all__ is
    # there, and importing it says where the room went.
    import warnings

    sys.modules.pop(f"formation.{name}", None)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        module = importlib.import_module(f"formation.{name}")
    assert any(issubclass(w.category, DeprecationWarning) and "moved to" in str(w.message)
               for w in caught), name  # fmt: skip
    missing = [n for n in module.__all__ if not hasattr(module, n)]
    assert not missing, f"formation.{name} lacks {missing}"


@pytest.mark.parametrize("name", sorted(metrics._MOVED))
def test_moved_metrics_keep_their_old_names_and_warn(name):
    # Functions that left formation.metrics are still reachable there for one release, are the
    # very objects of their new room, and warn where they went.
    with pytest.warns(DeprecationWarning, match=metrics._MOVED[name].replace(".", r"\.")):
        old = getattr(metrics, name)
    assert old is getattr(importlib.import_module(metrics._MOVED[name]), name)


def test_metrics_unknown_name_is_an_attribute_error():
    with pytest.raises(AttributeError, match="no_such_metric"):
        metrics.no_such_metric  # noqa: B018
