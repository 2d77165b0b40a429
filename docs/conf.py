"""Sphinx configuration of the halfcar-gym documentation site (``make docs``).

The pages are the Markdown files of this folder, read by MyST; the API reference
(``reference.md``) is autodoc over the installed package, Google-style docstrings read by
napoleon. The Rust extension ``halfcar_gym._core`` carries its docstrings but no typed
signatures, so the signatures of its functions and methods come from its stub
``envs/halfcar_gym/_core.pyi`` (parsed, never imported).
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
STUB = ROOT / "envs" / "halfcar_gym" / "_core.pyi"

project = "halfcar-gym"
author = "halfcar-gym contributors"
copyright = "halfcar-gym contributors, MIT licence"
release = version = "0.1.0"

extensions = ["myst_parser", "sphinx.ext.autodoc", "sphinx.ext.napoleon", "sphinx.ext.mathjax"]
source_suffix = {".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "data", "figures", "**/*.json", "**/*.png", "Thumbs.db", ".DS_Store"]

html_theme = "furo"
html_title = "halfcar-gym"
html_static_path: list[str] = []

# Markdown: `[x](results.md#some-heading)` links resolve against the headings' slugs.
myst_heading_anchors = 4
myst_enable_extensions = ["dollarmath", "colon_fence"]

# Docstrings in Rust (and the envs' Farama-style ones) write `code` with single backticks.
default_role = "code"

autodoc_member_order = "bysource"
autodoc_inherit_docstrings = False  # an override without a docstring is not Gymnasium's method
autodoc_typehints = "signature"
autodoc_default_options = {"members": True, "undoc-members": False, "show-inheritance": True}
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_use_ivar = True  # "Attributes:" as a field list: dataclass fields are documented once


def _stub_signatures(path: Path) -> dict[str, tuple[str, str | None]]:
    """``{qualified name: (argument list, return annotation)}`` of every def in the stub."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    out: dict[str, tuple[str, str | None]] = {}

    def visit(body: list[ast.stmt], prefix: str) -> None:
        for node in body:
            if isinstance(node, ast.ClassDef):
                visit(node.body, f"{prefix}{node.name}.")
            elif isinstance(node, ast.FunctionDef):
                args = node.args
                is_static = any(isinstance(d, ast.Name) and d.id == "staticmethod" for d in node.decorator_list)
                if prefix and not is_static and args.args and args.args[0].arg in ("self", "cls"):
                    args = ast.arguments(
                        posonlyargs=args.posonlyargs,
                        args=args.args[1:],
                        vararg=args.vararg,
                        kwonlyargs=args.kwonlyargs,
                        kw_defaults=args.kw_defaults,
                        kwarg=args.kwarg,
                        defaults=args.defaults,
                    )
                name = prefix + ("" if node.name == "__init__" else node.name)
                returns = ast.unparse(node.returns) if node.returns is not None else None
                out[name.rstrip(".")] = (f"({ast.unparse(args)})", returns)

    visit(tree.body, "")
    return out


_STUB_SIGNATURES = _stub_signatures(STUB)


def _core_signature(app, what, name, obj, options, signature, return_annotation):
    """The stub's signature for an object of ``halfcar_gym._core`` (or re-exported from it)."""
    if what not in ("class", "function", "method"):
        return None
    import halfcar_gym
    from halfcar_gym import _core

    for prefix in ("halfcar_gym._core.", "halfcar_gym."):
        if name.startswith(prefix):
            key = name[len(prefix) :]
            break
    else:
        return None
    head = key.split(".")[0]
    if not hasattr(_core, head) or getattr(halfcar_gym, head, None) is not getattr(_core, head):
        if not name.startswith("halfcar_gym._core."):
            return None
    found = _STUB_SIGNATURES.get(key)
    if found is None:
        return None
    args, returns = found
    return args, (None if what == "class" else returns)


_TABLE_RULE = re.compile(r"^\s*\|(\s*:?-+:?\s*\|)+\s*$")
_INLINE_CODE = re.compile(r"(``.+?``|`[^`]+`)")
_BARS = re.compile(r"(?<![\\|\w])\|(?=\S)([^|`]*?\S)\|(?![|\w])")


def _escape_bars(text: str) -> str:
    """``|x|`` (an absolute value) outside inline code, escaped: not a substitution."""
    parts = _INLINE_CODE.split(text)
    return "".join(p if i % 2 else _BARS.sub(r"\\|\1\\|", p) for i, p in enumerate(parts))


def _cells(line: str) -> list[str]:
    return [c.strip() for c in line.strip().strip("|").split("|")]


def markdown_to_rst(lines: list[str]) -> list[str]:
    """The Markdown a docstring may hold, as reStructuredText.

    Gymnasium-style env docstrings are Markdown: ``## Title`` sections, pipe tables and fenced
    code. They become rubrics, ``list-table`` directives and ``code-block`` directives; an
    absolute value ``|x|`` elsewhere is escaped. Docstrings without them pass unchanged.
    """
    out: list[str] = []
    i = 0
    while i < len(lines):
        line = lines[i]
        stripped = line.strip()
        indent = line[: len(line) - len(line.lstrip())]
        if stripped.startswith("|") and i + 1 < len(lines) and _TABLE_RULE.match(lines[i + 1]):
            rows = [_cells(line)]
            i += 2
            while i < len(lines) and lines[i].strip().startswith("|"):
                rows.append(_cells(lines[i]))
                i += 1
            out += ["", f"{indent}.. list-table::", f"{indent}   :header-rows: 1", ""]
            for row in rows:
                for j, cell in enumerate(row):
                    out.append(f"{indent}   {'* -' if j == 0 else '  -'} {cell or '..'}")
            out.append("")
            continue
        if stripped.startswith("```"):
            language = stripped[3:].strip() or "text"
            out += ["", f"{indent}.. code-block:: {language}", ""]
            i += 1
            while i < len(lines) and not lines[i].strip().startswith("```"):
                out.append(f"{indent}   {lines[i][len(indent) :]}" if lines[i].strip() else "")
                i += 1
            out.append("")
            i += 1
            continue
        heading = re.match(r"^(\s*)#{1,6} (.+)$", line)
        if heading:
            out += ["", f"{heading.group(1)}.. rubric:: {heading.group(2)}", ""]
        else:
            out.append(_escape_bars(line))
        i += 1
    return out


def _docstring(app, what, name, obj, options, lines):
    lines[:] = markdown_to_rst(lines)


def setup(app):
    app.connect("autodoc-process-signature", _core_signature)
    app.connect("autodoc-process-docstring", _docstring)
    return {"parallel_read_safe": True}
