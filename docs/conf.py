"""Sphinx configuration of the thesis_ctl documentation site.

Build (warnings are errors)::

    pip install -e ".[docs]"
    python -m sphinx -W -b html docs docs/_build/html

The API pages, the law-family pages and the list of optional guides are generated at build time
(:func:`_generate`) from the package itself — its public modules and their ``__all__``, the law
registry — so the site follows the code when modules move or laws are added.
"""

from __future__ import annotations

import importlib
import pkgutil
import re
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "src"))

import thesis_ctl  # noqa: E402

project = "thesis_ctl"
author = "thesis_ctl developers"
copyright = "thesis_ctl developers"  # noqa: A001
release = version = thesis_ctl.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",  # numpydoc-style sections
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "myst_parser",
    "sphinxarg.ext",
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "Thumbs.db", ".DS_Store"]
myst_enable_extensions = ["dollarmath", "amsmath", "deflist"]
myst_heading_anchors = 3
napoleon_google_docstring = False
napoleon_numpy_docstring = True
napoleon_use_rtype = False
# "Attributes" sections as fields: an attribute that also has its own doc comment or property
# is then not described twice
napoleon_use_ivar = True
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_default_options: dict[str, object] = {}
html_theme = "alabaster"
html_title = f"thesis_ctl {release}"
# The markdown pages link to files of the repository outside docs/ (README, urdf/, src/): on
# GitHub those links work; here they are not documents, which is not an error.
# numpydoc "References" sections define footnotes the text cites by author, not as [1]_; and a
# short name (``gains``, ``Robot``) may name attributes of several classes: Sphinx picks one.
suppress_warnings = ["myst.xref_missing", "ref.footnote", "ref.python"]
nitpicky = False

#: Pages index.rst lists by name under "The thesis and the numbers".
_REFERENCE_PAGES = ("thesis-errata", "validation", "performance")
#: Markdown guides other branches add; each is listed in the toctree when the file exists (any
#: other markdown page of docs/ is listed after them).
OPTIONAL_GUIDES = ["writing-a-law", "arms"]

#: Law family → (title, modules whose laws it holds, intro). A law whose module is in no family
#: lands in "More laws".
FAMILIES = [
    (
        "laws-baselines",
        "Baseline laws (Whitcomb, Berghuis, Canudas de Wit)",
        ("whitcomb", "berghuis", "canudas"),
        "The laws the thesis compares against (chapters 3.1.1 and 4.1.1).",
    ),
    (
        "laws-proposed-adaptive",
        "Proposed adaptive laws (chapter 3)",
        ("proposed_adaptive", "accel", "compensator", "bounded"),
        "Acceleration feedback, the nonlinear compensator (cases 1–3) and the bounded form.",
    ),
    (
        "laws-proposed-observers",
        "Proposed sliding-observer laws (chapter 4)",
        ("proposed_observers", "observer"),
        "Laws that measure q only and estimate q̇ with a sliding observer.",
    ),
    (
        "laws-reference",
        "Reference laws",
        ("classic",),
        "PD plus gravity and computed torque: no adaptation, the yardsticks.",
    ),
]


def _public_modules() -> list[str]:
    names = ["thesis_ctl"]
    for info in pkgutil.walk_packages(thesis_ctl.__path__, "thesis_ctl."):
        if any(part.startswith("_") for part in info.name.split(".")):
            continue
        names.append(info.name)
    return sorted(names)


