"""host_sim/support/files.py: how shared input files are read (the loaders' own cases are in
tests/py/test_hostile_files.py)."""
from __future__ import annotations

import pytest


def test_dotted_keys_and_huge_integers_are_named_errors(tmp_path) -> None:
    """Found by tests/fuzz/fuzz_files.py: a key of 20,000 dots nested a table per dot (tomllib
    took quadratic time, the nested dicts' repr recursed without end), and tomllib's own
    ValueError for an integer of more than 4300 digits named no file."""
    from host_sim.support import files
    p = tmp_path / "s.toml"
    p.write_text("a" + ".a" * 20000 + " = 1\n")
    with pytest.raises(ValueError, match=r"s\.toml: .*dotted keys nested 20000 deep"):
        files.load_toml(p, "scenario file")
    p.write_text("x = " + "1" * 5000 + "\n")
    with pytest.raises(ValueError, match=r"s\.toml: not valid TOML: Exceeds the limit"):
        files.load_toml(p, "scenario file")
