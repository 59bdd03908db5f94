"""xacro expansion of a robot file as data: its expressions can compute, not act.

xacro evaluates ``${...}`` with Python's ``eval`` (builtins removed, ``__`` names refused, yet ``type``,
``vars`` and string constants reach any class) and ``$(eval ...)`` with Python's builtins; ``$(env)``,
``$(optenv)`` and ``$(cwd)`` copy the environment into the robot, ``xacro.load_yaml`` and
``<xacro:include>`` read any file. While :func:`data_only` is active, xacro's evaluation is replaced by
:func:`evaluate`, an interpreter of Python's expression syntax that knows only arithmetic, comparisons,
literals, comprehensions, the ``math`` functions, a few pure builtins (``len``, ``min``, ``range``, ...),
the file's own properties and arguments, and item or attribute access on xacro's namespaces, YAML data,
lists, tuples, dicts and strings. Files (includes, YAML) are read only inside the description's folder.
Anything else raises :class:`~gbds.exceptions.UnsafeXacro` naming the file and the construct.
"""

from __future__ import annotations

import ast
import builtins
import contextlib
import math
import operator
import re
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from types import ModuleType
from typing import Any

from gbds.exceptions import UnsafeXacro

__all__ = ["Refused", "data_only", "evaluate"]

#: The builtins an expression may call: pure functions of their arguments (no ``type``, ``vars``,
#: ``getattr``, ``open``, ``eval``, ...).
_BUILTINS = (
    "abs",
    "all",
    "any",
    "bool",
    "complex",
    "dict",
    "divmod",
    "enumerate",
    "filter",
    "float",
    "frozenset",
    "hash",
    "int",
    "isinstance",
    "issubclass",
    "len",
    "list",
    "map",
    "max",
    "min",
    "ord",
    "range",
    "repr",
    "reversed",
    "round",
    "set",
    "slice",
    "sorted",
    "str",
    "sum",
    "tuple",
    "zip",
)
#: xacro's own functions that only compute or print (``load_yaml`` is replaced by a confined one).
_XACRO_FUNCTIONS = (
    "arg",
    "abs_filename",
    "dotify",
    "error",
    "fatal",
    "message",
    "print_location",
    "tokenize",
    "warning",
)
#: Methods of strings and dicts an expression may call (no ``format``: its fields walk attributes).
_METHODS: dict[type, set[str]] = {
    str: {
        "capitalize",
        "count",
        "endswith",
        "find",
        "isdigit",
        "join",
        "lower",
        "lstrip",
        "replace",
        "rfind",
        "rsplit",
        "rstrip",
        "split",
        "splitlines",
        "startswith",
        "strip",
        "title",
        "upper",
        "zfill",
    },
    dict: {"get", "items", "keys", "values"},
    list: {"count", "index"},
    tuple: {"count", "index"},
}
#: The largest string, list or integer (in bits) an operator may make: expressions build names and
#: numbers, not memory exhaustion.
_MAX_SIZE = 1 << 20

_BINARY: dict[type[ast.operator], Callable[[Any, Any], Any]] = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
    ast.FloorDiv: operator.floordiv,
    ast.Mod: operator.mod,
    ast.Pow: operator.pow,
    ast.LShift: operator.lshift,
    ast.RShift: operator.rshift,
    ast.BitOr: operator.or_,
    ast.BitXor: operator.xor,
    ast.BitAnd: operator.and_,
}
_UNARY: dict[type[ast.unaryop], Callable[[Any], Any]] = {
    ast.UAdd: operator.pos,
    ast.USub: operator.neg,
    ast.Not: operator.not_,
    ast.Invert: operator.invert,
}
_COMPARE: dict[type[ast.cmpop], Callable[[Any, Any], Any]] = {
    ast.Eq: operator.eq,
    ast.NotEq: operator.ne,
    ast.Lt: operator.lt,
    ast.LtE: operator.le,
    ast.Gt: operator.gt,
    ast.GtE: operator.ge,
    ast.In: lambda a, b: a in b,
    ast.NotIn: lambda a, b: a not in b,
    ast.Is: operator.is_,
    ast.IsNot: operator.is_not,
}


class Refused(Exception):
    """A construct a robot file as data may not use (raised inside xacro, turned into UnsafeXacro).

    Attributes:
        construct: what was refused, as the user would search the file for it.
        reason: why, in a few words.
        file: the file being expanded when it was met.
    """

    def __init__(self, construct: str, reason: str, file: str | None = None) -> None:
        super().__init__(f"{construct}: {reason}")
        self.construct, self.reason, self.file = construct, reason, file