def _write(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    if not path.exists() or path.read_text() != text:  # unchanged files keep Sphinx's cache
        path.write_text(text)


def _title(text: str, under: str = "=") -> str:
    return f"{text}\n{under * len(text)}\n"


def _generate() -> None:
    gen = HERE / "_generated"
    # --- API: one page per public module, its __all__ (autodoc respects __all__)
    mods = _public_modules()
    for stale in (gen / "api").glob("*.rst"):  # a module that moved or went away
        if stale.stem not in mods:
            stale.unlink()
    for name in mods:
        # a package re-exports names its modules document: not indexed twice (no ambiguous
        # cross-references), the module's own page is the target
        is_pkg = hasattr(importlib.import_module(name), "__path__")
        _write(
            gen / "api" / f"{name}.rst",
            _title(f"``{name}``")
            + f"\n.. automodule:: {name}\n   :members:\n"
            + ("   :no-index:\n" if is_pkg else ""),
        )
    api = _title("API reference") + (
        "\nEvery public module, with the names in its ``__all__``. The package itself re-exports "
        "the most used ones.\n\n.. toctree::\n   :maxdepth: 1\n\n"
    )
    api += "".join(f"   api/{name}\n" for name in mods)
    _write(gen / "api.rst", api)

    # --- law families, from the registry
    from thesis_ctl.controllers import available, get

    ids = list(available())
    placed: dict[str, list[tuple[str, type]]] = {f[0]: [] for f in FAMILIES}
    placed["laws-more"] = []
    for law_id in ids:
        cls = get(law_id)
        module = cls.__module__.rsplit(".", 1)[-1]
        page = next(
            (f[0] for f in FAMILIES if any(module.startswith(m) for m in f[2])), "laws-more"
        )
        placed[page].append((law_id, cls))
    pages = [*FAMILIES, ("laws-more", "More laws", (), "Laws registered by other modules.")]
    toc = []
    for page, title, _mods, intro in pages:
        laws = placed[page]
        if not laws:
            continue
        text = _title(title) + f"\n{intro}\n\n"
        for law_id, cls in laws:
            text += _title(f"``{law_id}``", "-") + "\n"
            text += f".. autoclass:: {cls.__module__}.{cls.__qualname__}\n   :no-index:\n\n"
        _write(gen / f"{page}.rst", text)
        toc.append(page)
    for stale in gen.glob("laws-*.rst"):  # a family left without laws
        if stale.stem not in toc:
            stale.unlink()
    laws_index = _title("The control laws") + (
        "\nOne page per family. Each law's docstring writes it as equations with the thesis's "
        "numbers; every departure from the print is in :doc:`../thesis-errata`.\n\n"
        ".. toctree::\n   :maxdepth: 1\n\n"
    )
    laws_index += "".join(f"   {page}\n" for page in toc)
    _write(gen / "laws.rst", laws_index)

    # --- the guides that exist
    guides = [g for g in OPTIONAL_GUIDES if (HERE / f"{g}.md").is_file()]
    placed_md = {"getting-started", "controller", "reproduction", *_REFERENCE_PAGES, *guides}
    guides += sorted(p.stem for p in HERE.glob("*.md") if p.stem not in placed_md)  # new pages
    text = ".. toctree::\n   :maxdepth: 1\n   :caption: Guides\n\n   controller\n"
    text += "".join(f"   {g}\n" for g in guides)
    _write(gen / "guides.inc", text)  # not a source suffix: only included by index.rst


_BARS = re.compile(r"(?<![\\`|])\|(?=[^\s|`])([^|`\n]*?[^\s|`\\])?\|(?![`_|])")


def _escape_bars(app, what, name, obj, options, lines) -> None:
    """Docstrings write absolute values and norms in plain text (``|q̇_i|``, ``g = |g|``);
    reStructuredText reads ``|x|`` as a substitution. Escape such bars outside literal and
    math blocks (``::``, ``.. math::``) and inline code or math."""
    block_indent = None
    for i, line in enumerate(lines):
        stripped = line.lstrip()
        indent = len(line) - len(stripped)
        if block_indent is not None:
            if stripped and indent <= block_indent:
                block_indent = None
            else:
                continue
        if stripped.startswith(("+-", "+=", "| ")) or not stripped:
            continue  # tables and line blocks keep their bars
        lines[i] = _BARS.sub(lambda m: "\\|" + (m.group(1) or "") + "\\|", line)
        if stripped.endswith("::") or stripped.startswith(".. math::"):
            block_indent = indent


def setup(app) -> None:
    app.connect("autodoc-process-docstring", _escape_bars)


_generate()
