"""What the schemas of every file kind share: the strict base model and the error messages.

Each file kind has its own module (params, scenario, training). Their models forbid unknown
keys, refuse type coercion (a string is not a number), and reject NaN and infinities. A
failure becomes one ValueError whose lines each name the file, the table, the key and what
was wrong; an unknown key also gets the closest valid key ("did you mean 'k1'?").
"""
from __future__ import annotations

import difflib
import types
import typing
from pathlib import Path
from typing import Annotated, Any, Literal, TypeVar, Union

import pydantic
from pydantic import AfterValidator, BaseModel, ConfigDict, Field, model_validator

M = TypeVar("M", bound=BaseModel)


class Strict(BaseModel):
    """Base of every table: unknown keys, coercions and non-finite numbers are errors."""

    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False, frozen=True)


def _submodels(annotation: Any) -> list[type[BaseModel]]:
    """The model classes an annotation can hold (through Optional, Union, list, dict)."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    origin = typing.get_origin(annotation)
    out: list[type[BaseModel]] = []
    if origin in (Union, types.UnionType, list, tuple, dict, typing.Annotated):
        for arg in typing.get_args(annotation):
            out.extend(_submodels(arg))
    return out


def _tag_matches(model: type[BaseModel], tag: str) -> bool:
    """True when a field of model is a Literal that admits tag (a discriminated union's tag)."""
    for f in model.model_fields.values():
        if typing.get_origin(f.annotation) is Literal and tag in typing.get_args(f.annotation):
            return True
    return False


def _walk(model: type[BaseModel], loc: tuple[Any, ...]) -> tuple[str, list[type[BaseModel]]]:
    """Follow a pydantic error location through model: the place as the file spells it
    ('cases[2].pulses[0]', 'f.lower[3]') and the tables that can stand there."""
    text = ""
    candidates = [model]
    for part in loc:
        if isinstance(part, int):
            text += f"[{part}]"
            continue
        fields = [m.model_fields[k] for m in candidates for k, f in m.model_fields.items()
                  if (f.alias or k) == part]
        if fields:
            text += ("." if text else "") + str(part)
            nxt = [s for f in fields for s in _submodels(f.annotation)]
            candidates = nxt or candidates
            continue
        # not a key: the tag of a discriminated union ('msd') or a member's class name
        tagged = [m for m in candidates if _tag_matches(m, part) or m.__name__ == part]
        candidates = tagged or candidates
    return text or "top level", candidates


def _keys_at(model: type[BaseModel], loc: tuple[Any, ...]) -> list[str]:
    """The valid keys of the table at loc (a pydantic error location) inside model."""
    keys: list[str] = []
    for m in _walk(model, loc)[1]:
        names = [f.alias or k for k, f in m.model_fields.items()]
        keys.extend(k for k in names if k not in keys)
    return keys


_CONFUSABLE = str.maketrans({"l": "1", "i": "1", "o": "0", "-": "_", " ": "_"})


def closest_key(key: str, valid: list[str]) -> str | None:
    """The valid key meant by a misspelt one: first up to case and look-alike characters
    (kl for k1, O for 0, - for _), then by difflib's similarity."""
    norm = key.lower().translate(_CONFUSABLE)
    for v in valid:
        if v.lower().translate(_CONFUSABLE) == norm:
            return v
    close = difflib.get_close_matches(key, valid, n=1, cutoff=0.5)
    return close[0] if close else None


def describe(exc: pydantic.ValidationError, model: type[BaseModel], path: Path | str) -> str:
    """One line per error: the file, where in it, and what is wrong."""
    lines = []
    for err in exc.errors():
        loc = tuple(err["loc"])
        where = _walk(model, loc)[0]
        kind = err["type"]
        if kind == "extra_forbidden":
            valid = _keys_at(model, loc[:-1])
            close = closest_key(str(loc[-1]), valid)
            hint = f"; did you mean '{close}'?" if close else ""
            table = _walk(model, loc[:-1])[0]
            lines.append(f"{path}: {table}: unknown key '{loc[-1]}'{hint} "
                         f"(valid keys: {', '.join(valid)})")
        elif kind == "missing":
            lines.append(f"{path}: {where}: missing")
        else:
            got = err.get("input")
            shown = repr(got) if not isinstance(got, (dict, list)) or len(repr(got)) < 60 \
                else type(got).__name__
            msg = err["msg"].removeprefix("Value error, ")
            lines.append(f"{path}: {where}: {msg} (got {shown})")
    return "\n".join(lines)


def validate(model: type[M], data: Any, path: Path | str) -> M:
    """data as a model instance, or ValueError with describe()'s lines."""
    try:
        return model.model_validate(data)
    except pydantic.ValidationError as exc:
        raise ValueError(describe(exc, model, path)) from None


class Reference(Strict):
    """y_d = offset + sum_j A_j sin(w_j t + p_j): the [reference] table and PARAMS.json's
    "reference" (at most 4 sines, as the firmware's REF_MAX_SINES)."""

    amplitude: Annotated[list[float], Field(max_length=4)]
    omega_rad_s: Annotated[list[float], Field(max_length=4)]
    phase_rad: Annotated[list[float], Field(max_length=4)]
    offset: float = 0.0
    comment: Any = None

    @model_validator(mode="after")
    def _same_lengths(self) -> Reference:
        n = {len(self.amplitude), len(self.omega_rad_s), len(self.phase_rad)}
        if len(n) != 1:
            raise ValueError("amplitude, omega_rad_s and phase_rad need one value per sine "
                             f"each, got {len(self.amplitude)}, {len(self.omega_rad_s)}, "
                             f"{len(self.phase_rad)}")
        return self


def ordered_pair(v: list[float]) -> list[float]:
    """A [lo, hi] range; a reversed one is an error that says so."""
    if v[0] > v[1]:
        raise ValueError(f"range [{v[0]}, {v[1]}] is reversed: write it as [low, high]")
    return v


Range = Annotated[list[float], Field(min_length=2, max_length=2), AfterValidator(ordered_pair)]
