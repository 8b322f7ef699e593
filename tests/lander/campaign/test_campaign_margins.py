"""Campaign TOML: the guidance margins and the ``[problem]`` overrides of the catalogue problem."""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pytest

from lander.campaign import parse_config
from lander.campaign.config import nominal_problem
from lander.campaign.tasks import _landing
from ocp.errors import ProblemDefinitionError
from ocp.seed.mars import mars_min_fuel


def test_margins_are_read_from_the_guidance_table():
    cfg = parse_config({"guidance": {"thrust_margin": 0.05, "propellant_reserve": 10}})
    assert cfg.guidance.thrust_margin == 0.05 and cfg.guidance.propellant_reserve == 10.0
    assert parse_config({}).guidance.thrust_margin == 0.0


@pytest.mark.parametrize(
    "guidance, key",
    [
        ({"thrust_margin": 1.5}, "guidance.thrust_margin"),
        ({"thrust_margin": -0.01}, "guidance.thrust_margin"),
        ({"thrust_margin": True}, "guidance.thrust_margin"),
        ({"propellant_reserve": -1.0}, "guidance.propellant_reserve"),
        ({"propellant_reserve": "10"}, "guidance.propellant_reserve"),
    ],
)
def test_bad_margins_are_rejected_by_name(guidance, key):
    with pytest.raises(ProblemDefinitionError, match=key.replace(".", r"\.")):
        parse_config({"guidance": guidance})


def test_problem_table_overrides_the_catalogue_problem():
    cfg = parse_config({"problem": {"vehicle": {"dry_mass": 1455.0}, "glide_slope_deg": 80.0}})
    p, ref = nominal_problem(cfg), mars_min_fuel()
    assert p.vehicle.dry_mass == 1455.0 and p.glide_slope_deg == 80.0
    assert p.vehicle.wet_mass == ref.vehicle.wet_mass == 1905.0
    assert p.vehicle.thrust_max == ref.vehicle.thrust_max
    assert nominal_problem(parse_config({})).vehicle.dry_mass == ref.vehicle.dry_mass


@pytest.mark.parametrize(
    "problem, match",
    [
        ({"bogus": 1.0}, "bogus"),
        ({"vehicle": {"dry_mas": 1.0}}, "vehicle.dry_mas"),
        ({"vehicle": {"dry_mass": 2000.0}}, "dry_mass"),
    ],
)
def test_bad_problem_overrides_are_rejected_when_the_file_is_read(problem, match):
    with pytest.raises(ProblemDefinitionError, match=match):
        parse_config({"problem": problem})


def test_problem_overrides_need_a_landing_problem():
    with pytest.raises(ProblemDefinitionError, match="landing problem"):
        parse_config({"campaign": {"problem": "ascent"}, "problem": {"intervals": 10}})


def test_a_campaign_without_the_new_keys_keeps_its_fingerprint():
    # Campaigns written before the margins existed must still --resume: their fingerprint is
    # the hash of the fields they had (the definition of CampaignConfig.fingerprint then).
    # They cut the engine at the guidance's end: the descent, the default now, flies
    # differently (test_campaign_terminal), so they resume with descent = "engine-cut"; the
    # horizon scan before an abort changes the flights that aborted: replan_scan = [].
    cut = {"descent": "engine-cut", "replan_scan": []}
    cfg = parse_config({"campaign": {"seed": 7}, "guidance": cut})
    d = cfg.as_dict()
    for k in ("samples", "chunk_size", "problem_overrides", "crosscheck"):
        d.pop(k)
    for k in ("thrust_margin", "propellant_reserve", "max_touchdown_speed", "terminal"):
        d["guidance"].pop(k)
    d["guidance"].pop("terminal_period")
    d["guidance"].pop("terminal_tgo")
    d["guidance"].pop("replan_scan")
    for k in [k for k in d["guidance"] if k.startswith("descent")]:
        d["guidance"].pop(k)
    old = hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()[:16]
    assert cfg.fingerprint() == old
    margin = parse_config({"campaign": {"seed": 7}, "guidance": {**cut, "thrust_margin": 0.05}})
    roomy = parse_config(
        {"campaign": {"seed": 7}, "guidance": cut, "problem": {"vehicle": {"dry_mass": 1455.0}}}
    )
    assert len({cfg.fingerprint(), margin.fingerprint(), roomy.fingerprint()}) == 3


