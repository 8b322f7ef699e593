"""guidance.direct: transcriptions of an OptimalControlProblem to an NLP solved by IPOPT."""

__all__: list[str] = []
