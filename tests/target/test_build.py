"""`make target` builds the image with the configuration asked for, never a stale one."""
from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def _make(tgt: Path, *args: str) -> None:
    subprocess.run(["make", "-s", "-C", str(REPO), f"TGT={tgt}", *args, f"{tgt}/rbfctl.elf"],
                   check=True, capture_output=True, text=True)


def _source(tgt: Path) -> str:
    return (tgt / "fw_config.c").read_text().splitlines()[0]


def test_changing_target_params_regenerates_the_configuration(tmp_path: Path) -> None:
    tgt = tmp_path / "target"
    _make(tgt)
    assert "paper.toml case adapt_sw" in _source(tgt)
    # A file older than the generated configuration must still replace it.
    p = json.loads((REPO / "host_sim" / "scenarios" / "paper_params.json").read_text())
    p["u_safe"] = 0.25
    other = tmp_path / "other.json"
    other.write_text(json.dumps(p))
    os.utime(other, (1_000_000_000, 1_000_000_000))  # 2001
    _make(tgt, f"TARGET_PARAMS={other}")
    assert str(other) in _source(tgt)
    assert ".u_safe = 0.25f" in (tgt / "fw_config.c").read_text()
    # And back to the default without naming anything.
    _make(tgt)
    assert "paper.toml case adapt_sw" in _source(tgt)
