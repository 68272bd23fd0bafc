"""Sphinx extension: keep the built book free of CDN references.

Jupyter Book 1 always loads sphinx-thebe, which writes the unpkg.com address of thebe into
every page even when no launch button uses it. This extension drops that script, and after
the build scans every HTML page for addresses of script or style hosts (CDNs). Each one it
finds is logged as a warning, which the Makefile's ``-W`` turns into a failed build.
"""

import re
from pathlib import Path

from sphinx.util import logging

logger = logging.getLogger(__name__)

#: Hosts that serve scripts, styles or fonts: none may appear in the built HTML.
CDN_PATTERN = re.compile(
    r"https?://[^\"'\s)]*(cdn\.|unpkg\.com|jsdelivr|googleapis|cdnjs|mathjax\.org)[^\"'\s)]*",
    re.IGNORECASE,
)


def _drop_cdn_scripts(app, pagename, templatename, context, doctree):
    scripts = context.get("script_files")
    if not scripts:
        return
    kept = []
    for script in scripts:
        body = getattr(script, "attributes", {}).get("body", "") or ""
        name = str(script)
        if "unpkg.com" in body or "sphinx-thebe" in name or CDN_PATTERN.search(name):
            continue
        kept.append(script)
    context["script_files"] = kept


def _check_no_cdn(app, exception):
    if exception is not None or app.builder.format != "html":
        return
    for page in sorted(Path(app.outdir).rglob("*.html")):
        for match in CDN_PATTERN.finditer(page.read_text(encoding="utf-8", errors="replace")):
            logger.warning("%s references a CDN: %s", page.relative_to(app.outdir), match.group(0))


def setup(app):
    app.connect("html-page-context", _drop_cdn_scripts, priority=900)
    app.connect("build-finished", _check_no_cdn)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
