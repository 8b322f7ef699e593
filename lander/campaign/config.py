"""Campaign configuration: a TOML file read with `tomllib` (data only: no pickle, no eval).

::

    [campaign]
    kind = "closed-loop"          # or "crosscheck"
    problem = "mars-min-fuel"     # a catalogue name
    samples = 1000
    seed = 2026
    sampling = "monte-carlo"      # "sobol" or "latin-hypercube" (scipy.stats.qmc)
    chunk_size = 25               # rows per Parquet file

    [guidance]                    # closed loop: ClosedLoopOptions, plus the mesh
    intervals = 30
    period = 4.0
    min_horizon = 4.0
    tf_policy = "previous"
    hold = "zoh"

    thrust_margin = 0.05          # plan at rho2 (1 - 0.05): authority for the loop
    propellant_reserve = 0.0      # kg the plans keep
    max_touchdown_speed = 2.0     # m/s: faster is HARD_LANDING, not a landing
    terminal = "e-guidance"       # last min_horizon s: "open-loop" (default) or D'Souza's law
    terminal_period = 0.1         # s, the terminal law's (and the descent's) period
    terminal_tgo = "re-estimated" # the law's t_go: "plan" (default) or D'Souza's, re-estimated
    descent = "constant-rate"     # to contact after the guidance: or "engine-cut" (a fall)
    descent_rate = 1.0            # m/s held to contact
    descent_gain = 2.0            # 1/s, vertical velocity-error gain
    descent_horizontal_gain = 1.0 # 1/s
    descent_gate_altitude = 50.0  # m: below it a failed re-plan hands over to the descent
    descent_coast = true          # engine off while the descent asks for less than rho1
    replan_scan = [0.95, 1.05]    # P3 at these multiples of t_go before an abort ([]: none)

    [problem.vehicle]             # optional overrides of the catalogue problem (lander land keys)
    wet_mass = 1965.0

    [dispersions]                 # 1-sigma (normal) or bounds (uniform), SI units
    position_sigma = [20.0, 20.0, 20.0]     # m, per axis
    ...

    [crosscheck]                  # kind "crosscheck": data dispersed besides x0 (CrosscheckSpec)
    isp_sigma = 0.01

Every table and key is checked against the dataclass fields here; an unknown one is a
`ProblemDefinitionError` naming it. Defaults are `DEFAULT_DISPERSIONS`.
"""

from __future__ import annotations

import hashlib
import json
import tomllib
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

import numpy as np

from guidance.convex.closed_loop.terminal import TERMINAL_LAWS, TGO_POLICIES
from guidance.convex.closed_loop.touchdown import DESCENT_MODES
from lander import catalogue
from lander.cli.land import apply_config  # the one parser of landing overrides
from ocp.errors import ProblemDefinitionError
from ocp.landing import PoweredDescentProblem
from ocp.problem import OptimalControlProblem

__all__ = [
    "DEFAULT_DISPERSIONS",
    "KINDS",
    "SAMPLINGS",
    "CampaignConfig",
    "CrosscheckSpec",
    "DispersionSpec",
    "GuidanceSpec",
    "load_config",
    "nominal_problem",
    "parse_config",
]

KINDS = ("closed-loop", "crosscheck")
SAMPLINGS = ("monte-carlo", "sobol", "latin-hypercube")


def _number(name, v, *, lo=-np.inf, positive=False):
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v):
        raise ProblemDefinitionError(name, "a finite number", v)
    if positive and v <= 0 or v < lo:
        raise ProblemDefinitionError(name, f"a number {'> 0' if positive else f'>= {lo}'}", v)
    return float(v)


def _triple(name, v, lo=0.0):
    if not isinstance(v, (list, tuple)) or len(v) != 3:
        raise ProblemDefinitionError(name, "a list of three numbers", v)
    return tuple(_number(f"{name}[{i}]", x, lo=lo) for i, x in enumerate(v))


