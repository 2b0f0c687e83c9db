"""Training tool: the fit, the boxes from physical ranges, the shipped PARAMS.json."""
from __future__ import annotations

import copy

import numpy as np
import pytest

from conftest import PAPER_PARAMS, PAPER_TRAINING
from host_sim.design import training
from host_sim.plant.dynamics import MassSpringDamper
from host_sim.sil import params as params_mod
from host_sim.sil.native import SilController


@pytest.fixture(scope="module")
def config() -> dict:
    return training.load_training_file(PAPER_TRAINING)


@pytest.fixture(scope="module")
def trained(config: dict) -> training.TrainingResult:
    return training.train(config)


def test_shipped_params_are_the_training_output(trained: training.TrainingResult) -> None:
    """paper_params.json is reproducible from paper_train.toml (no hand edits)."""
    assert params_mod.load(PAPER_PARAMS) == trained.params


def test_network_shape_is_the_papers(trained: training.TrainingResult) -> None:
    """8 Gaussian neurons on (x, x') plus the bias; g is bias-only."""
    f = trained.params["f"]
    assert len(f["centres"]) == 8 and all(len(c) == 2 for c in f["centres"])
    assert len(f["theta0"]) == 9
    assert trained.params["g"]["centres"] == []
    assert trained.params["g"]["theta0"] == [1.0]  # k/m of the initial model (34)


def test_fit_is_least_squares(config: dict, trained: training.TrainingResult) -> None:
    """The fit error is small against the data's range and no other weights do better."""
    assert trained.rms_error < 0.1 * np.ptp(trained.f_train)
    net = config["network"]
    domain = np.array(net["domain"])
    axes = [np.linspace(lo, hi, s) for (lo, hi), s in zip(domain, net["samples"])]
    mesh = np.meshgrid(*axes, indexing="ij")
    x = np.stack([m.ravel() for m in mesh], axis=1)
    f = trained.params["f"]
    phi = training.regressor_matrix(x, np.array(f["centres"]), np.array(f["sigma"]))
    y = MassSpringDamper(**{k: config["model"][k] for k in ("m", "b", "k0", "k1", "k")}).f(x.T)
    best = np.linalg.lstsq(phi, y, rcond=None)[0]
    rms_best = np.sqrt(np.mean((phi @ best - y) ** 2))
    assert trained.rms_error <= rms_best * 1.001 + 1e-9


def test_boxes_contain_initial_and_true_plant_weights(config: dict,
                                                      trained: training.TrainingResult) -> None:
    """(A4): the weights that fit the true plant (35) lie in the box; Omega_delta of g > 0."""
    true_cfg = copy.deepcopy(config)
    true_cfg["model"].update({"m": 0.1, "b": 0.5, "k0": 0.05, "k1": 5.0})
    true_fit = training.train(true_cfg).params["f"]["theta0"]
    f = trained.params["f"]
    for th, lo, hi in zip(true_fit, f["lower"], f["upper"]):
        assert lo - 1e-6 <= th <= hi + 1e-6
    for th, lo, hi in zip(f["theta0"], f["lower"], f["upper"]):
        assert lo <= th <= hi
    g = trained.params["g"]
    assert g["lower"][0] <= 10.0 <= g["upper"][0]  # true g = k/m = 10
    assert g["lower"][0] - g["delta"] > 0.0


def test_trained_params_pass_the_firmware_validation(trained: training.TrainingResult) -> None:
    """The C loader and ctl_validate() accept what the tool writes."""
    with SilController(trained.params) as c:
        assert c.order == 2


def test_kmeans_centres(config: dict) -> None:
    """Clustering places the requested number of centres inside the domain."""
    cfg = copy.deepcopy(config)
    cfg["network"].update({"centres": "kmeans", "n_neurons": 6, "seed": 2})
    r = training.train(cfg)
    c = np.array(r.params["f"]["centres"])
    assert c.shape == (6, 2)
    assert np.all(np.abs(c) <= 0.75)
    assert np.all(np.array(r.params["f"]["sigma"]) > 0)


@pytest.mark.parametrize("mutate, message", [
    (lambda c: c["ranges"].update({"m": [0.5, 0.9]}), "does not contain the initial model"),
    (lambda c: c["ranges"].update({"m": [0.0, 1.5]}), "must be > 0"),
    (lambda c: c["network"].update({"centres": "random"}), "'grid' or 'kmeans'"),
    (lambda c: c["network"].update({"domain": [[1, -1], [0, 1]]}), "domain"),
    (lambda c: c.pop("controller"), "controller: missing"),
    (lambda c: c.pop("reference"), "reference: missing"),
    # typos in a sub-table are errors that name the closest key (they used to pass silently)
    (lambda c: c["ranges"].update({"kl": [0.5, 6.0]}),
     r"ranges: unknown key 'kl'; did you mean 'k1'\?"),
    (lambda c: c["controller"].update({"gama_f": 2000.0}),
     r"controller: unknown key 'gama_f'; did you mean 'gamma_f'\?"),
    (lambda c: c["network"].update({"widthfactor": 1.5}),
     r"network: unknown key 'widthfactor'; did you mean 'width_factor'\?"),
    # a reversed range says so (it used to say the range missed the initial model)
    (lambda c: c["ranges"].update({"b": [0.6, 0.05]}),
     r"ranges\.b: range \[0\.6, 0\.05\] is reversed"),
    (lambda c: c["model"].update({"m": "1 kg"}), r"model\.m: Input should be a valid number"),
])
def test_bad_training_files_say_what_is_wrong(config: dict, mutate, message: str) -> None:
    cfg = copy.deepcopy(config)
    mutate(cfg)
    with pytest.raises(ValueError, match=message):
        training.train(cfg)


def test_every_weight_gets_a_box_of_nonzero_width(trained: training.TrainingResult) -> None:
    """The bias of f used to get the box [-0, 0] (no corner of the ranges moves it), so it sat
    in the projection band in 19,990 of 20,000 nominal steps; it now gets the median span."""
    f = trained.params["f"]
    widths = np.array(f["upper"]) - np.array(f["lower"])
    assert np.all(widths > 0.0)
    assert widths[-1] == pytest.approx(np.median(widths[:-1]), rel=1e-6)  # like the others
