"""numpydoc validation of every public callable's docstring (the names in each package's
``__all__``): the sections the docs site renders must be well formed.

The checked rules are the structural ones (`CHECKED`): sections known and in numpydoc's order,
every documented parameter in the signature and in its order, a one-line summary in the
imperative, well-formed ``name : type`` lines.

Coverage (issue 22, `test_every_public_callable_documents_its_parameters_and_returns`): every
public function, every public method of a public class and every public class's constructor
that takes parameters has a numpydoc ``Parameters`` section naming exactly those parameters,
and every function or method that returns something other than None has a ``Returns`` (or
``Yields``) section. Exempt, and why:

- properties (documented as attributes, they take no parameters), dunder methods and
  ``_private`` names (not API);
- the constructors of enums (``Status("...")`` looks a member up; the members are the
  documentation), of protocols (never instantiated) and of classes that inherit a builtin's
  (an exception's ``*args``: documented by Python);
- methods a public class inherits from outside these packages (``dict.get``,
  ``Exception.with_traceback``: documented by Python);
- a dataclass documents its constructor parameters, which are its fields, under
  ``Parameters`` or ``Attributes`` (a result record is read by attribute), and the fields it
  inherits from a dataclass base of these packages are documented once, with that base's
  fields (`ocp.SolveResult`'s ``status``, ``trajectory``, ... on `ocp.SolveResult`; the
  private ``_ScpOptions``'s on `guidance.convex.SCvxOptions`), rather than repeated in every
  subclass.

Whether a callable returns something is read from its return annotation (from its source when
it has none: a ``return value`` or a ``yield``).
`UNDOCUMENTED` lists, by name, the callables not yet covered: the test fails for any other
callable that misses a section, and for a listed one that no longer does (so the list only
shrinks).
"""

from __future__ import annotations

import ast
import dataclasses
import enum
import importlib
import inspect
import textwrap

import pytest

numpydoc_validate = pytest.importorskip("numpydoc.validate")
docscrape = pytest.importorskip("numpydoc.docscrape")

PACKAGES = ("ocp", "indirect", "guidance.direct", "guidance.convex", "crosscheck", "lander")
CHECKED = {
    "GL02", "GL03", "GL05", "GL06", "GL07", "GL08", "GL09", "GL10",  # layout and sections
    "SS03", "SS04", "SS05", "SS06",  # the summary line
    "PR02", "PR03", "PR05", "PR06", "PR10",  # parameters that exist, in order, well formed
    "RT02", "YD01", "SA02", "SA03", "SA04",
}  # fmt: skip


def _public_callables():
    for pkg in PACKAGES:
        module = importlib.import_module(pkg)
        for name in module.__all__:
            obj = getattr(module, name)
            if inspect.isfunction(obj) or inspect.isclass(obj):
                yield f"{obj.__module__}.{obj.__qualname__}"


def test_every_public_docstring_is_well_formed():
    names = sorted(set(_public_callables()))
    assert len(names) > 100  # the packages' public API, not an empty walk
    problems = [
        f"{name}: {code} {message}"
        for name in names
        for code, message in numpydoc_validate.validate(name)["errors"]
        if code in CHECKED
    ]
    assert problems == [], "\n".join(problems)


def _codes(func) -> set[str]:
    func.__module__ = __name__
    globals()[func.__name__] = func
    return {code for code, _ in numpydoc_validate.validate(f"{__name__}.{func.__name__}")["errors"]}


def test_the_validation_catches_a_malformed_docstring():
    def unknown_parameter(x):
        """Returns things.

        Parameters
        ----------
        x : int
        z: float
        """

    def swapped_parameters(x, y):
        """Return things.

        Parameters
        ----------
        y : int
        x : int
        """

    assert {"SS05", "PR02", "PR10"} <= _codes(unknown_parameter)
    assert "PR03" in _codes(swapped_parameters)


# --- coverage: Parameters and Returns on every public callable (issue 22) -------------------

#: the top-level names of these packages: a class's methods inherited from anywhere else are
#: documented there
_OURS = ("ocp", "indirect", "guidance", "crosscheck", "lander")

#: public callables that still miss a Parameters or Returns section (none: a name added here
#: must be completed later; the test fails for a listed name that has been completed)
UNDOCUMENTED: frozenset[str] = frozenset()


def _coverage_targets() -> dict[str, tuple[str, object, object]]:
    """``{qualified name: (kind, object, raw class attribute)}`` of every checked callable."""
    targets: dict[str, tuple[str, object, object]] = {}
    for pkg in PACKAGES:
        module = importlib.import_module(pkg)
        for name in module.__all__:
            obj = getattr(module, name)
            if inspect.isfunction(obj):
                targets[f"{obj.__module__}.{obj.__qualname__}"] = ("function", obj, None)
            elif inspect.isclass(obj):
                targets[f"{obj.__module__}.{obj.__qualname__}"] = ("class", obj, None)
                for klass in obj.__mro__:
                    if klass.__module__.split(".")[0] not in _OURS:
                        continue
                    for attr, raw in vars(klass).items():
                        if attr.startswith("_") or isinstance(raw, property):
                            continue
                        func = raw.__func__ if isinstance(raw, classmethod | staticmethod) else raw
                        if inspect.isfunction(func):
                            key = f"{func.__module__}.{func.__qualname__}"
                            targets.setdefault(key, ("method", func, raw))
    return targets