@dataclass(frozen=True, kw_only=True)
class DispersionSpec:
    """The distributions of a closed-loop campaign (SI units).

    ``*_sigma``: zero-mean normal, standard deviation per axis (position [m], velocity [m/s],
    pointing [rad]) or scalar (mass [kg], thrust and Isp relative errors). ``*_max``: uniform
    per axis, disturbance bias in ``[-max, max]`` [m/s^2] and gust amplitude in ``[0, max]``;
    ``gust_frequency``: uniform in ``[lo, hi]`` [rad/s], gust phase uniform in ``[0, 2 pi)``.
    ``nav_*_sigma`` are constants (the per-re-plan navigation noise of every sample).
    """

    position_sigma: tuple[float, float, float] = (20.0, 20.0, 20.0)
    velocity_sigma: tuple[float, float, float] = (1.0, 1.0, 1.0)
    mass_sigma: float = 5.0
    thrust_scale_sigma: float = 0.01
    pointing_sigma: tuple[float, float, float] = (0.002, 0.002, 0.002)
    isp_scale_sigma: float = 0.005
    disturbance_bias_max: float = 0.01
    gust_amplitude_max: float = 0.01
    gust_frequency: tuple[float, float] = (0.1, 1.0)
    nav_position_sigma: float = 1.0
    nav_velocity_sigma: float = 0.05

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            name = f"dispersions.{f.name}"
            if f.name == "gust_frequency":
                if not isinstance(v, (list, tuple)) or len(v) != 2:
                    raise ProblemDefinitionError(name, "[lo, hi] in rad/s", v)
                lo, hi = (_number(name, x, lo=0.0) for x in v)
                if hi < lo:
                    raise ProblemDefinitionError(name, "lo <= hi", v)
                v = (lo, hi)
            elif isinstance(f.default, tuple):
                v = _triple(name, v)
            else:
                v = _number(name, v, lo=0.0)
            object.__setattr__(self, f.name, v)


#: The default dispersions (``DispersionSpec()``), used when the file has no [dispersions].
DEFAULT_DISPERSIONS = DispersionSpec()


@dataclass(frozen=True, kw_only=True)
class GuidanceSpec:
    """Closed-loop guidance settings: mesh ``intervals`` and `ClosedLoopOptions` fields
    (``thrust_margin``: plan at ``rho2 (1 - margin)``; ``propellant_reserve`` [kg]: plan to
    land with that much left; see `guidance.convex.planning_problem`; ``descent*``: the
    terminal descent to contact, `guidance.convex.closed_loop.touchdown`)."""

    intervals: int = 30
    period: float = 4.0
    min_horizon: float = 4.0
    tf_policy: str = "previous"
    hold: str = "zoh"
    thrust_margin: float = 0.0
    propellant_reserve: float = 0.0
    max_touchdown_speed: float = 2.0
    terminal: str = "open-loop"
    terminal_period: float = 0.1
    terminal_tgo: str = "plan"
    descent: str = "constant-rate"
    descent_rate: float = 1.0
    descent_gain: float = 2.0
    descent_horizontal_gain: float = 1.0
    descent_gate_altitude: float = 50.0
    descent_coast: bool = True
    replan_scan: tuple[float, ...] = (0.95, 1.05, 0.9, 1.1, 1.2, 0.8)

    def __post_init__(self) -> None:
        scan = self.replan_scan
        if not isinstance(scan, (list, tuple)):
            raise ProblemDefinitionError("guidance.replan_scan", "a list of factors > 0", scan)
        scan = tuple(
            _number(f"guidance.replan_scan[{i}]", s, positive=True) for i, s in enumerate(scan)
        )
        object.__setattr__(self, "replan_scan", scan)
        if self.terminal_tgo not in TGO_POLICIES:
            raise ProblemDefinitionError(
                "guidance.terminal_tgo", f"one of {TGO_POLICIES}", self.terminal_tgo
            )
        if self.descent not in DESCENT_MODES:
            raise ProblemDefinitionError(
                "guidance.descent", f"one of {DESCENT_MODES}", self.descent
            )
        if not isinstance(self.descent_coast, bool):
            raise ProblemDefinitionError(
                "guidance.descent_coast", "true or false", self.descent_coast
            )
        for name in ("descent_rate", "descent_gain", "descent_horizontal_gain"):
            v = _number(f"guidance.{name}", getattr(self, name), positive=True)
            object.__setattr__(self, name, v)
        object.__setattr__(
            self,
            "descent_gate_altitude",
            _number("guidance.descent_gate_altitude", self.descent_gate_altitude, lo=0.0),
        )

        if self.terminal not in TERMINAL_LAWS:
            raise ProblemDefinitionError(
                "guidance.terminal", f"one of {TERMINAL_LAWS}", self.terminal
            )
        object.__setattr__(
            self,
            "terminal_period",
            _number("guidance.terminal_period", self.terminal_period, positive=True),
        )
        object.__setattr__(
            self,
            "max_touchdown_speed",
            _number("guidance.max_touchdown_speed", self.max_touchdown_speed, positive=True),
        )
        for name in ("thrust_margin", "propellant_reserve"):
            v = _number(f"guidance.{name}", getattr(self, name), lo=0.0)
            if name == "thrust_margin" and v >= 1:
                raise ProblemDefinitionError("guidance.thrust_margin", "a fraction in [0, 1)", v)
            object.__setattr__(self, name, v)
        if isinstance(self.intervals, bool) or not isinstance(self.intervals, int):
            raise ProblemDefinitionError("guidance.intervals", "an integer >= 2", self.intervals)
        if self.intervals < 2:
            raise ProblemDefinitionError("guidance.intervals", "an integer >= 2", self.intervals)
        object.__setattr__(self, "period", _number("guidance.period", self.period, positive=True))
        object.__setattr__(
            self, "min_horizon", _number("guidance.min_horizon", self.min_horizon, lo=0.0)
        )


