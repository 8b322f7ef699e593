"""Campaign TOML: the terminal guidance law, its fingerprint, and what it does to a campaign."""

from __future__ import annotations

from dataclasses import replace

import pytest

from lander.campaign import parse_config
from lander.campaign.config import load_config
from lander.campaign.sampling import sample_values
from lander.campaign.tasks import _landing, run_sample
from ocp.errors import ProblemDefinitionError


def test_the_terminal_law_is_read_from_the_guidance_table_and_reaches_the_loop():
    cfg = parse_config({"guidance": {"intervals": 10, "terminal": "e-guidance",
                                     "terminal_period": 0.2}})  # fmt: skip
    assert cfg.guidance.terminal == "e-guidance" and cfg.guidance.terminal_period == 0.2
    loop = _landing(cfg)
    assert loop.options.terminal == "e-guidance" and loop.options.terminal_period == 0.2
    assert parse_config({}).guidance.terminal == "open-loop"


@pytest.mark.parametrize(
    "guidance, key",
    [
        ({"terminal": "apollo"}, "guidance.terminal"),
        ({"terminal": 1}, "guidance.terminal"),
        ({"terminal_period": 0.0}, "guidance.terminal_period"),
        ({"terminal_period": "fast"}, "guidance.terminal_period"),
    ],
)
def test_bad_terminal_keys_are_rejected_by_name(guidance, key):
    with pytest.raises(ProblemDefinitionError, match=key.replace(".", r"\.")):
        parse_config({"guidance": guidance})


def test_the_terminal_law_is_in_the_fingerprint_only_when_it_flies():
    # open loop flies the samples as before: with the engine cut at the guidance's end (the
    # flights of the campaigns written before the law and the descent), same fingerprint, so
    # such a campaign resumes; the law changes the flights, and so does its period
    cut = {"descent": "engine-cut"}
    base = parse_config({"campaign": {"seed": 3}, "guidance": cut})
    explicit = parse_config(
        {
            "campaign": {"seed": 3},
            "guidance": {**cut, "terminal": "open-loop", "terminal_period": 0.5},
        }
    )
    law = parse_config({"campaign": {"seed": 3}, "guidance": {**cut, "terminal": "e-guidance"}})
    faster = parse_config(
        {
            "campaign": {"seed": 3},
            "guidance": {**cut, "terminal": "e-guidance", "terminal_period": 0.05},
        }
    )
    assert base.fingerprint() == explicit.fingerprint()
    assert len({base.fingerprint(), law.fingerprint(), faster.fingerprint()}) == 3


def test_the_descent_is_in_the_fingerprint_unless_the_engine_is_cut():
    # The descent (the default) changes the flights that end above the ground: a campaign
    # written before it does not resume into it; with the engine cut its keys are unused.
    cut = parse_config({"campaign": {"seed": 3}, "guidance": {"descent": "engine-cut"}})
    cut_rate = parse_config(
        {"campaign": {"seed": 3}, "guidance": {"descent": "engine-cut", "descent_rate": 0.5}}
    )
    default = parse_config({"campaign": {"seed": 3}})
    slower = parse_config({"campaign": {"seed": 3}, "guidance": {"descent_rate": 0.5}})
    period = parse_config({"campaign": {"seed": 3}, "guidance": {"terminal_period": 0.05}})
    assert cut.fingerprint() == cut_rate.fingerprint()
    prints = {cut.fingerprint(), default.fingerprint(), slower.fingerprint(), period.fingerprint()}
    assert len(prints) == 4


def test_the_horizon_scan_is_in_the_fingerprint_unless_empty():
    base = {"descent": "engine-cut"}
    none = parse_config({"campaign": {"seed": 3}, "guidance": {**base, "replan_scan": []}})
    default = parse_config({"campaign": {"seed": 3}, "guidance": base})
    short = parse_config({"campaign": {"seed": 3}, "guidance": {**base, "replan_scan": [1.1]}})
    assert len({none.fingerprint(), default.fingerprint(), short.fingerprint()}) == 3
    assert default.guidance.replan_scan == (0.95, 1.05, 0.9, 1.1, 1.2, 0.8)


@pytest.mark.parametrize(
    "guidance, key",
    [
        ({"descent": "fall"}, "guidance.descent"),
        ({"descent_rate": 0.0}, "guidance.descent_rate"),
        ({"descent_gain": "high"}, "guidance.descent_gain"),
        ({"descent_horizontal_gain": -1.0}, "guidance.descent_horizontal_gain"),
        ({"descent_gate_altitude": -1.0}, "guidance.descent_gate_altitude"),
        ({"descent_coast": 1}, "guidance.descent_coast"),
        ({"replan_scan": 1.1}, "guidance.replan_scan"),
        ({"replan_scan": [1.1, 0.0]}, "guidance.replan_scan"),
    ],
)
def test_bad_descent_keys_are_rejected_by_name(guidance, key):
    with pytest.raises(ProblemDefinitionError, match=key.replace(".", r"\.")):
        parse_config({"guidance": guidance})


@pytest.mark.slow
def test_the_terminal_law_does_not_lose_soft_landings_in_a_small_campaign():
    # The first 8 samples of the example campaign (seed 2026, default dispersions), flown
    # both ways. Measured on its first 100 (see docs/campaigns.md): the law lands softly more
    # often; here the claim checked is the issue's, no fewer soft landings.
    cfg = load_config("examples/campaigns/mars-min-fuel.toml")
    values = sample_values(cfg, 8)
    soft = {}
    for law in ("open-loop", "e-guidance"):
        c = replace(cfg, guidance=replace(cfg.guidance, terminal=law)).as_dict()
        rows = [run_sample(c, v) for v in values]
        assert all(r["status"] != "ERROR" for r in rows), [r["message"] for r in rows]
        assert all(r["touchdown_speed"] <= 2.0 for r in rows if r["success"])
        soft[law] = sum(bool(r["success"]) for r in rows)
    assert soft["e-guidance"] >= soft["open-loop"], soft
