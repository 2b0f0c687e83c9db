"""`python -m host_sim train`: fit the f network of the paper's training file, write PARAMS.json."""
from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from host_sim.support.atomic import output_dir


def add_parser(sub: Any) -> None:
    """The train command."""
    p = sub.add_parser("train", help="fit the f network and write PARAMS.json",
                       description="Fit the f network to the initial model by least squares, "
                                   "derive the parameter boxes, and write PARAMS.json.")
    p.add_argument("training_file", help="training TOML (e.g. host_sim/scenarios/paper_train.toml)")
    p.add_argument("-o", "--output", required=True, help="PARAMS.json to write")
    p.add_argument("--plots", metavar="DIR",
                   help="also write Figs. 1-2 (training/learned data) here")
    p.set_defaults(func=run)


def run(a: argparse.Namespace) -> int:
    """Train, write the file, warn about gains too large for one period."""
    from host_sim.design import training
    from host_sim.design.gain_check import gain_warnings
    from host_sim.design.training_figures import fig_training
    from host_sim.sil import params
    tr = training.train(training.load_training_file(a.training_file), a.training_file)
    if Path(a.output).is_dir():
        raise ValueError(f"{a.output}: is a folder; -o names the PARAMS.json file to write")
    params.save(tr.params, a.output)
    print(f"wrote {a.output}: f network {len(tr.params['f']['centres'])} neurons + bias, "
          f"fit RMS error {tr.rms_error:.4f} (max {tr.max_error:.4f})")
    for w in gain_warnings(tr.params):
        print(f"warning: {w}")
    if a.plots:
        out = output_dir(a.plots)
        for p in fig_training(tr, out):
            print(f"wrote {p}")
    return 0