@dataclass(frozen=True, kw_only=True)
class CrosscheckSpec:
    """What else a ``kind = "crosscheck"`` sample disperses besides the initial state (all 0:
    nothing). Zero-mean normal, one plan column per dispersed number
    (`lander.campaign.crosscheck_sample`).

    Landing problems: ``isp_sigma`` (relative Isp error), ``wet_mass_sigma`` [kg],
    ``thrust_max_sigma`` (relative error of rho2), ``glide_slope_sigma`` [deg].
    Optimal control problems: ``parameter_sigma`` (relative, per parameter value) and
    ``control_bound_sigma`` (relative, per finite control bound).
    """

    isp_sigma: float = 0.0
    wet_mass_sigma: float = 0.0
    thrust_max_sigma: float = 0.0
    glide_slope_sigma: float = 0.0
    parameter_sigma: float = 0.0
    control_bound_sigma: float = 0.0

    def __post_init__(self) -> None:
        for f in fields(self):
            v = _number(f"crosscheck.{f.name}", getattr(self, f.name), lo=0.0)
            object.__setattr__(self, f.name, v)


@dataclass(frozen=True, kw_only=True)
class CampaignConfig:
    """A whole campaign: what a sample is, how many, how they are drawn.

    ``kind="crosscheck"`` runs `lander.runner.crosscheck_problem` on the catalogue problem
    with its initial state dispersed by ``crosscheck_relative_sigma`` (relative, per entry;
    the problem's other data are kept) and records the verdict and the cost gap.
    """

    kind: str = "closed-loop"
    problem: str = "mars-min-fuel"
    samples: int = 100
    seed: int = 0
    sampling: str = "monte-carlo"
    chunk_size: int = 25
    crosscheck_relative_sigma: float = 0.05
    crosscheck_intervals: int = 100  # the runner's default: coarser meshes measure inconclusive
    guidance: GuidanceSpec = field(default_factory=GuidanceSpec)
    dispersions: DispersionSpec = field(default_factory=DispersionSpec)
    problem_overrides: dict = field(default_factory=dict)
    crosscheck: CrosscheckSpec = field(default_factory=CrosscheckSpec)

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ProblemDefinitionError("campaign.kind", f"one of {KINDS}", self.kind)
        if self.sampling not in SAMPLINGS:
            raise ProblemDefinitionError("campaign.sampling", f"one of {SAMPLINGS}", self.sampling)
        for name in ("samples", "chunk_size", "seed", "crosscheck_intervals"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < (0 if name == "seed" else 1):
                raise ProblemDefinitionError(f"campaign.{name}", "a positive integer", v)
        _number("campaign.crosscheck_relative_sigma", self.crosscheck_relative_sigma, lo=0.0)
        catalogue.entry(self.problem)  # raises naming the problem when unknown
        if not isinstance(self.problem_overrides, dict):
            raise ProblemDefinitionError("problem", "a [problem] table", self.problem_overrides)
        if self.problem_overrides:
            nominal_problem(self)  # every override checked now, not on a worker
        if not isinstance(self.crosscheck, CrosscheckSpec):
            raise ProblemDefinitionError("crosscheck", "a [crosscheck] table", self.crosscheck)
        if any(v > 0 for v in asdict(self.crosscheck).values()):
            if self.kind != "crosscheck":
                raise ProblemDefinitionError(
                    "crosscheck", 'no [crosscheck] dispersions unless kind = "crosscheck"', "set"
                )
            data_dimensions(self, nominal_problem(self))  # a key the problem has no data for

    def as_dict(self) -> dict:
        return asdict(self)

    def fingerprint(self) -> str:
        """SHA-256 of everything that defines the samples except their number (a Monte Carlo
        or Sobol plan's first n samples do not depend on how many follow)."""
        d = self.as_dict()
        if self.sampling != "latin-hypercube":
            d.pop("samples")
        d.pop("chunk_size")
        # Fields added after the first campaigns, at their defaults, are left out so that a
        # campaign written before them still resumes (its samples are the same).
        if not d["problem_overrides"]:
            d.pop("problem_overrides")
        if not any(d["crosscheck"].values()):
            d.pop("crosscheck")
        for name in ("thrust_margin", "propellant_reserve"):
            if d["guidance"][name] == 0.0:
                d["guidance"].pop(name)
        # the touchdown limit classifies a flight, it does not change it: no new samples
        d["guidance"].pop("max_touchdown_speed")
        # the terminal law changes the flights; flown open loop (the default) it is unused; the
        # descent changes the flights that end above the ground (and, below its gate, the
        # failed re-plans); the engine cut is the flight of the campaigns written before it.
        # terminal_period is the period of both. A campaign written before either keeps its
        # fingerprint.
        gd = d["guidance"]
        if gd["terminal"] == "open-loop" or gd["terminal_tgo"] == "plan":
            gd.pop("terminal_tgo")  # unused, or the law as it was before the re-estimate
        if gd["terminal"] == "open-loop":
            gd.pop("terminal")
        if gd["descent"] == "engine-cut":
            for name in [k for k in gd if k.startswith("descent")]:
                gd.pop(name)
        if "terminal" not in gd and "descent" not in gd:
            gd.pop("terminal_period")
        # the horizon scan changes only flights that would have aborted; none: as before
        gd["replan_scan"] = list(gd["replan_scan"])
        if not gd["replan_scan"]:
            gd.pop("replan_scan")
        return hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()[:16]


def nominal_problem(config: CampaignConfig):
    """The campaign's problem: the catalogue entry with the ``[problem]`` overrides applied.

    ``[problem]`` takes the keys of ``lander land --config`` (`lander.cli.land.apply_config`:
    problem fields and a ``[problem.vehicle]`` table), for landing problems only, e.g. a larger
    propellant load ``[problem.vehicle] wet_mass = 1965.0``.
    """
    problem = catalogue.get(config.problem)
    if not config.problem_overrides:
        return problem
    if not isinstance(problem, PoweredDescentProblem):
        raise ProblemDefinitionError(
            "problem", "no [problem] table unless campaign.problem is a landing problem", problem
        )
    return apply_config(problem, config.problem_overrides)


def _bounds(problem: OptimalControlProblem) -> np.ndarray:
    """The control bounds [lower, upper] (2 n_u,), inf where absent."""
    n_u = problem.n_u
    lo = problem.control_lower if problem.control_lower is not None else np.full(n_u, -np.inf)
    hi = problem.control_upper if problem.control_upper is not None else np.full(n_u, np.inf)
    return np.concatenate([np.asarray(lo, float).ravel(), np.asarray(hi, float).ravel()])


def data_dimensions(config: CampaignConfig, problem) -> list[tuple[str, int]]:
    """``(name, size)`` of the dispersed data beyond the initial state, in plan-column order.

    Raises `ProblemDefinitionError` naming a ``crosscheck.*`` key that the problem has no data
    for (a landing key on a general problem, a glide slope on a problem without one).
    """
    spec = config.crosscheck
    landing = ("isp_sigma", "wet_mass_sigma", "thrust_max_sigma", "glide_slope_sigma")
    general = ("parameter_sigma", "control_bound_sigma")
    own, other = (
        (landing, general) if isinstance(problem, PoweredDescentProblem) else (general, landing)
    )
    for key in other:
        if getattr(spec, key) > 0:
            kind = "a landing" if key in landing else "an OptimalControlProblem"
            raise ProblemDefinitionError(f"crosscheck.{key}", f"{kind} problem", config.problem)
    if isinstance(problem, PoweredDescentProblem):
        if spec.glide_slope_sigma > 0 and problem.glide_slope_deg is None:
            raise ProblemDefinitionError(
                "crosscheck.glide_slope_sigma", "a problem with a glide slope", config.problem
            )
        return [(k, 1) for k in own if getattr(spec, k) > 0]
    sizes = {
        "parameter_sigma": problem.n_p,
        "control_bound_sigma": int(np.isfinite(_bounds(problem)).sum()),
    }
    for k in own:
        if getattr(spec, k) > 0 and sizes[k] == 0:
            what = "parameters" if k == "parameter_sigma" else "finite control bounds"
            raise ProblemDefinitionError(
                f"crosscheck.{k}", f"a problem with {what}", config.problem
            )
    sizes["control_bound_sigma"] = _bounds(problem).size  # one column per bound, inf or not
    return [(k, sizes[k]) for k in own if getattr(spec, k) > 0]


def _table(cfg: dict, name: str, cls) -> dict:
    sub = cfg.get(name, {})
    if not isinstance(sub, dict):
        raise ProblemDefinitionError(name, f"a [{name}] table", sub)
    known = {f.name for f in fields(cls)} - {
        "guidance",
        "dispersions",
        "problem_overrides",
        "crosscheck",
    }
    unknown = sorted(set(sub) - known)
    if unknown:
        raise ProblemDefinitionError(
            f"{name}.{unknown[0]}",
            f"a key of [{name}] among {sorted(known)}",
            f"unknown key(s) {', '.join(unknown)}",
        )
    return sub


def parse_config(cfg: dict) -> CampaignConfig:
    """A `CampaignConfig` from the dict of a parsed TOML file (unknown keys rejected)."""
    unknown = sorted(set(cfg) - {"campaign", "guidance", "dispersions", "problem", "crosscheck"})
    if unknown:
        raise ProblemDefinitionError(
            unknown[0],
            "tables [campaign], [guidance], [dispersions], [problem], [crosscheck]",
            "an unknown table or key",
        )
    camp = _table(cfg, "campaign", CampaignConfig)
    guid = _table(cfg, "guidance", GuidanceSpec)
    disp = _table(cfg, "dispersions", DispersionSpec)
    cross = _table(cfg, "crosscheck", CrosscheckSpec)
    prob = cfg.get("problem", {})
    return CampaignConfig(
        **camp,
        guidance=GuidanceSpec(**guid),
        dispersions=DispersionSpec(**disp),
        problem_overrides=prob,
        crosscheck=CrosscheckSpec(**cross),
    )


def load_config(path: str | Path) -> CampaignConfig:
    """Read a TOML campaign file (`parse_config`)."""
    try:
        with open(path, "rb") as fh:
            cfg = tomllib.load(fh)
    except OSError as err:
        raise ProblemDefinitionError("CONFIG", "a readable TOML file", str(err)) from None
    except tomllib.TOMLDecodeError as err:
        raise ProblemDefinitionError("CONFIG", "valid TOML", str(err)) from None
    return parse_config(cfg)


def config_from_dict(d: dict) -> CampaignConfig:
    """Inverse of `CampaignConfig.as_dict` (used to ship the config to workers as data)."""
    return CampaignConfig(
        **{k: v for k, v in d.items() if k not in ("guidance", "dispersions", "crosscheck")},
        guidance=GuidanceSpec(**d["guidance"]),
        dispersions=DispersionSpec(**d["dispersions"]),
        crosscheck=CrosscheckSpec(**d.get("crosscheck", {})),
    )
