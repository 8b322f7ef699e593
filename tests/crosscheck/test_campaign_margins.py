"""Campaign TOML: the guidance margins and the ``[problem]`` overrides of the catalogue problem."""

from __future__ import annotations

import hashlib
import json

import pytest

from crosscheck.campaign import parse_config
from crosscheck.campaign.config import nominal_problem
from crosscheck.campaign.tasks import _landing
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
    cfg = parse_config({"campaign": {"seed": 7}})
    d = cfg.as_dict()
    for k in ("samples", "chunk_size", "problem_overrides"):
        d.pop(k)
    for k in ("thrust_margin", "propellant_reserve"):
        d["guidance"].pop(k)
    old = hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()[:16]
    assert cfg.fingerprint() == old
    margin = parse_config({"campaign": {"seed": 7}, "guidance": {"thrust_margin": 0.05}})
    roomy = parse_config({"campaign": {"seed": 7}, "problem": {"vehicle": {"dry_mass": 1455.0}}})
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
