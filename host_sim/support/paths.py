"""Where things are: the repository, the build's artefacts and the files host_sim ships.

host_sim runs from its repository (installed editable by tools/setup.sh): the firmware, the
SIL library and the DBC are read from the checkout, never from a copy.
"""
from __future__ import annotations

from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent   # host_sim/
REPO = PACKAGE.parent                              # the checkout
BUILD = REPO / "build" / "host"                    # what `make` builds
FIRMWARE = BUILD / "firmware"                      # the firmware process (Linux HAL)
SIL_LIBRARY = BUILD / "libctl_sil.so"              # the firmware core for SIL and batches
DBC = REPO / "firmware" / "comm" / "rbfctl.dbc"    # the one definition of every frame
SCENARIOS = PACKAGE / "scenarios"                  # the paper's scenario and training files
PAPER_SCENARIO = SCENARIOS / "paper.toml"
PAPER_TRAINING = SCENARIOS / "paper_train.toml"
PLANTS = PACKAGE / "plants"                        # the plant library (and plants/designs/)
CAMPAIGNS = PACKAGE / "campaigns"                  # the shipped campaign files