def test_the_worker_flies_the_configured_problem_and_margins():
    cfg = parse_config(
        {
            "guidance": {"intervals": 10, "thrust_margin": 0.05, "propellant_reserve": 10.0},
            "problem": {"vehicle": {"dry_mass": 1455.0}},
        }
    )
    loop = _landing(cfg)
    assert loop.problem.vehicle.dry_mass == 1455.0  # the plant's vehicle
    assert loop.planning.vehicle.dry_mass == 1465.0  # the plans keep the reserve
    assert loop.options.thrust_margin == 0.05
    assert loop.planning.vehicle.thrust_max == pytest.approx(0.95 * loop.problem.vehicle.thrust_max)


# -- crosscheck samples disperse the problem's data ----------------------------------------
LANDING_SPREAD = {
    "isp_sigma": 0.01,
    "wet_mass_sigma": 5.0,
    "thrust_max_sigma": 0.02,
    "glide_slope_sigma": 0.5,
}


def _crosscheck_config(problem="mars-min-fuel", spread=None, **campaign):
    table = {"kind": "crosscheck", "problem": problem, "seed": 3, **campaign}
    return parse_config({"campaign": table, "crosscheck": spread or {}})


def test_a_crosscheck_sample_disperses_the_landing_data():
    from lander.campaign.crosscheck_sample import crosscheck_values, dispersed_problem

    cfg = _crosscheck_config(spread=LANDING_SPREAD)
    values = crosscheck_values(cfg, 400)
    assert values[:5] == crosscheck_values(cfg, 5)  # reproducible and prefix-stable
    ref = mars_min_fuel()
    p = dispersed_problem(cfg, values[7])
    z = {k: values[7][f"z_{k}"][0] for k in ("isp", "wet_mass", "thrust_max", "glide_slope")}
    # Source: the maps of the crosscheck_sample docstring.
    assert p.vehicle.alpha == pytest.approx(ref.vehicle.alpha / (1 + 0.01 * z["isp"]), rel=1e-15)
    assert p.vehicle.wet_mass == pytest.approx(1905.0 + 5.0 * z["wet_mass"], rel=1e-15)
    assert p.vehicle.thrust_max == pytest.approx(
        ref.vehicle.thrust_max * (1 + 0.02 * z["thrust_max"]), rel=1e-15
    )
    assert p.glide_slope_deg == pytest.approx(86.0 + 0.5 * z["glide_slope"], rel=1e-15)
    assert (
        p.vehicle.dry_mass == ref.vehicle.dry_mass
        and p.vehicle.thrust_min == ref.vehicle.thrust_min
    )
    # The draws are standard normal: over 400 samples the mean is within 4 standard errors
    # of 0 and the standard deviation within 15 % of 1 (chi-square, ~4 sigma).
    wet = np.array([dispersed_problem(cfg, v).vehicle.wet_mass for v in values]) - 1905.0
    assert abs(wet.mean()) < 4 * 5.0 / np.sqrt(400)
    assert 0.85 < wet.std() / 5.0 < 1.15
    # A draw outside the problem's domain is the problem's own error (an ERROR row).
    with pytest.raises(ProblemDefinitionError, match="glide_slope_deg"):
        dispersed_problem(cfg, {**values[0], "z_glide_slope": [10.0]})  # 91 deg


def test_without_data_dispersions_the_initial_states_are_unchanged():
    from scipy.special import ndtri

    from lander.campaign.crosscheck_sample import crosscheck_values

    cfg = _crosscheck_config(crosscheck_relative_sigma=0.05)
    values = crosscheck_values(cfg, 4)
    assert set(values[0]) == {"sample", "scale_seed", "initial_state"}
    # Source: the x0 (1 + s z) map with Monte Carlo z from numpy's PCG64 (sampling.py),
    # recomputed here from its definition: a campaign written before the data dispersions
    # keeps its samples.
    x0 = np.array([1500.0, 0.0, 2000.0, -75.0, 0.0, 100.0])
    U = np.clip(np.random.default_rng(3).random((4, 6)), 1e-12, 1 - 1e-12)
    expected = x0 * (1 + 0.05 * ndtri(U))
    np.testing.assert_array_equal(np.array([v["initial_state"] for v in values]), expected)


def test_a_crosscheck_sample_disperses_the_control_bounds_of_a_general_problem():
    from lander import catalogue
    from lander.campaign.crosscheck_sample import crosscheck_values, dispersed_problem

    cfg = _crosscheck_config("regulate-hover", {"control_bound_sigma": 0.1})
    v = crosscheck_values(cfg, 3)[2]
    ref = catalogue.get("regulate-hover")
    p = dispersed_problem(cfg, v)
    z = np.asarray(v["z_control_bound"])
    np.testing.assert_allclose(p.control_lower, ref.control_lower * (1 + 0.1 * z[:2]), rtol=1e-15)
    np.testing.assert_allclose(p.control_upper, ref.control_upper * (1 + 0.1 * z[2:]), rtol=1e-15)
    np.testing.assert_array_equal(p.initial_state, v["initial_state"])


