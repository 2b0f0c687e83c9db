"""A design folder holds what its scenario names: the plant file is copied in beside it and
named relative to the scenario's own folder, so the folder works after it is copied or moved,
from any working directory."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

from conftest import REPO
from host_sim.design.designer import design
from host_sim.plant import plantfile
from host_sim.sil import scenario

HEATER = (REPO / "host_sim" / "plants" / "heater.toml").read_text(encoding="utf-8")


def test_a_copied_design_folder_runs_from_another_folder(tmp_path) -> None:
    src = tmp_path / "plants" / "my_heater.toml"  # a plant file outside the design folder
    src.parent.mkdir()
    src.write_text(HEATER.replace("duration_s = 60.0", "duration_s = 12.0"))
    s = design(plantfile.find(str(src)), tmp_path / "work" / "design", progress=False)
    folder = Path(s["scenario"]).parent
    kept = folder / "heater_plant.toml"
    assert Path(s["plant_file"]) == kept and kept.read_text() == src.read_text()
    text = Path(s["scenario"]).read_text()
    assert tomllib.loads(text)["plant"]["file"] == "heater_plant.toml"
    assert "relative to this file's folder" in text
    moved = tmp_path / "elsewhere" / "copy"
    shutil.copytree(folder, moved)
    shutil.rmtree(tmp_path / "work")
    src.unlink()  # neither the original folder nor the plant file is there any more
    sc = scenario.load(moved / "heater_scenario.toml")
    assert Path(sc.plant["file"]) == (moved / "heater_plant.toml").resolve()
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    r = subprocess.run([sys.executable, "-m", "host_sim", "run",
                        str(moved / "heater_scenario.toml"), "--no-plots", "-q",
                        "--out", "out"], cwd=cwd, capture_output=True, text=True, timeout=300,
                       env={**os.environ, "PYTHONPATH": str(REPO)})
    assert r.returncode == 0, r.stderr[-2000:]
    assert (cwd / "out" / "design.csv").is_file()


def test_a_design_into_the_plants_own_folder_names_the_kept_copy(tmp_path) -> None:
    """The design folder may be the plant file's folder: the copy is written beside it, and
    a second design there finds the copy is its plant file and keeps it."""
    (tmp_path / "heater_plant.toml").write_text(HEATER.replace("duration_s = 60.0",
                                                               "duration_s = 12.0"))
    s = design(plantfile.find(str(tmp_path / "heater_plant.toml")), tmp_path, progress=False)
    assert Path(s["plant_file"]) == tmp_path / "heater_plant.toml"
    assert tomllib.loads(Path(s["scenario"]).read_text())["plant"]["file"] == "heater_plant.toml"
    assert sorted(p.name for p in tmp_path.glob("*.toml")) == ["heater_plant.toml",
                                                               "heater_scenario.toml"]
