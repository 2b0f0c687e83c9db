"""Property: the C loader and the Python loader agree on mutated PARAMS.json texts.

For every text: what the C loader accepts, the Python loader's own checks (strict JSON and
the schema) accept too; and where those accept a text the C loader rejects, the C loader's
reason is one of ctl_validate()'s (a semantic fault the Python side leaves to the firmware).
"""
from __future__ import annotations

import re

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import REPO
from host_sim.sil import params as params_mod
from host_sim.sil.native import firmware_verdict

GOOD = REPO / "tests" / "corpus" / "params" / "good"
SEEDS = [p.read_bytes() for p in sorted(GOOD.glob("*.json"))]
# a number in a value position (after ': ', '[' or ', '), not a digit inside a string
NUMBER = re.compile(rb"(?<=[:,] )-?[0-9][0-9.eE+\-]*|(?<=\[)-?[0-9][0-9.eE+\-]*")
TRICKY = [b"01", b"-01", b"1.", b".5", b"+1", b"1e", b"1e+", b"0x1", b"1.e3", b"-", b"00",
          b"1E400", b"-0", b"2.0", b"1e-50", b"3.5e38", b"NaN", b"Infinity", b"1_0"]
KEY = re.compile(rb'"[a-z_0-9]+": [^,{}\[\]]+')
SEMANTIC = ("ctl_validate code", "reference: the reference")


@st.composite
def mutated(draw: st.DrawFn) -> bytes:
    """A good file with one to three edits of the kinds that separated the loaders before."""
    text = bytearray(draw(st.sampled_from(SEEDS)))
    for _ in range(draw(st.integers(1, 3))):
        kind = draw(st.sampled_from(["number", "duplicate", "insert", "delete", "escape"]))
        if kind == "number":
            spans = [m.span() for m in NUMBER.finditer(text)]
            a, b = draw(st.sampled_from(spans))
            text[a:b] = draw(st.sampled_from(TRICKY) | st.from_regex(
                rb"\A[-+]?[0-9.]{0,4}([eE][-+]?[0-9]{0,3})?\Z"))
        elif kind == "duplicate":
            spans = [m.span() for m in KEY.finditer(text)]
            a, b = draw(st.sampled_from(spans))
            text[b:b] = b", " + bytes(text[a:b])
        elif kind == "insert":
            at = draw(st.integers(0, len(text)))
            text[at:at] = draw(st.binary(min_size=1, max_size=3))
        elif kind == "delete":
            at = draw(st.integers(0, max(len(text) - 1, 0)))
            del text[at:at + draw(st.integers(1, 4))]
        else:
            at = text.find(b'"', draw(st.integers(0, len(text))))
            if at >= 0:
                text[at + 1:at + 1] = draw(st.sampled_from(
                    [b"\\u0000", b"\\ud800", b"\\udc00x", b"\\q", b"\t", b"\\u00e9", b"\xc3\x28"]))
    return bytes(text)


def _schema_verdict(data: bytes) -> str | None:
    try:
        params_mod.parse(data, "mutant", firmware_check=False)
    except ValueError as exc:
        return str(exc)
    return None


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated())
def test_the_loaders_agree(data: bytes) -> None:
    c_says = firmware_verdict(data)
    py_says = _schema_verdict(data)
    if c_says is None:
        assert py_says is None, f"C accepted, Python rejected: {py_says}"
    elif py_says is None:
        assert any(s in c_says for s in SEMANTIC), f"C rejected a well-formed file: {c_says}"

