"""`method_of`: the registered direct method that owns a result.

Below `crosscheck.methods` and the dual maps its methods call (`crosscheck.costate`,
`crosscheck.certificate`, `crosscheck.measure`, `crosscheck.comparison`, `crosscheck.scp`),
which ask it for the owner of a direct answer; `crosscheck.methods` re-exports it, its public
home. It needs only the registry (which names where the built-in methods and the wrapper of a
transcription class live) and the direct results' types.
"""

from __future__ import annotations

from typing import Any

from crosscheck.registry import METHODS, DirectMethod, transcription_method
from guidance.direct import DirectResult, TranscriptionMethod

__all__ = ["method_of"]


def method_of(result: Any) -> DirectMethod | None:
    """The direct method that owns ``result`` (its dual map applies).

    A `guidance.direct.DirectResult` of a transcription nobody registered is owned by a
    `crosscheck.methods.Transcription` of its own class: every transcription's map is its
    ``costate_map``.

    Parameters
    ----------
    result : object
        Any result (or anything else).

    Returns
    -------
    DirectMethod or None
        The registered method whose ``owns(result)`` is true, else None (an indirect result,
        a trajectory).
    """
    for m in METHODS:
        if isinstance(m, DirectMethod) and m.owns(result):
            return m
    own = (
        getattr(result.transcription, "method", None) if isinstance(result, DirectResult) else None
    )
    return transcription_method(type(own)) if isinstance(own, TranscriptionMethod) else None