def _allowed_method(value: Any) -> bool:
    """Whether a value is a method of :data:`_METHODS` bound to a string, dict, list or tuple."""
    bound = getattr(value, "__self__", None)
    return type(bound) in _METHODS and getattr(value, "__name__", "") in _METHODS[type(bound)]


def _wide(text: str) -> bool:
    """Whether a %-format (or a format spec after '%') asks for a field width or precision above the size
    limit, or for one given as an argument ('*')."""
    fields = re.findall(r"%[^a-zA-Z%]*", text)
    return any("*" in f or any(int(n) > _MAX_SIZE for n in re.findall(r"\d+", f)) for f in fields)


class _Scope:
    """Names of a comprehension's variables over the enclosing names."""

    def __init__(self, names: dict[str, Any], parent: Any) -> None:
        self.names, self.parent = names, parent

    def __getitem__(self, key: str) -> Any:
        return self.names[key] if key in self.names else self.parent[key]


def _allowed_callables(xacro: ModuleType, load_yaml: Callable[[str], Any]) -> dict[int, Any]:
    """The functions an expression may call, by id (kept alive by the dict)."""
    allowed: list[Any] = [getattr(builtins, name) for name in _BUILTINS]
    allowed += [v for k, v in vars(math).items() if not k.startswith("_") and callable(v)]
    namespace = xacro._global_symbols["xacro"]
    allowed += [
        dict.__getitem__(namespace, name) for name in _XACRO_FUNCTIONS if dict.__contains__(namespace, name)
    ]
    # xacro's own spellings of those builtins: sorted and range at the top level are deprecation wrappers
    allowed += [xacro._global_symbols[name] for name in _BUILTINS if name in xacro._global_symbols]
    allowed.append(load_yaml)
    return {id(f): f for f in allowed}


