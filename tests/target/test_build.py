"""`make target` builds the image with the configuration asked for, never a stale one."""
from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import pytest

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


def test_a_configuration_the_firmware_rejects_builds_no_image(tmp_path: Path) -> None:
    """S_LIM < Phi used to build an image that halted at boot; a missing file got make's
    'No rule to make target'. Both now fail the build with the reason."""
    tgt = tmp_path / "target"
    bad = REPO / "tests" / "corpus" / "params" / "bad_semantic" / "s_lim_below_phi.json"
    missing = tmp_path / "none.json"
    for params, message in ((bad, "s_lim: s_lim must be > phi (ctl_validate code -7)"),
                            (missing, f"{missing}: no such parameter file")):
        proc = subprocess.run(["make", "-s", "-C", str(REPO), f"TGT={tgt}",
                               f"TARGET_PARAMS={params}", f"{tgt}/rbfctl.elf"],
                              capture_output=True, text=True)
        assert proc.returncode != 0
        assert message in proc.stderr
        assert "No rule to make target" not in proc.stderr
        assert not (tgt / "rbfctl.elf").exists() and not (tgt / "fw_config.c").exists()


def test_a_deep_target_params_path_stays_out_of_the_image(tmp_path: Path) -> None:
    """make target TARGET_PARAMS=PATH used to compile the path into the image (the boot
    banner's name of the configuration: a 151-character path pushed the flash over its
    budget). Only the file name is kept (tools/target/make_config.py): from a PARAMS.json
    more than 200 characters deep the image holds no part of its directory, and its flash is
    the same, to the byte, as the image's from a short path to the same file name."""
    text = (REPO / "host_sim" / "scenarios" / "paper_params.json").read_text()
    short = tmp_path / "s" / "paper_params.json"
    deep = tmp_path.joinpath(*(f"deep-directory-{i:02d}-of-a-long-path" for i in range(8)),
                             "paper_params.json")
    assert len(str(deep)) >= 200
    images: dict[Path, bytes] = {}
    flash: dict[Path, int] = {}
    for params in (short, deep):
        params.parent.mkdir(parents=True)
        params.write_text(text)
        tgt = tmp_path / f"target-{params.parent.name}"
        proc = subprocess.run(["make", "-s", "-C", str(REPO), f"TGT={tgt}",
                               f"TARGET_PARAMS={params}", "target"], capture_output=True,
                              text=True)
        assert proc.returncode == 0, proc.stdout + proc.stderr
        assert str(params) in _source(tgt)  # the configuration asked for was compiled in
        images[params] = (tgt / "rbfctl.bin").read_bytes()
        flash[params] = json.loads((tgt / "report.json").read_text())["flash_bytes"]
    image = images[deep]
    assert b"paper_params.json" in image  # the banner's file name: the search finds strings
    for part in (str(deep.parent), str(tmp_path), "deep-directory-", "of-a-long-path"):
        assert part.encode() not in image, part
    assert flash[deep] == flash[short], (flash[deep], flash[short])
    assert len(image) == len(images[short])


@pytest.mark.parametrize("name", ["cruise", "msd", "dcmotor3", "twomass", "heater", "maglev"])
def test_the_image_builds_within_budget_for_every_order(tmp_path: Path, name: str) -> None:
    """make target with a controller designed for a library plant of each order 1..4, and
    the one-sided heater: the report (which fails the build over a budget) passes, and the
    image's configuration has the design's actuator range."""
    import sys
    sys.path.insert(0, str(REPO))
    from host_sim.design.designer import train
    from host_sim.plant import plantfile
    from host_sim.sil import params as params_mod
    params = train(plantfile.find(name)).params
    p = tmp_path / f"{name}.json"
    params_mod.save(params, p)
    tgt = tmp_path / "target"
    proc = subprocess.run(["make", "-s", "-C", str(REPO), f"TGT={tgt}", f"TARGET_PARAMS={p}",
                           "target"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    report = json.loads((tgt / "report.json").read_text())
    assert report["flash_bytes"] < 1024 * 1024 and report["tick_stack_bytes"] < 1024
    assert report["xcp_seeds"].startswith("the RNG peripheral")  # the report names the source
    config = (tgt / "fw_config.c").read_text()
    assert f".order = {params['order']}U" in config
    sys.path.insert(0, str(REPO / "tools" / "target"))
    from cinit import f32
    assert f".u_min = {f32(params['actuator'].get('u_min', -params['actuator']['u_max']))}" \
        in config


def test_pil_of_your_own_plant_file(tmp_path: Path) -> None:
    """make pil PLANT=FILE: a plant file outside the library (here a copy of the levitated
    ball, no [design] table) designed, its first 2 s replayed on the emulated Cortex-M4F,
    every output within tolerance of the host build."""
    plant = tmp_path / "myball.toml"
    plant.write_text((REPO / "host_sim" / "plants" / "maglev.toml").read_text()
                     .replace('name = "maglev"', 'name = "myball"'))
    tgt = tmp_path / "target"
    proc = subprocess.run(["make", "-s", "-C", str(REPO), f"TGT={tgt}", f"PLANT={plant}", "pil"],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    out = proc.stdout + proc.stderr  # the image reports on the emulator's console
    assert "2000 steps of plant myball.toml (discrete switching)" in out
    assert "on the Cortex-M4F, 0 outputs out of tolerance" in out
    assert "== pil own" in out and "== pil paper" not in out
