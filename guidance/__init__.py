"""guidance: direct methods (NLP transcriptions solved by IPOPT; convex SOCPs solved by Clarabel).

Note: ``guidance`` is also the import name of an unrelated PyPI package; this one ships in the
distribution ``lander-guidance``.
"""

__all__: list[str] = []
