"""Dispersion campaigns (top layer: may import every package; nothing imports it).

A campaign is a seeded plan of samples (Monte Carlo, Sobol or Latin hypercube), each a
closed-loop landing (`guidance.convex.ClosedLoopLanding` under a sampled `Dispersion`) or a full
crosscheck of a catalogue problem with dispersed data, run on Dask distributed, with one
Parquet row per sample written atomically in chunks, resumable, summarised in statistics and
figures. The CLI is ``lander campaign CONFIG.toml``.

>>> from lander.campaign import load_config, run_campaign, summarize
>>> frame = run_campaign(load_config("mc.toml"), out="mc-out", workers=2)  # doctest: +SKIP
>>> summarize(frame)["landing_error"]["p99"]  # doctest: +SKIP
"""

from lander.campaign.config import (
    DEFAULT_DISPERSIONS,
    KINDS,
    SAMPLINGS,
    CampaignConfig,
    CrosscheckSpec,
    DispersionSpec,
    GuidanceSpec,
    load_config,
    nominal_problem,
    parse_config,
)
from lander.campaign.engine import columns, run_campaign
from lander.campaign.sampling import DIMENSIONS, dispersion, sample_plan, sample_values
from lander.campaign.store import ChunkWriter, read_rows
from lander.campaign.summary import campaign_figures, summarize, write_report
from lander.campaign.tasks import run_sample

__all__ = [
    "DEFAULT_DISPERSIONS",
    "DIMENSIONS",
    "KINDS",
    "SAMPLINGS",
    "CampaignConfig",
    "ChunkWriter",
    "CrosscheckSpec",
    "DispersionSpec",
    "GuidanceSpec",
    "campaign_figures",
    "columns",
    "dispersion",
    "load_config",
    "nominal_problem",
    "parse_config",
    "read_rows",
    "run_campaign",
    "run_sample",
    "sample_plan",
    "sample_values",
    "summarize",
    "write_report",
]