class _Interpreter:
    """Evaluates one expression's syntax tree over a mapping of names."""

    def __init__(self, allowed: Mapping[int, Any], namespaces: tuple[type, ...], text: str) -> None:
        self.allowed, self.text = allowed, text
        self.namespaces: tuple[type[Any], ...] = namespaces

    def refuse(self, node: ast.AST, reason: str) -> Refused:
        construct = ast.get_source_segment(self.text, node) or type(node).__name__
        return Refused(construct if len(construct) <= 60 else construct[:57] + "...", reason)

    def run(self, node: ast.AST, names: Any) -> Any:
        method = getattr(self, "on_" + type(node).__name__.lower(), None)
        if method is None:
            raise self.refuse(node, f"{type(node).__name__} is not arithmetic on the file's own values")
        return method(node, names)

    def on_expression(self, node: ast.Expression, names: Any) -> Any:
        return self.run(node.body, names)

    def on_constant(self, node: ast.Constant, names: Any) -> Any:
        if not isinstance(node.value, str | int | float | complex | bool | type(None)):
            raise self.refuse(node, "only numbers, strings, booleans and None are literals of a robot file")
        return node.value

    def on_name(self, node: ast.Name, names: Any) -> Any:
        if node.id.startswith("_"):
            raise self.refuse(node, "names starting with '_' are Python internals")
        try:
            return self.usable(node, names[node.id])
        except KeyError:
            if node.id in ("env", "optenv", "find"):
                raise self.refuse(node, "reads the environment or the installed packages' folders") from None
            if hasattr(builtins, node.id):
                raise self.refuse(node, "is a Python builtin, not arithmetic on the file's values") from None
            raise NameError(f"name '{node.id}' is not defined") from None

    def on_attribute(self, node: ast.Attribute, names: Any) -> Any:
        if node.attr.startswith("_"):
            raise self.refuse(node, "attributes starting with '_' are Python internals")
        value: Any = self.run(node.value, names)
        if isinstance(value, self.namespaces):
            try:
                return self.usable(node, value[node.attr])
            except KeyError:
                raise NameError(f"name '{node.attr}' is not defined") from None
        for kind, methods in _METHODS.items():
            if type(value) is kind and node.attr in methods:
                return getattr(value, node.attr)
        raise self.refuse(node, f"attribute {node.attr!r} of a {type(value).__name__} is not the file's data")

    def on_subscript(self, node: ast.Subscript, names: Any) -> Any:
        value: Any = self.run(node.value, names)
        key = self.run(node.slice, names)
        if not isinstance(value, (list, tuple, str, dict, range, *self.namespaces)):
            raise self.refuse(node, f"items of a {type(value).__name__} are not the file's data")
        container: Any = value  # one of the types above
        return self.usable(node, container[key])

    def on_slice(self, node: ast.Slice, names: Any) -> slice:
        parts = (node.lower, node.upper, node.step)
        return slice(*(self.run(p, names) if p is not None else None for p in parts))

    def usable(self, node: ast.AST, value: Any) -> Any:
        """A value the file's names or items hold: data, or a function it may call. Any other function is
        refused where it is named, not only where it is called: ``map`` or ``sorted(key=...)`` would call
        it."""
        if callable(value) and id(value) not in self.allowed and not _allowed_method(value):
            raise self.refuse(node, "is a function a robot file may not use (math functions, pure builtins)")
        return value

    def on_call(self, node: ast.Call, names: Any) -> Any:
        function = self.usable(node.func, self.run(node.func, names))
        args = []
        for arg in node.args:
            if isinstance(arg, ast.Starred):
                args.extend(self.run(arg.value, names))
            else:
                args.append(self.run(arg, names))
        kwargs = {}
        for keyword in node.keywords:
            if keyword.arg is None:
                kwargs.update(self.run(keyword.value, names))
            else:
                kwargs[keyword.arg] = self.run(keyword.value, names)
        numbers = [a for a in (*args, *kwargs.values()) if isinstance(a, int) and not isinstance(a, bool)]
        heavy = _allowed_method(function) or function in (math.factorial, math.comb, math.perm)
        if heavy and any(abs(a) > _MAX_SIZE for a in numbers):
            # str.zfill(10**9), math.factorial(10**9): memory or minutes before any size could be checked
            raise self.refuse(node, f"calls it with a number above {_MAX_SIZE}")
        return self.sized(node, function(*args, **kwargs))

    def sized(self, node: ast.AST, value: Any) -> Any:
        countable = str | list | tuple | dict | set | range
        size = len(value) if isinstance(value, countable) else 0
        size = value.bit_length() if isinstance(value, int) else size
        if size > _MAX_SIZE:
            raise self.refuse(node, f"its value would be {size} items or bits long")
        return value

    def on_binop(self, node: ast.BinOp, names: Any) -> Any:
        left, right = self.run(node.left, names), self.run(node.right, names)
        op = type(node.op)
        if op in (ast.Pow, ast.LShift) and isinstance(left, int) and isinstance(right, int):
            bits = abs(left).bit_length() * right if op is ast.Pow else abs(left).bit_length() + right
            if bits > _MAX_SIZE:
                raise self.refuse(node, f"its value would be about {bits} bits long")
        if op is ast.Mult and isinstance(right, int) and isinstance(left, str | list | tuple):
            left, right = right, left
        if op is ast.Mult and isinstance(left, int) and isinstance(right, str | list | tuple):  # noqa: SIM102
            if left * len(right) > _MAX_SIZE:
                raise self.refuse(node, f"its value would be {left * len(right)} items long")
        if op is ast.MatMult:
            raise self.refuse(node, "'@' is not arithmetic on numbers")
        if op is ast.Mod and isinstance(left, str) and _wide(left):
            raise self.refuse(node, f"its format makes fields wider than {_MAX_SIZE} characters")
        return self.sized(node, _BINARY[op](left, right))

    def on_unaryop(self, node: ast.UnaryOp, names: Any) -> Any:
        return _UNARY[type(node.op)](self.run(node.operand, names))

    def on_boolop(self, node: ast.BoolOp, names: Any) -> Any:
        value: Any = None
        for operand in node.values:
            value = self.run(operand, names)
            if isinstance(node.op, ast.And) != bool(value):
                return value
        return value

    def on_compare(self, node: ast.Compare, names: Any) -> Any:
        left = self.run(node.left, names)
        for op, comparator in zip(node.ops, node.comparators, strict=True):
            right = self.run(comparator, names)
            if not _COMPARE[type(op)](left, right):
                return False
            left = right
        return True

    def on_ifexp(self, node: ast.IfExp, names: Any) -> Any:
        return self.run(node.body if self.run(node.test, names) else node.orelse, names)

    def on_tuple(self, node: ast.Tuple, names: Any) -> tuple[Any, ...]:
        return tuple(self.run(e, names) for e in node.elts)

    def on_list(self, node: ast.List, names: Any) -> list[Any]:
        return [self.run(e, names) for e in node.elts]

    def on_set(self, node: ast.Set, names: Any) -> set[Any]:
        return {self.run(e, names) for e in node.elts}

    def on_dict(self, node: ast.Dict, names: Any) -> dict[Any, Any]:
        if any(k is None for k in node.keys):
            raise self.refuse(node, "'**' in a dict display is not supported")
        keys = [k for k in node.keys if k is not None]
        return {self.run(k, names): self.run(v, names) for k, v in zip(keys, node.values, strict=True)}

    def on_joinedstr(self, node: ast.JoinedStr, names: Any) -> str:
        return "".join(str(self.run(v, names)) for v in node.values)

    def on_formattedvalue(self, node: ast.FormattedValue, names: Any) -> str:
        value = self.run(node.value, names)
        value = {115: str, 114: repr, 97: ascii}.get(node.conversion, lambda v: v)(value)
        spec = self.run(node.format_spec, names) if node.format_spec is not None else ""
        if not isinstance(value, int | float | str | bool | complex):
            raise self.refuse(node, f"formatting a {type(value).__name__} is not formatting the file's data")
        if _wide(f"%{spec}"):
            raise self.refuse(node, f"its format makes fields wider than {_MAX_SIZE} characters")
        return format(value, spec)

    def bind(self, target: ast.expr, value: Any, scope: dict[str, Any]) -> None:
        if isinstance(target, ast.Name) and not target.id.startswith("_"):
            scope[target.id] = value
        elif isinstance(target, ast.Tuple | ast.List):
            values = list(value)
            if len(values) != len(target.elts):
                raise ValueError(f"cannot unpack {len(values)} values into {len(target.elts)}")
            for t, v in zip(target.elts, values, strict=True):
                self.bind(t, v, scope)
        else:
            raise self.refuse(target, "a comprehension's variables are plain names")

    def comprehension(self, generators: list[ast.comprehension], names: Any) -> Iterator[_Scope]:
        """Every binding of a comprehension's variables that passes its conditions."""

        def walk(i: int, scope: _Scope) -> Iterator[_Scope]:
            if i == len(generators):
                yield scope
                return
            gen = generators[i]
            for item in self.run(gen.iter, scope):
                inner = _Scope({}, scope)
                self.bind(gen.target, item, inner.names)
                if all(self.run(cond, inner) for cond in gen.ifs):
                    yield from walk(i + 1, inner)

        return walk(0, _Scope({}, names))

    def collected(self, node: ast.ListComp | ast.GeneratorExp | ast.SetComp, names: Any) -> list[Any]:
        items = []
        for scope in self.comprehension(node.generators, names):
            items.append(self.run(node.elt, scope))
            if len(items) > _MAX_SIZE:
                raise self.refuse(node, f"it would make more than {_MAX_SIZE} items")
        return items

    def on_listcomp(self, node: ast.ListComp, names: Any) -> list[Any]:
        return self.collected(node, names)

    def on_generatorexp(self, node: ast.GeneratorExp, names: Any) -> list[Any]:
        return self.collected(node, names)

    def on_setcomp(self, node: ast.SetComp, names: Any) -> set[Any]:
        return set(self.collected(node, names))

    def on_dictcomp(self, node: ast.DictComp, names: Any) -> dict[Any, Any]:
        return {
            self.run(node.key, s): self.run(node.value, s) for s in self.comprehension(node.generators, names)
        }


