"""Which `laeutils` files a notebook runs, directly or through other modules: what its DVC stage must depend on.

    python -m laeutils.core.deps notebooks/03_recmae_training.ipynb    # print the files, one per line

The closure follows `import laeutils...` and `from laeutils... import ...` statements (also those inside
functions), and counts each package's `__init__.py` on the way, as Python runs them.
"""
from __future__ import annotations

import argparse
import ast
import hashlib
import json
from pathlib import Path

from laeutils.core.paths import project_root

PACKAGE = "laeutils"


def _module_file(root: Path, dotted: str) -> Path | None:
    p = root.joinpath(*dotted.split("."))
    if (p / "__init__.py").is_file():
        return p / "__init__.py"
    if p.with_suffix(".py").is_file():
        return p.with_suffix(".py")
    return None


def _imports(tree: ast.AST, root: Path) -> set[str]:
    """Dotted laeutils modules imported by a parsed source (`from laeutils.x import y` counts laeutils.x.y
    if y is a module, else laeutils.x)."""
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.split(".")[0] == PACKAGE}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0 and node.module.split(".")[0] == PACKAGE:
            out.add(node.module)
            out |= {f"{node.module}.{a.name}" for a in node.names if _module_file(root, f"{node.module}.{a.name}")}
    return out


def closure(sources: list[str], root: str | Path) -> list[str]:
    """laeutils files (relative to `root`, sorted) that `sources` import, transitively, with package __init__s."""
    root = Path(root)
    todo, seen = set(), set()
    for src in sources:
        todo |= _imports(ast.parse(src), root)
    while todo:
        mod = todo.pop()
        parts = mod.split(".")
        for i in range(1, len(parts) + 1):  # importing a.b.c runs a/__init__, a/b/__init__, a/b/c
            name = ".".join(parts[:i])
            if name in seen:
                continue
            f = _module_file(root, name)
            if f is None:
                raise ModuleNotFoundError(f"{name} is imported but no such file exists under {root}")
            seen.add(name)
            todo |= _imports(ast.parse(f.read_text()), root) - seen
    return sorted(str(_module_file(root, m).relative_to(root)) for m in seen)


def without_docstrings(tree: ast.AST) -> ast.AST:
    """`tree` without the docstrings of its module, classes and functions (a lone string first in their body)."""
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if (isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)) and body
                and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant)
                and isinstance(body[0].value.value, str)):
            node.body = body[1:] or [ast.Pass()]
    return tree


def code_of(text: str) -> str:
    """What a file computes, as a canonical string: its syntax tree without docstrings, comments, line numbers
    or layout (ast.dump), and with its imports of laeutils as the sorted names they bind, not the modules they
    come from (where a module lives is the closure's business, not its code's). Two files with the same code_of
    run the same code, wherever the modules they import live."""
    bound = _PackageImports()
    tree = bound.visit(without_docstrings(ast.parse(text)))
    return ast.dump(tree, include_attributes=False) + repr(sorted(bound.names))


class _PackageImports(ast.NodeTransformer):
    """Removes the imports of laeutils modules from a tree, keeping the (name, alias) pairs they bind."""

    def __init__(self):
        self.names: list[tuple[str, str]] = []

    def visit_Import(self, node: ast.Import):
        ours = [a for a in node.names if a.name.split(".")[0] == PACKAGE]
        self.names += [(a.name.split(".")[-1], a.asname or "") for a in ours]
        node.names = [a for a in node.names if a not in ours]
        return node if node.names else None

    def visit_ImportFrom(self, node: ast.ImportFrom):
        if node.level or (node.module or "").split(".")[0] != PACKAGE:
            return node
        self.names += [(a.name, a.asname or "") for a in node.names]
        return None


def source_digest(modules: tuple[str, ...], root: str | Path, leave_out: tuple[str, ...] = ()) -> str:
    """sha256 over the code (`code_of`: no docstrings, comments or layout, imports of laeutils as the names they
    bind) of every file in the import closure of `modules` (dotted laeutils names), as a sorted multiset: neither
    the files' paths nor their order enter. A result cached under this digest is recomputed after an edit to the
    code of any file the modules run, directly or transitively, and only then (the closure `dvc.yaml` is checked
    against): documenting, commenting, reflowing or moving code keeps it; `leave_out`: files of the closure
    (paths relative to `root`) whose edits keep it."""
    root = Path(root)
    codes = sorted(hashlib.sha256(code_of((root / p).read_text()).encode()).hexdigest()
                   for p in closure([f"import {m}" for m in modules], root) if p not in leave_out)
    return hashlib.sha256("\n".join(codes).encode()).hexdigest()


def notebook_sources(path: str | Path) -> list[str]:
    """The code cells of a notebook (IPython magics and shell lines dropped)."""
    nb = json.loads(Path(path).read_text())
    cells = ["".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "code"]
    return ["\n".join(line for line in c.splitlines() if not line.lstrip().startswith(("%", "!"))) for c in cells]


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(prog="python -m laeutils.core.deps", description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="+", help="notebooks (.ipynb) or Python files")
    args = ap.parse_args(argv)
    root = project_root()
    sources = []
    for f in args.files:
        sources += notebook_sources(f) if f.endswith(".ipynb") else [Path(f).read_text()]
    print("\n".join(closure(sources, root)))


if __name__ == "__main__":
    main()
