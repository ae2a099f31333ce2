"""The type stubs (`wisemove/_wisemove.pyi`) against the built native module: the
same public names, at the top level and in each class, and the same parameters
(names, order, which have defaults, and the defaults themselves where both sides
spell them) for every function, constructor and method, read from the native
`__text_signature__`s through `inspect.signature`; and the Python wrappers of
`wisemove.hierarchy` against the native functions they forward to, so the three
places a signature is written (pyo3, the stub, the wrapper) are held to one."""

from __future__ import annotations

import ast
import inspect
from pathlib import Path
from typing import Any

import pytest

import wisemove
from wisemove import _wisemove

STUB = Path(wisemove.__file__).with_name("_wisemove.pyi")

# what a stub default that is not a literal (`mcts: list[int] = ...`) leaves unsaid
UNSAID = object()


def _stub() -> ast.Module:
    return ast.parse(STUB.read_text(encoding="utf-8"), filename=str(STUB))


def _aliases(tree: ast.Module) -> set[str]:
    """The stub's own type aliases (`Verdict = Literal[...]`): not native names."""
    return {t.id for node in tree.body if isinstance(node, ast.Assign) for t in node.targets if isinstance(t, ast.Name)}


def _declared(body: list[ast.stmt]) -> dict[str, ast.AST]:
    """The public names a stub body declares: functions, classes, annotated names."""
    out: dict[str, ast.AST] = {}
    for node in body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            name = node.name
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            name = node.target.id
        else:
            continue
        if not name.startswith("_"):
            out[name] = node
    return out


def _public(obj: Any) -> set[str]:
    return {n for n in vars(obj) if not n.startswith("_")}


def _default(node: ast.expr | None) -> Any:
    if node is None:
        return inspect.Parameter.empty
    if isinstance(node, ast.Constant) and node.value is Ellipsis:
        return UNSAID
    try:
        return ast.literal_eval(node)
    except ValueError:
        return UNSAID


def _stub_params(fn: ast.FunctionDef, method: bool) -> list[tuple[str, Any]]:
    a = fn.args
    positional = a.posonlyargs + a.args
    defaults = [None] * (len(positional) - len(a.defaults)) + list(a.defaults)
    params = [(p.arg, _default(d)) for p, d in zip(positional, defaults)]
    params += [(p.arg, _default(d)) for p, d in zip(a.kwonlyargs, a.kw_defaults)]
    assert a.vararg is None and a.kwarg is None, f"{fn.name}: the native module takes no *args/**kwargs"
    if method:
        assert params and params[0][0] == "self", f"{fn.name}: a method's first parameter is self"
        params = params[1:]
    return params


def _native_params(obj: Any, method: bool) -> list[tuple[str, Any]]:
    sig = inspect.signature(obj)
    params = [(p.name, p.default) for p in sig.parameters.values()]
    if method:
        assert params and params[0][0] == "self"
        params = params[1:]
    return params


def _same_params(
    where: str, stub: list[tuple[str, Any]], native: list[tuple[str, Any]], side: str = "the stub"
) -> None:
    """`stub` (or the parameters of `side`) against the native parameters."""
    assert [n for n, _ in stub] == [n for n, _ in native], f"{where}: the parameters of {side} differ from the native ones"
    for (name, s), (_, n) in zip(stub, native):
        empty = inspect.Parameter.empty
        assert (s is empty) == (n is empty), f"{where}: {name}: a default on one side only"
        if s is not empty and s is not UNSAID and n is not Ellipsis:
            assert s == n and type(s) is type(n), f"{where}: {name}: default {s!r} in {side}, {n!r} natively"


def _classes(tree: ast.Module) -> dict[str, ast.ClassDef]:
    return {n: node for n, node in _declared(tree.body).items() if isinstance(node, ast.ClassDef)}


def _functions(tree: ast.Module) -> dict[str, ast.FunctionDef]:
    return {n: node for n, node in _declared(tree.body).items() if isinstance(node, ast.FunctionDef)}


def test_the_stub_declares_exactly_the_native_names() -> None:
    tree = _stub()
    declared = set(_declared(tree.body))
    native = {n for n in dir(_wisemove) if not n.startswith("_")}
    assert sorted(native - declared) == [], "native names missing from _wisemove.pyi"
    assert sorted(declared - native) == [], "names in _wisemove.pyi that the native module lacks"
    assert not _aliases(tree) & native, "a stub type alias shadows a native name"


