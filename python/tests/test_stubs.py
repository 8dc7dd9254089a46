"""The typed stubs (__init__.pyi) name exactly the bindings, and help() has their docs."""
import ast
import inspect
import os

import safeprio
import safeprio._safeprio as ext


def stub_tree():
    path = os.path.join(os.path.dirname(safeprio.__file__), "__init__.pyi")
    with open(path) as f:
        return ast.parse(f.read())


def test_stubs_name_every_binding():
    tree = stub_tree()
    stub_functions = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
    stub_classes = {n.name: {m.name for m in n.body if isinstance(m, ast.FunctionDef) and not m.name.startswith("_")}
                    for n in tree.body if isinstance(n, ast.ClassDef)}
    runtime_classes = {name: obj for name, obj in vars(ext).items() if inspect.isclass(obj)}
    runtime_functions = {name for name, obj in vars(ext).items()
                         if callable(obj) and not inspect.isclass(obj) and not name.startswith("_")}
    assert set(stub_classes) == set(runtime_classes)
    assert stub_functions == runtime_functions
    for name, cls in runtime_classes.items():
        members = {m for m in vars(cls) if not m.startswith("_")}
        assert stub_classes[name] == members, name
    assert set(safeprio.__all__) == set(runtime_classes) | runtime_functions | {"__version__"}


def test_docstrings():
    for obj in (safeprio.Scenario, safeprio.Problem, safeprio.Problem.evaluate, safeprio.Rollout, safeprio.Optimizer,
                safeprio.optimize, safeprio.read_run, safeprio.report, safeprio.Model):
        assert obj.__doc__ and len(obj.__doc__.strip()) > 40, obj
    assert "bit for bit" in safeprio.Problem.__doc__


def test_version_is_the_clis():
    from conftest import cli
    assert cli("--version").stdout.split() == ["safeprio", safeprio.__version__]
