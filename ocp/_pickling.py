"""Pickling of the problems that hold CasADi expressions (private).

CasADi refuses to pickle an ``SX`` or ``MX`` on its own ("Cannot pickle SX objects without a
casadi context"): a symbol's identity only means something next to the expressions that use
it, so CasADi serialises expressions *together*, through one `casadi.StringSerializer` whose
shared-object table maps every node to one record. A problem's symbols and expressions are
therefore packed in one call of one serializer (`pack`), and unpacked by one deserializer
(`unpack`): after the round trip ``dynamics`` still depends on ``state`` (the very symbols,
not look-alikes of the same name), and a CasADi Function built from the unpickled fields
serialises to the same text as the original's, so every solver builds the same numerics.

Derived caches (`OptimalControlProblem.functions`, the PMP systems and NLP structures that
the solvers keep in weak dictionaries keyed by the problem) are not pickled; they are
rebuilt, lazily, from the fields on first use in the receiving process.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, TypeVar

import casadi as ca

__all__ = ["pack", "unpack", "restore"]

T = TypeVar("T")


def pack(groups: Sequence[Sequence[Any]]) -> str:
    """Groups of CasADi expressions (each non-empty, SX or MX alike) as one serialised text.

    One serializer for every group: a symbol shared between groups stays shared.
    """
    serializer = ca.StringSerializer()
    for expressions in groups:
        serializer.pack(list(expressions))
    return serializer.encode()


def unpack(text: str, n_groups: int) -> list[list[Any]]:
    """The ``n_groups`` groups of `pack`, in order, sharing their symbols as when packed."""
    deserializer = ca.StringDeserializer(text)
    return [list(deserializer.unpack()) for _ in range(n_groups)]


def restore(cls: type[T], fields: dict[str, Any]) -> T:
    """An instance of the frozen dataclass ``cls`` with these (already validated) fields.

    Bypasses ``__init__`` and ``__post_init__``: the fields were validated and normalised
    when the original was built, and revalidating would only cost time (the CasADi checks
    build Functions) and risk a second normalisation.
    """
    obj: T = object.__new__(cls)
    for name, value in fields.items():
        object.__setattr__(obj, name, value)
    return obj
