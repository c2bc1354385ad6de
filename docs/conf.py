"""Sphinx configuration of the qigraph documentation.

Build with ``python -m sphinx -W --keep-going -b html docs docs/_build/html``;
``tests/test_docs.py`` does exactly this.
"""

import importlib
import os
import sys

from docutils import nodes
from docutils.parsers.rst import Directive
from docutils.statemachine import StringList

sys.path.insert(0, os.path.abspath(".."))

import qigraph  # noqa: E402

project = "qigraph"
author = "the qigraph developers"
copyright = "the qigraph developers"
version = release = qigraph.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "numpydoc",
]

root_doc = "index"
exclude_patterns = ["_build"]

# autodoc: members in source order, type hints in the signatures.
autodoc_member_order = "bysource"
autodoc_typehints = "signature"

# numpydoc: the API page lists members itself; per-class autosummary tables would
# document every method twice.
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False

html_theme = "alabaster"
html_theme_options = {"description": "Quadratic invariance of information structures"}

# -- one public name, one entry ---------------------------------------------------------
# The names of ``qigraph.__all__`` are documented once, as ``qigraph.NAME`` (api.rst).
# Two small hooks make that work:
#
# * a constant re-exported by ``qigraph`` has its doc comment in the module that defines
#   it, so autodoc, looking in ``qigraph/__init__.py``, would fall back to the docstring
#   of its type ("Built-in immutable sequence"); ``_constant_docstring`` fetches the
#   comment from the defining module instead;
# * docstrings refer to ``qigraph.classes.communication_diameter`` or, inside
#   ``qigraph.qi``, to ``check``; ``_public_reference`` resolves such a reference to
#   the documented ``qigraph.NAME``.

SUBMODULES = ("binary", "plant", "structure", "classes", "qi", "graph", "io", "report",
              "errors", "rational")


def _constant_docstring(app, what, name, obj, options, lines):
    module, _, attr = name.rpartition(".")
    if what != "data" or module != "qigraph" or attr not in qigraph.__all__:
        return
    from sphinx.pycode import ModuleAnalyzer

    for sub in SUBMODULES:
        docs = ModuleAnalyzer.for_module(f"qigraph.{sub}").find_attr_docs()
        if ("", attr) in docs:
            lines[:] = list(docs[("", attr)])
            return


def _public_reference(app, env, node, contnode):
    if node.get("refdomain") != "py":
        return None
    parts = node["reftarget"].lstrip(".~").split(".")
    if parts[0] == "qigraph" and len(parts) > 2 and parts[1] in SUBMODULES:
        parts = parts[2:]  # qigraph.classes.sensing -> sensing
    elif parts[0] == "qigraph":
        return None
    if parts[0] not in qigraph.__all__:
        return None
    target = ".".join(["qigraph", *parts])
    return env.get_domain("py").resolve_xref(env, node["refdoc"], app.builder,
                                              node["reftype"], target, node, contnode)


def class_table_lines() -> list[str]:
    """The table of the registered structure classes, as reST, from the registry itself
    (:mod:`qigraph.classes.registry`): type, fields, S_{k,j}, reduced test."""
    from qigraph.classes import classes

    lines = [".. list-table::", "   :header-rows: 1", "   :widths: 18 38 30 14", "",
             "   * - ``type``", "     - fields", r"     - :math:`S_{k,j}`, :math:`j \le k`",
             "     - reduced test"]
    for name, spec in classes().items():
        fields = "; ".join(f.doc or f"``{f.name}``" for f in spec.fields or ()) or \
            "any keys, passed to the builder"
        lines += [f"   * - ``{name}``", f"     - {fields}", f"     - {spec.summary or '-'}",
                  f"     - {spec.test_name or 'none'}"]
    return lines


class ClassesTable(Directive):
    """``.. qigraph-classes-table::``: the registered structure classes."""

    def run(self):
        node = nodes.container()
        self.state.nested_parse(StringList(class_table_lines(), source="qigraph.classes"),
                                self.content_offset, node)
        return node.children


def setup(app):
    app.add_directive("qigraph-classes-table", ClassesTable)
    for sub in SUBMODULES:
        importlib.import_module(f"qigraph.{sub}")
    app.connect("autodoc-process-docstring", _constant_docstring)
    app.connect("missing-reference", _public_reference)
