"""Schema of a campaign file (TOML), see host_sim/campaigns/ and docs/campaigns.md."""
from __future__ import annotations

from typing import Annotated

from pydantic import Field

from .common import Range, Strict


class Sampling(Strict):
    """[sampling]: what varies from run to run (each run draws its own, from the seed)."""

    stress: Annotated[float, Field(ge=1.0)] = 1.0   # parameter ranges widened about their centre
    # (a draw that is then no plant the law can control is counted, not run: see
    # host_sim.campaign.draws.physical)
    x0_spread: list[Annotated[float, Field(ge=0)]] = []  # +- around the scenario's x0, per state
    disturbance_scale: Range = [1.0, 1.0]   # each run's bias, sines and pulses scaled by this
    noise_seeds: bool = True                # noise streams per run (else the scenario's)
    reference_scale: Range = [1.0, 1.0]     # each run's reference amplitudes scaled by this
    measurement_noise: list[Annotated[float, Field(ge=0)]] | None = None  # +- per state the
    # controller sees, instead of the scenario's [disturbance] measurement_noise


class Criteria(Strict):
    """[criteria]: when a run passes."""

    s_factor: Annotated[float, Field(gt=0)] = 1.0     # |S| <= s_factor S_LIM after transient
    tracking_target: bool = True  # RMS e after the transient <= the plant file's [target]
    no_numeric_fault: bool = True
    no_clamp: bool = False
    max_limited_share: Annotated[float, Field(ge=0, le=1)] = 1.0  # of periods with u at a limit


class CampaignFile(Strict):
    """A whole campaign file."""

    name: str
    scenario: str                 # relative to the campaign file; its plant must be a file
    case: str
    params: str | None = None     # a PARAMS.json instead of the scenario's
    runs: Annotated[int, Field(ge=1, le=1_000_000)]
    seed: Annotated[int, Field(ge=0)] = 0
    duration_s: Annotated[float, Field(gt=0)] | None = None   # instead of the scenario's
    transient_s: Annotated[float, Field(ge=0)] | None = None  # likewise
    worst: Annotated[int, Field(ge=0, le=100)] = 5             # worst runs kept as scenarios
    sampling: Sampling = Sampling()
    criteria: Criteria = Criteria()
