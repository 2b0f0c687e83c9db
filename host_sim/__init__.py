"""Plant emulator and software-in-the-loop driver for the RBF adaptive controller firmware.

Modules:
    plant        phase-variable plants (the paper's mass-spring-damper (33)), RK4 with ZOH input
    reference    reference trajectories y_d and their derivatives
    disturbance  bounded disturbance models and pulses
    params       PARAMS.json (the controller configuration shared with the firmware)
    rbf_train    least-squares training of the f network and parameter boxes
    sil          the firmware core as a shared library, stepped in-process (ctypes)
    reference_law  the same control law written the obvious way in numpy (comparison, bench)
    scenario     TOML scenario files
    runner       closed-loop runs of a scenario case
    metrics      figures of merit of a run
    plots        matplotlib figures
    paper        the paper's Section 4 reproduced
"""

__version__ = "0.2.0"  # firmware/version.h says the same

from . import _defer

_defer.install()  # python-can's asammdf import waits for an .mf4 (host_sim/_defer.py)
