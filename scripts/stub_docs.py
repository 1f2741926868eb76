#!/usr/bin/env python3
"""The docstrings of ``python/househelper/_native.pyi`` from the native module's own.

The native module's docstrings (the ``///`` comments of ``crates/py``) are the one
place a docstring is written; ``help()`` shows them. The stub repeats each one so that
editors show it too: this script writes them into the stub (``--check``: only says
which differ, exiting 1 if any does). ``python/tests/test_stubs.py`` runs the check.

    python scripts/stub_docs.py            # with the built package installed
    python scripts/stub_docs.py --check
"""

from __future__ import annotations

import ast
import inspect
import pathlib
import sys
from collections.abc import Iterator
from typing import Any


CHECKOUT_STUB = pathlib.Path(__file__).resolve().parent.parent / "python" / "househelper" / "_native.pyi"


def stub_path() -> pathlib.Path:
    """This checkout's stub, else the installed package's."""
    import househelper

    return CHECKOUT_STUB if CHECKOUT_STUB.is_file() else pathlib.Path(househelper.__file__).parent / "_native.pyi"


def documented(tree: ast.Module, native: Any) -> Iterator[tuple[str, ast.Expr, str]]:
    """Each docstring of the stub with its name and the native object's docstring."""

    def entry(name: str, node: ast.AST, obj: Any) -> Iterator[tuple[str, ast.Expr, str]]:
        body = getattr(node, "body", [])
        doc = getattr(obj, "__doc__", None)
        if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
            if isinstance(body[0].value.value, str) and doc:
                yield name, body[0], inspect.cleandoc(doc)

    for node in tree.body:
        if isinstance(node, ast.FunctionDef):
            yield from entry(node.name, node, getattr(native, node.name, None))
        elif isinstance(node, ast.ClassDef):
            cls = getattr(native, node.name, None)
            yield from entry(node.name, node, cls)
            for sub in node.body:
                if isinstance(sub, ast.FunctionDef) and cls is not None:
                    yield from entry(f"{node.name}.{sub.name}", sub, getattr(cls, sub.name, None))


def render(doc: str, indent: str) -> list[str]:
    """A docstring as stub lines at `indent`."""
    text = doc.replace("\\", "\\\\").replace('"""', '\\"\\"\\"')
    lines = text.split("\n")
    if len(lines) == 1:
        return [f'{indent}"""{lines[0]}"""']
    out = [f'{indent}"""{lines[0]}']
    out += [f"{indent}{line}" if line else "" for line in lines[1:]]
    out[-1] += '"""'
    return out


def main() -> int:
    import househelper._native as native

    check = "--check" in sys.argv[1:]
    path = stub_path()
    source = path.read_text()
    lines = source.split("\n")
    tree = ast.parse(source)
    differ = []
    # From the end, so that earlier line numbers stay right.
    for name, node, doc in sorted(documented(tree, native), key=lambda e: -e[1].lineno):
        current = ast.get_docstring(ast.Module(body=[node], type_ignores=[]), clean=True)
        if current == doc:
            continue
        differ.append(name)
        indent = lines[node.lineno - 1][: node.col_offset]
        lines[node.lineno - 1 : node.end_lineno] = render(doc, indent)
    if check:
        for name in sorted(differ):
            print(f"{path.name}: the docstring of `{name}` is not the native module's")
        return 1 if differ else 0
    path.write_text("\n".join(lines))
    print(f"{path}: {len(differ)} docstrings written")
    return 0


if __name__ == "__main__":
    sys.exit(main())
