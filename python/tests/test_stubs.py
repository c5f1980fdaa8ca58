"""The type stubs describe the package as it is: every public name, every
function's parameters, every attribute of the tick classes and exceptions."""

import ast
import inspect
from pathlib import Path

import implab
from implab import _native

STUBS = Path(implab.__file__).resolve().parent


def stub(name, imports=True):
    """The top-level definitions of a stub file: name → AST node (with
    what it imports, where `imports`)."""
    tree = ast.parse((STUBS / name).read_text())
    out = {}
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            out[node.name] = node
        elif isinstance(node, ast.AnnAssign):
            out[node.target.id] = node
        elif isinstance(node, ast.Assign):
            out.update({t.id: node for t in node.targets})
        elif imports and isinstance(node, ast.ImportFrom):
            out.update({a.asname or a.name: node for a in node.names})
    return out


def params(fn):
    a = fn.args
    return [p.arg for p in a.posonlyargs + a.args + a.kwonlyargs]


def fields(cls):
    """The annotated attributes of a stub class."""
    return {n.target.id for n in cls.body if isinstance(n, ast.AnnAssign)}


def test_the_stubs_ship_with_the_package():
    for name in ["__init__.pyi", "_native.pyi", "py.typed"]:
        assert (STUBS / name).is_file(), name


def test_every_public_name_has_a_stub_and_every_function_its_parameters():
    top = stub("__init__.pyi")
    assert set(implab.__all__) <= set(top), set(implab.__all__) - set(top)
    for name in ["run", "sweep", "check", "metric_names"]:
        real = list(inspect.signature(getattr(implab, name)).parameters)
        assert params(top[name]) == real, name
    for cls in [implab.RunResult, implab.SweepResult]:
        assert fields(top[cls.__name__]) == set(cls.__dataclass_fields__), cls.__name__


def test_the_native_stub_names_what_the_extension_holds():
    native = stub("_native.pyi", imports=False)
    public = {n for n in dir(_native) if not n.startswith("_")} | {"__version__"}
    assert public == set(native), public ^ set(native)
    for cls in [_native.InnerTick, _native.OuterTick]:
        getters = {n for n, v in vars(cls).items() if inspect.isdatadescriptor(v)}
        assert fields(native[cls.__name__]) == getters, cls.__name__
    assert {"file", "line", "key", "message"} == fields(native["ScenarioError"])
