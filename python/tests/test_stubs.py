"""The type stubs describe the module: every function, with its parameters in order."""
import ast
import pathlib
import re

import shellspace as ss


def module_parameters(function):
    # pybind11 puts the signature on the docstring's first line: name(a: T, *, b: T = v) -> R
    first = function.__doc__.splitlines()[0]
    inner = first[first.index("(") + 1: first.rindex(") ->")]
    names = []
    for part in re.split(r",\s*(?![^\[]*\])", inner):
        part = part.strip()
        if part == "*":
            names.append("*")
        elif part:
            names.append(part.split(":")[0].strip())
    return names


def stub_parameters(node):
    names = [a.arg for a in node.args.args]
    if node.args.kwonlyargs:
        names += ["*"] + [a.arg for a in node.args.kwonlyargs]
    return names


def test_stubs_match_the_module():
    stub = pathlib.Path(ss.__file__).with_name("__init__.pyi")
    functions = {n.name: n for n in ast.parse(stub.read_text()).body if isinstance(n, ast.FunctionDef)}
    assert sorted(functions) == sorted(ss.__all__)
    for name, node in functions.items():
        assert stub_parameters(node) == module_parameters(getattr(ss, name)), name


def test_every_function_has_a_docstring_with_its_arguments():
    for name in ss.__all__:
        doc = getattr(ss, name).__doc__
        assert doc.count("\n") > 3, name
        for parameter in module_parameters(getattr(ss, name)):
            if parameter not in ("*",):
                assert parameter in doc.split("\n", 1)[1], (name, parameter)
