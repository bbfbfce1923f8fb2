"""The type stubs cover the public API and agree with it parameter by parameter."""

import ast
import inspect
from pathlib import Path

import rocktrack


def stub_tree():
    return ast.parse(Path(rocktrack.__file__).with_name("__init__.pyi").read_text())


def params(args):
    """(name, kind) of a stub's parameters, without `self`."""
    out = [(a.arg, "POSITIONAL_OR_KEYWORD") for a in args.posonlyargs + args.args]
    if args.vararg:
        out.append((args.vararg.arg, "VAR_POSITIONAL"))
    out += [(a.arg, "KEYWORD_ONLY") for a in args.kwonlyargs]
    if args.kwarg:
        out.append((args.kwarg.arg, "VAR_KEYWORD"))
    return [p for p in out if p[0] != "self"]


def runtime_params(obj):
    sig = inspect.signature(obj)
    return [
        (p.name, "POSITIONAL_OR_KEYWORD" if p.kind == p.POSITIONAL_ONLY else p.kind.name)
        for p in sig.parameters.values()
    ]


def test_stubs_cover_and_match_the_public_api():
    tree = stub_tree()
    functions = {n.name: n for n in tree.body if isinstance(n, ast.FunctionDef)}
    classes = {n.name: n for n in tree.body if isinstance(n, ast.ClassDef)}
    for name in rocktrack.__all__:
        obj = getattr(rocktrack, name)
        if name in functions:
            assert runtime_params(obj) == params(functions[name].args), name
        else:
            assert name in classes, f"{name} has no stub"
            init = next(
                (n for n in classes[name].body if isinstance(n, ast.FunctionDef) and n.name == "__init__"),
                None,
            )
            if init is not None:
                assert runtime_params(obj) == params(init.args), name
