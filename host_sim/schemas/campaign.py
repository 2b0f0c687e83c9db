"""Schema of a campaign file (TOML), see host_sim/campaigns/ and docs/campaigns.md."""
from __future__ import annotations

from typing import Annotated

from pydantic import AfterValidator, Field, ValidationInfo, field_validator

from .common import Strict, ordered_pair
from .params import FLT_MAX
from .scenario import MAX_DURATION_S, Duration, FileStem, PathText, before_the_end

MAX_RUNS = 1_000_000
MAX_STRESS = 100.0   # ranges widened at most 100 times about their centres
MAX_SCALE = 1e6      # disturbance and reference scaled by at most this


def _stress(v: float) -> float:
    if v > MAX_STRESS:
        raise ValueError(f"at most {MAX_STRESS:g} (the parameter ranges widened that many "
                         "times about their centres)")
    return v


def _scale(v: float) -> float:
    if abs(v) > MAX_SCALE:
        raise ValueError(f"a scale of at most {MAX_SCALE:g} in size")
    return v


def _spread(v: float) -> float:
    if v > FLT_MAX:
        raise ValueError("beyond single precision, which the controller sees the state in "
                         f"(at most {FLT_MAX:.6g})")
    return v + 0.0  # -0.0 as 0.0: numpy's uniform(-w, w) refuses high < low by sign


Scale = Annotated[list[Annotated[float, AfterValidator(_scale)]],
                  Field(min_length=2, max_length=2), AfterValidator(ordered_pair)]
Spread = Annotated[float, Field(ge=0), AfterValidator(_spread)]


class Sampling(Strict):
    """[sampling]: what varies from run to run (each run draws its own, from the seed)."""

    # parameter ranges widened about their centre (a draw that is then no plant the law can
    # control is counted, not run: see host_sim.campaign.draws.physical)
    stress: Annotated[float, Field(ge=1.0), AfterValidator(_stress)] = 1.0
    x0_spread: Annotated[list[Spread], Field(max_length=4)] = []  # +- around x0, per state
    disturbance_scale: Scale = [1.0, 1.0]   # each run's bias, sines and pulses scaled by this
    noise_seeds: bool = True                # noise streams per run (else the scenario's)
    reference_scale: Scale = [1.0, 1.0]     # each run's reference amplitudes scaled by this
    # +- per state the controller sees, instead of the scenario's [disturbance]
    # measurement_noise
    measurement_noise: Annotated[list[Spread], Field(max_length=4)] | None = None


class Criteria(Strict):
    """[criteria]: when a run passes."""

    s_factor: Annotated[float, Field(gt=0)] = 1.0     # |S| <= s_factor S_LIM after transient
    tracking_target: bool = True  # RMS e after the transient <= the plant file's [target]
    no_numeric_fault: bool = True
    no_clamp: bool = False
    max_limited_share: Annotated[float, Field(ge=0, le=1)] = 1.0  # of periods with u at a limit


class CampaignFile(Strict):
    """A whole campaign file."""

    name: FileStem                # the default output folder is out/campaign/<name>
    scenario: PathText            # relative to the campaign file; its plant must be a file
    case: str
    params: PathText | None = None  # a PARAMS.json instead of the scenario's
    runs: Annotated[int, Field(ge=1, le=MAX_RUNS)]
    seed: Annotated[int, Field(ge=0)] = 0
    duration_s: Duration | None = None   # instead of the scenario's
    transient_s: Annotated[float, Field(ge=0, le=MAX_DURATION_S)] | None = None  # likewise
    worst: Annotated[int, Field(ge=0, le=100)] = 5             # worst runs kept as scenarios
    sampling: Sampling = Sampling()
    criteria: Criteria = Criteria()

    @field_validator("transient_s")
    @classmethod
    def _transient_before_the_end(cls, v: float | None, info: ValidationInfo) -> float | None:
        if v is not None:
            before_the_end(v, info.data.get("duration_s"))
        return v
