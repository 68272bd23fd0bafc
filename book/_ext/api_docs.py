"""Sphinx extension: the package's numpy docstrings, read by autodoc and napoleon, as the API
pages (``book/api/``) need them.

Four things, each where napoleon and autodoc alone would break the nitpicky build or the page:

- *References through the public names.* The rooms re-export their modules' names
  (``formation.sim.SimResult`` is ``formation.sim.result.SimResult``) and the docstrings name
  objects either way, or by a name their module imports. A reference that Sphinx cannot
  resolve is looked up by importing it: it resolves to where its object is documented.
- *Numbered references.* A docstring numbers its references ``[1]``, ``[2]``... as footnotes,
  and a function cites its module's by their numbers. In a MyST page's ``{eval-rst}`` block
  footnotes do not link (and MyST warns about each), and a page documents several
  docstrings with a "1" each. Each docstring's become citations with labels of their own,
  shown by their numbers.
- *Summaries.* autosummary ends a summary at the first full stop, "Eq." and "Fig." included.
- *Data and attribute docstrings are prose.* napoleon reads a first line such as
  "Simulation scale: 1 cm ..." as the type "Simulation scale"; those docstrings are left as
  written.
"""

import importlib
import inspect
import re
import sys

from docutils import nodes
from sphinx import addnodes
from sphinx.ext import autosummary
from sphinx.transforms import SphinxTransform

#: Abbreviations the docstrings use in their first sentence ("... of Eq. 16.").
ABBREVIATIONS = ("Eq.", "Fig.")

#: What autodoc calls the docstrings napoleon would read a type from.
PROSE = ("attribute", "data", "property")

_DEFINITION = re.compile(r"^(\s*\.\. )\[(\d+)\]")
_CITATION = re.compile(r"\[(\d+)\]_")
_LABEL = re.compile(r"formation(?:-[A-Za-z0-9]+)*-ref(\d+)")


def _defined(lines):
    return {m.group(2) for line in lines if (m := _DEFINITION.match(line))}


def _label(name, number):
    return re.sub(r"[^A-Za-z0-9]+", "-", name).strip("-") + f"-ref{number}"


def _module_of(name):
    parts = name.split(".")
    return next(
        (m for i in range(len(parts) - 1, 0, -1) if (m := ".".join(parts[:i])) in sys.modules),
        None,
    )


def _unique_references(app, what, name, obj, options, lines):
    """Number ``[1]``, ``[2]``... of a docstring become citations of its own; a number it
    cites and does not define is its module's."""
    own = _defined(lines)
    module = None if what == "module" else _module_of(name)
    theirs = (
        _defined((inspect.getdoc(sys.modules[module]) or "").splitlines()) if module else set()
    )

    def cite(m):
        number = m.group(1)
        if number in own:
            return f"[{_label(name, number)}]_"
        if number in theirs:
            return f"[{_label(module, number)}]_"
        return m.group(0)

    for i, line in enumerate(lines):
        line = _DEFINITION.sub(lambda m: f"{m.group(1)}[{_label(name, m.group(2))}]", line)
        lines[i] = _CITATION.sub(cite, line)


class ShowNumbers(SphinxTransform):
    """Show those citations by their numbers, not their labels (after Sphinx has read them)."""

    default_priority = 620  # sphinx.domains.citation's transforms are 619

    def apply(self, **kwargs):
        cited = {
            ref["reftarget"]
            for ref in self.document.findall(addnodes.pending_xref)
            if ref.get("refdomain") == "citation"
        }
        citations = self.env.get_domain("citation").citations
        for citation in self.document.findall(nodes.citation):
            label = citation[0]
            if m := _LABEL.fullmatch(label.astext()):
                if label.astext() not in cited:  # listed only: Sphinx would warn "not referenced"
                    citations.pop(label.astext(), None)
                label[:] = [nodes.Text(m.group(1))]
        for ref in self.document.findall(addnodes.pending_xref):
            if ref.get("refdomain") == "citation" and (m := _LABEL.fullmatch(ref["reftarget"])):
                ref[:] = [nodes.inline("", f"[{m.group(1)}]")]


_as_written: dict[tuple[str, str], list[str]] = {}


def _keep_prose(app, what, name, obj, options, lines):
    if what in PROSE:
        _as_written[what, name] = list(lines)


def _restore_prose(app, what, name, obj, options, lines):
    if what in PROSE and (what, name) in _as_written:
        lines[:] = _as_written.pop((what, name))


def _lookup(dotted):
    """Split ``dotted`` at its longest importable module: (module name, the object its next
    part names there, the parts after that); None if no prefix is a module."""
    parts = dotted.split(".")
    for i in range(len(parts) - 1, 0, -1):
        try:
            module = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        return module.__name__, getattr(module, parts[i], None), parts[i + 1 :]
    return None


def _home(env, dotted):
    """The documented name of the object ``dotted`` names (its attribute, for a longer name),
    or None."""
    found = _lookup(dotted)
    if found is None or found[1] is None:
        return None
    _, obj, rest = found
    if inspect.ismodule(obj):
        where = obj.__name__
    elif hasattr(obj, "__module__") and hasattr(obj, "__qualname__"):
        where = f"{obj.__module__}.{obj.__qualname__}"
    else:  # a value: the documented name that holds this very object
        name = dotted.split(".")[-1 - len(rest)]
        where = None
        for documented in env.get_domain("py").objects:
            if documented.rpartition(".")[2] == name:
                module, value, _ = _lookup(documented) or (None, None, None)
                if module is not None and value is obj:
                    where = documented
                    break
        if where is None:
            return None
    return ".".join([where, *rest])


def _resolve_elsewhere(app, env, node, contnode):
    if node.get("refdomain") != "py":
        return None
    target = node["reftarget"]
    scope = node.get("py:module")
    if not target.startswith("formation."):
        if not scope or not scope.startswith("formation."):
            return None
        target = f"{scope}.{target}"
    home = _home(env, target)
    if home is None or home == target:
        return None
    return env.get_domain("py").resolve_xref(
        env, node["refdoc"], app.builder, node["reftype"], home, node, contnode
    )


def setup(app):
    # autosummary's tables end a summary at its first full stop but after these.
    autosummary.WELL_KNOWN_ABBREVIATIONS = (*autosummary.WELL_KNOWN_ABBREVIATIONS, *ABBREVIATIONS)
    app.setup_extension("sphinx.ext.autodoc")
    app.setup_extension("sphinx.ext.napoleon")  # its docstring handler runs at priority 500
    app.connect("autodoc-process-docstring", _keep_prose, priority=400)
    app.connect("autodoc-process-docstring", _restore_prose, priority=600)
    app.connect("autodoc-process-docstring", _unique_references, priority=700)
    app.add_transform(ShowNumbers)
    app.connect("missing-reference", _resolve_elsewhere)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
