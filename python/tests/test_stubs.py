"""The type stubs (nik/_nik.pyi) say what the module really takes: every
function and method of the stubs exists, with the parameters, order and
defaults of its run-time signature, and every public name has a stub."""

import ast
import inspect
import os

import nik
import nik._nik as ext

STUBS = os.path.join(os.path.dirname(nik.__file__), "_nik.pyi")


def stub_tree():
    with open(STUBS) as f:
        return ast.parse(f.read())


def params(fn):
    """(name, default text) of a stub function's parameters, self dropped."""
    a = fn.args
    out = []
    positional = a.posonlyargs + a.args
    defaults = [None] * (len(positional) - len(a.defaults)) + list(a.defaults)
    for p, d in zip(positional, defaults):
        out.append((p.arg, None if d is None else ast.unparse(d)))
    for p, d in zip(a.kwonlyargs, a.kw_defaults):
        out.append((p.arg, None if d is None else ast.unparse(d)))
    return [p for p in out if p[0] != "self"]


def runtime_params(obj):
    sig = inspect.signature(obj)
    return [(p.name, None if p.default is inspect.Parameter.empty else repr(p.default))
            for p in sig.parameters.values() if p.name != "self"]


def test_every_stub_matches_its_runtime_signature():
    checked = 0
    tree = stub_tree()
    for node in tree.body:
        if isinstance(node, ast.FunctionDef):
            assert params(node) == runtime_params(getattr(ext, node.name)), node.name
            checked += 1
        elif isinstance(node, ast.ClassDef):
            cls = getattr(ext, node.name)
            for item in node.body:
                if not isinstance(item, ast.FunctionDef) or item.name.startswith("__") and item.name != "__init__":
                    continue
                decorators = {ast.unparse(d) for d in item.decorator_list}
                if "property" in decorators:
                    # A getter or a read-only member: a data descriptor.
                    assert inspect.isdatadescriptor(inspect.getattr_static(cls, item.name)), \
                        f"{node.name}.{item.name} is no property"
                    continue
                target = cls if item.name == "__init__" else getattr(cls, item.name)
                assert params(item) == runtime_params(target), f"{node.name}.{item.name}"
                checked += 1
    assert checked >= 15


def test_every_public_name_has_a_stub():
    stubbed = {n.name for n in stub_tree().body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
    public = {n for n in dir(ext) if not n.startswith("_")}
    assert public == stubbed, public ^ stubbed
    assert set(nik.__all__) == public | {"__version__"}