def _documented(section) -> set[str]:
    """The parameter names of a docstring section (``x, y : float`` names two; no stars)."""
    return {
        part.strip().lstrip("*")
        for entry in section
        for part in entry.name.split(",")
        if part.strip()
    }


def _constructor_parameters(cls) -> list[str] | None:
    """What a class's constructor must document, or None when it is exempt (module doc)."""
    if issubclass(cls, enum.Enum) or getattr(cls, "_is_protocol", False):
        return None
    try:
        names = list(inspect.signature(cls).parameters)
    except ValueError:  # a builtin's constructor (an exception's): documented by Python
        return None
    if dataclasses.is_dataclass(cls):
        inherited = {
            field.name
            for base in cls.__mro__[1:]
            if dataclasses.is_dataclass(base) and base.__module__.split(".")[0] in _OURS
            for field in dataclasses.fields(base)
        }
        names = [n for n in names if n not in inherited]
    return names


def _returns_something(func) -> bool:
    annotation = inspect.signature(func).return_annotation
    if annotation is inspect.Signature.empty:  # unannotated: a ``return value`` or a yield
        tree = ast.parse(textwrap.dedent(inspect.getsource(func)))
        return any(
            isinstance(node, ast.Yield | ast.YieldFrom)
            or (isinstance(node, ast.Return) and node.value is not None)
            for node in ast.walk(tree)
        )
    return annotation not in (None, "None", "NoReturn", "Never")


def _coverage_problems(kind: str, obj, raw) -> list[str]:
    problems = []
    allowed: set[str] = set()  # names a section may hold beyond the wanted ones
    if kind == "class":
        wanted = _constructor_parameters(obj)
        doc = docscrape.ClassDoc(obj, config={"show_class_members": False})
        documented = _documented(doc["Parameters"])
        if dataclasses.is_dataclass(obj):
            # fields under Attributes too, which may also name properties; inherited fields
            # may be repeated
            documented |= _documented(doc["Attributes"])
            allowed = set(inspect.signature(obj).parameters) | _documented(doc["Attributes"])
        elif not documented and "__init__" in vars(obj) and obj.__init__.__doc__:
            init_doc = docscrape.NumpyDocString(inspect.cleandoc(obj.__init__.__doc__))
            documented = _documented(init_doc["Parameters"])
    else:
        parameters = list(inspect.signature(obj).parameters)
        static = kind == "function" or isinstance(raw, staticmethod)
        wanted = parameters if static else parameters[1:]
        doc = docscrape.FunctionDoc(obj)
        documented = _documented(doc["Parameters"])
        if _returns_something(obj) and not (doc["Returns"] or doc["Yields"]):
            problems.append("no Returns section")
    if wanted:
        missing = [n for n in wanted if n not in documented]
        unknown = sorted(documented - set(wanted) - allowed)
        if not documented:
            problems.append("no Parameters section")
        elif missing or unknown:
            problems.append(f"Parameters miss {missing}, name unknown {unknown}")
    return problems


def coverage_report() -> dict[str, list[str]]:
    """``{name: problems}`` of every checked public callable (empty lists: covered)."""
    return {
        name: _coverage_problems(*target) for name, target in sorted(_coverage_targets().items())
    }


def test_every_public_callable_documents_its_parameters_and_returns():
    report = coverage_report()
    assert len(report) > 250  # functions, methods and classes: not an empty walk
    missing = sorted(name for name, problems in report.items() if problems)
    print(f"\n{len(report) - len(missing)} of {len(report)} public callables documented")
    unexpected = [f"{n}: {'; '.join(report[n])}" for n in missing if n not in UNDOCUMENTED]
    assert unexpected == [], "\n".join(unexpected)
    completed = sorted(UNDOCUMENTED - set(missing))
    assert completed == [], f"documented now, remove from UNDOCUMENTED: {completed}"


def test_the_coverage_check_catches_a_missing_section():
    def documented(x, *, y=1) -> float:
        """Add.

        Parameters
        ----------
        x : float
        y : float

        Returns
        -------
        float
        """
        return x + y

    def undocumented(x, y) -> float:
        """Add."""
        return x + y

    def partly(x, y) -> None:
        """Add.

        Parameters
        ----------
        x : float
        """

    assert _coverage_problems("function", documented, None) == []
    assert _coverage_problems("function", undocumented, None) == [
        "no Returns section",
        "no Parameters section",
    ]
    assert _coverage_problems("function", partly, None) == [
        "Parameters miss ['y'], name unknown []"
    ]