@pytest.mark.parametrize(
    "problem, spread, tables, match",
    [
        ("regulate-hover", {"isp_sigma": 0.01}, {}, "crosscheck.isp_sigma"),
        ("regulate-hover", {"parameter_sigma": 0.1}, {}, "crosscheck.parameter_sigma"),
        ("mars-min-fuel", {"control_bound_sigma": 0.1}, {}, "crosscheck.control_bound_sigma"),
        (
            "mars-min-fuel",
            {"glide_slope_sigma": 1.0},
            {"problem": {"glide_slope_deg": False}},
            "crosscheck.glide_slope_sigma",
        ),
        ("mars-min-fuel", {"isp_sigm": 0.01}, {}, "crosscheck.isp_sigm"),
        ("mars-min-fuel", {"isp_sigma": -0.01}, {}, "crosscheck.isp_sigma"),
    ],
)
def test_data_dispersions_the_problem_has_no_data_for_are_rejected(problem, spread, tables, match):
    cfg = {"campaign": {"kind": "crosscheck", "problem": problem}, "crosscheck": spread, **tables}
    with pytest.raises(ProblemDefinitionError, match=match.replace(".", r"\.")):
        parse_config(cfg)


def test_data_dispersions_need_a_crosscheck_campaign():
    with pytest.raises(ProblemDefinitionError, match="crosscheck"):
        parse_config({"crosscheck": {"isp_sigma": 0.01}})


def test_summary_counts_fallbacks_and_margin_releases():
    import pandas as pd

    from lander.campaign import summarize

    frame = pd.DataFrame(
        {
            "status": ["LANDED", "LANDED_FALLBACK", "ABORTED", "LANDED"],
            "reason": ["LANDED", "LANDED_FALLBACK", "ABORTED", "LANDED"],
            "success": [True, True, False, True],
            "fallbacks": [0, 3, 5, 0],
            "margin_releases": [0, 1, 2, 1],
            "fuel": [420.0, 425.0, 300.0, 421.0],
        }
    )
    s = summarize(frame)
    assert s["fallback_rate"] == 0.5 and s["margin_release_rate"] == 0.75
    assert s["failure_rate_by_reason"] == {"ABORTED": 0.25}
    assert s["fuel"]["mean"] == pytest.approx((420.0 + 425.0 + 421.0) / 3, rel=1e-15)


def test_rows_keep_the_data_draws_and_the_margin_releases(tmp_path):
    import pyarrow as pa

    from lander.campaign import ChunkWriter, columns, read_rows
    from lander.campaign.crosscheck_sample import crosscheck_values
    from lander.campaign.store import arrow_schema

    cfg = _crosscheck_config(spread={"isp_sigma": 0.01, "glide_slope_sigma": 0.5})
    cols = columns(cfg)
    assert cols[:5] == ["sample", "scale_seed", "initial_state", "z_isp", "z_glide_slope"]
    assert arrow_schema(cols).field("z_isp").type == pa.list_(pa.float64())
    assert "margin_releases" in columns(parse_config({}))
    # A row's draws survive the Parquet round trip (a row carries its inputs).
    values = crosscheck_values(cfg, 2)
    rows = [{**v, "status": "PASS", "success": True} for v in values]
    ChunkWriter(tmp_path, cols).write(rows)
    back = read_rows(tmp_path)
    assert [list(z) for z in back["z_isp"]] == [v["z_isp"] for v in values]


def test_guidance_table_defaults_are_closed_loop_defaults():
    """[guidance] repeats ClosedLoopOptions' fields (the config module must not import CVXPY);
    this keeps the two sets of defaults from drifting apart. The one intended difference: a
    campaign re-plans every 4 s (ClosedLoopOptions: 2 s) to keep thousands of samples cheap."""
    from dataclasses import fields

    from guidance.convex.closed_loop.options import ClosedLoopOptions
    from lander.campaign.config import GuidanceSpec

    spec, options = GuidanceSpec(), ClosedLoopOptions()
    intended = {"period": (4.0, 2.0)}
    for f in fields(spec):
        if f.name == "intervals":  # the problem's mesh, not a ClosedLoopOptions field
            continue
        ours, theirs = getattr(spec, f.name), getattr(options, f.name)
        assert (ours, theirs) == intended.get(f.name, (theirs, theirs)), f.name