def evaluate(
    text: str, names: Any, allowed: Mapping[int, Any], namespaces: tuple[type, ...] = (dict,)
) -> Any:
    """The value of one expression of a robot file, evaluated as data.

    Args:
        text: the expression (Python syntax, as in ``${...}``).
        names: the names it may use: a mapping (xacro's symbol table).
        allowed: the functions it may call, by id.
        namespaces: the types whose attributes are their items (xacro's namespaces, YAML dicts).

    Returns:
        Its value.

    Raises:
        Refused: for a construct that is not arithmetic on the file's own values.
    """
    tree = ast.parse(text.strip(), "<expression>", "eval")
    return _Interpreter(allowed, namespaces, text.strip()).run(tree, names)


class _Sandbox:
    """What replaces xacro's evaluation while a file is expanded as data."""

    def __init__(self, xacro: ModuleType, folder: Path) -> None:
        from xacro import substitution_args

        self.xacro, self.folder, self.substitution_args = xacro, folder.resolve(), substitution_args
        self.original_extension = xacro.eval_extension
        self.original_includes = xacro.get_include_files
        self.original_load_yaml = xacro.load_yaml
        self.confined_load_yaml = self.load_yaml  # one bound method: calls are allowed by identity
        self.symbols = self.global_symbols()
        self.allowed = _allowed_callables(xacro, self.confined_load_yaml)
        self.namespaces: tuple[type, ...] = (xacro.Table, xacro.YamlDictWrapper)

    def global_symbols(self) -> dict[str, Any]:
        """xacro's global symbols, with ``load_yaml`` confined to the description's folder."""
        symbols = dict(self.xacro._global_symbols)
        namespace = self.xacro.NameSpace()
        dict.update(namespace, dict.items(symbols["xacro"]))
        dict.__setitem__(namespace, "load_yaml", self.confined_load_yaml)
        symbols["xacro"], symbols["load_yaml"] = namespace, self.confined_load_yaml
        return symbols

    def inside(self, filename: str, what: str) -> None:
        path = Path(self.xacro.abs_filename_spec(filename))
        if not path.resolve().is_relative_to(self.folder):
            raise Refused(what, f"reads {path}, outside the description's folder {self.folder}")

    def load_yaml(self, filename: str) -> Any:
        self.inside(str(filename), f"xacro.load_yaml({filename!r})")
        return self.original_load_yaml(filename)

    def includes(self, filename_spec: str, symbols: Any) -> Iterator[str]:
        for filename in self.original_includes(filename_spec, symbols):
            self.inside(filename, f'<xacro:include filename="{filename_spec}">')
            yield filename

    def safe_eval(self, expr: str, symbols: Any, _locals: Any = None) -> Any:
        return evaluate(expr, symbols, self.allowed, self.namespaces)

    def extension(self, text: str) -> Any:
        if text == "$(cwd)":
            raise Refused(text, "copies the working folder's path into the robot")
        sa = self.substitution_args
        if text.startswith("$(eval ") and text.endswith(")"):
            context = self.xacro.substitution_args_context
            arguments = context.setdefault("arg", {})
            names = _Scope(
                {
                    **{name: getattr(builtins, name) for name in _BUILTINS},
                    "arg": lambda name: sa.convert_value(sa._eval_arg(name, args=arguments), "auto"),
                    "dirname": lambda: sa._eval_dirname(context.get("filename")),
                    **{k: v for k, v in sa._eval_dict.items() if k not in ("env", "optenv", "find")},
                },
                _ArgumentValues(arguments, sa.convert_value),
            )
            allowed = {**self.allowed, **{id(f): f for f in names.names.values() if callable(f)}}
            return str(evaluate(text[7:-1], names, allowed))
        for command in sa._collect_args(text):
            word = command.split()[0] if command.split() else ""
            if word in ("env", "optenv", "find"):
                what = "the environment" if word != "find" else "the installed packages' folders"
                raise Refused(f"$({command})", f"copies {what} into the robot")
        return self.original_extension(text)

    @contextlib.contextmanager
    def active(self) -> Iterator[None]:
        patches = {
            "safe_eval": self.safe_eval,
            "eval_extension": self.extension,
            "get_include_files": self.includes,
            "_global_symbols": self.symbols,
        }
        saved = {name: getattr(self.xacro, name) for name in patches}
        for name, value in patches.items():
            setattr(self.xacro, name, value)
        try:
            yield
        finally:
            for name, value in saved.items():
                setattr(self.xacro, name, value)