def test_each_stub_class_declares_exactly_the_native_members() -> None:
    for name, cls in _classes(_stub()).items():
        native_cls = getattr(_wisemove, name)
        declared = _declared(cls.body)
        native = _public(native_cls)
        if issubclass(native_cls, BaseException):
            # an exception's attributes are its instances'; see the FormulaError test
            assert native == set(), f"{name}: unexpected class members {native}"
            continue
        assert sorted(native - set(declared)) == [], f"{name}: native members missing from the stub"
        assert sorted(set(declared) - native) == [], f"{name}: stub members the native class lacks"
        for member, node in declared.items():
            value = inspect.getattr_static(native_cls, member)
            is_property = isinstance(node, ast.FunctionDef) and any(
                isinstance(d, ast.Name) and d.id == "property" for d in node.decorator_list
            )
            native_property = inspect.isgetsetdescriptor(value) or isinstance(value, property)
            assert is_property == native_property, f"{name}.{member}: a property on one side only"
            if isinstance(node, ast.AnnAssign):
                assert not callable(value), f"{name}.{member}: callable natively, an attribute in the stub"


def test_function_parameters_match_the_native_signatures() -> None:
    for name, fn in _functions(_stub()).items():
        native = getattr(_wisemove, name)
        assert callable(native) and not inspect.isclass(native), name
        _same_params(name, _stub_params(fn, method=False), _native_params(native, method=False))


def test_constructor_and_method_parameters_match_the_native_signatures() -> None:
    for name, cls in _classes(_stub()).items():
        native_cls = getattr(_wisemove, name)
        if issubclass(native_cls, BaseException):
            continue
        methods = {n.name: n for n in cls.body if isinstance(n, ast.FunctionDef)}
        init = methods.pop("__init__", None)
        assert init is not None, f"{name}: the stub declares no __init__"
        _same_params(f"{name}()", _stub_params(init, method=True), _native_params(native_cls, method=False))
        for member, node in methods.items():
            if member.startswith("_") or any(
                isinstance(d, ast.Name) and d.id == "property" for d in node.decorator_list
            ):
                continue
            native = inspect.getattr_static(native_cls, member)
            _same_params(f"{name}.{member}", _stub_params(node, method=True), _native_params(native, method=True))


def test_formula_error_instances_carry_the_stub_attributes() -> None:
    cls = _classes(_stub())["FormulaError"]
    with pytest.raises(_wisemove.FormulaError) as e:
        _wisemove.check_formula("G (a U")
    for member in _declared(cls.body):
        assert hasattr(e.value, member), member


def test_a_renamed_parameter_is_caught() -> None:
    # the check itself: a stub whose parameter is renamed, or whose default changed,
    # does not pass
    fn = ast.parse("def next_seed(sead: int) -> int: ...").body[0]
    assert isinstance(fn, ast.FunctionDef)
    with pytest.raises(AssertionError, match="next_seed"):
        _same_params("next_seed", _stub_params(fn, method=False), _native_params(_wisemove.next_seed, method=False))
    fn = ast.parse("def render(self, pixels_per_metre: float = 5.0): ...").body[0]
    assert isinstance(fn, ast.FunctionDef)
    with pytest.raises(AssertionError, match="default"):
        _same_params(
            "World.render",
            _stub_params(fn, method=True),
            _native_params(inspect.getattr_static(_wisemove.World, "render"), method=True),
        )


def _wrapper_params(fn: Any, method: bool) -> list[tuple[str, Any]]:
    """A Python wrapper's parameters, tuples as lists (a wrapper's immutable default
    for what the native side takes as a list)."""
    params = _native_params(fn, method)
    return [(n, list(d) if isinstance(d, tuple) else d) for n, d in params]


def _wrappers() -> list[tuple[str, Any, Any, bool]]:
    """Every public function and method of `wisemove.hierarchy` that forwards to a
    native one of the same name: (where, wrapper, native, is_method)."""
    from wisemove import hierarchy

    out = []
    for name, obj in vars(hierarchy).items():
        if name.startswith("_") or getattr(obj, "__module__", None) != hierarchy.__name__:
            continue
        if inspect.isfunction(obj) and callable(getattr(_wisemove, name, None)):
            out.append((name, obj, getattr(_wisemove, name), False))
        elif inspect.isclass(obj) and inspect.isclass(getattr(_wisemove, name, None)):
            native_cls = getattr(_wisemove, name)
            for member, fn in vars(obj).items():
                if member.startswith("_") or not inspect.isfunction(fn):
                    continue
                native = inspect.getattr_static(native_cls, member, None)
                if callable(native):
                    out.append((f"{name}.{member}", fn, native, True))
    return out


def test_the_python_wrappers_keep_the_native_parameters() -> None:
    # the wrappers forward their arguments by position, so a parameter renamed,
    # reordered or given another default on one side would go to the wrong place
    # or change a default silently
    wrappers = _wrappers()
    covered = {w for w, *_ in wrappers}
    assert {"train_low", "train_high", "compare", "Hierarchy.evaluate", "Hierarchy.act"} <= covered, covered
    for where, wrapper, native, method in wrappers:
        _same_params(where, _wrapper_params(wrapper, method), _native_params(native, method), "the wrapper")