class _ArgumentValues:
    """xacro arguments as ``$(eval)`` sees them: typed from their text."""

    def __init__(self, arguments: Mapping[str, str], convert: Callable[[str, str], Any]) -> None:
        self.arguments, self.convert = arguments, convert

    def __getitem__(self, key: str) -> Any:
        return self.convert(self.arguments[key], "auto")


@contextlib.contextmanager
def data_only(xacro: ModuleType, path: Path) -> Iterator[None]:
    """Expand xacro files as data while active (the caller holds the xacro lock).

    Args:
        xacro: the xacro module.
        path: the description's top file; its folder is the only one files are read from.

    Yields:
        Nothing: xacro, restricted, until the block ends.

    Raises:
        UnsafeXacro: (from the expansion) for a construct that would run code, read the environment or
            read a file outside the folder, naming the file and the construct.
    """
    sandbox = _Sandbox(xacro, path.parent)
    try:
        with sandbox.active():
            yield
    except Exception as exc:
        refused = _refusal(exc)
        if refused is None:
            raise
        stack = getattr(xacro, "filestack", None) or [None]
        where = refused.file or stack[-1] or str(path)
        raise UnsafeXacro(
            f"{where}: {refused.construct} {refused.reason}; a robot file is data (if you trust this file, "
            "give --trust-xacro, or trust_xacro=True)"
        ) from None


def _refusal(exc: BaseException | None) -> Refused | None:
    """The refusal an exception of xacro wraps, if any (xacro nests the cause in ``exc.exc``)."""
    seen = 0
    while exc is not None and seen < 50:
        if isinstance(exc, Refused):
            return exc
        exc = getattr(exc, "exc", None) or exc.__cause__ or exc.__context__
        seen += 1
    return None
