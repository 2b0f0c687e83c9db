"""Plant emulator, software-in-the-loop and HIL driver for the rbfctl firmware.

Subpackages, each importing only from those listed before it (tests/py/test_layout.py checks
that no arrow runs back up):

    support   files written whole, signals, where things are, the deferred asammdf import
    schemas   strict schemas of every file host_sim reads (pydantic)
    plant     the emulated plant: dynamics, plant files, disturbance
    sil       the firmware core in-process: PARAMS.json, scenarios, runs, batches, numpy law
    report    a run's metrics and figures
    design    training, the designer for plant files, the gain check
    bus       HIL over CAN: protocol, firmware process, lockstep and real-time loops, logs
    xcp       XCP master, seed & key, the A2L from DWARF
    monitor   the live view
    campaign  robustness campaigns on Dask
    paper     the paper's Section 4 reproduced
    bench     benchmarks (figures printed)
    cli       the command line, a module per subcommand

The shipped files sit beside them: scenarios/ (the paper's), plants/ (the plant library and
plants/designs/), campaigns/.
"""

__version__ = "0.2.0"  # firmware/version.h says the same

from host_sim.support import deferred_mf4

deferred_mf4.install()  # python-can's asammdf import waits for an .mf4 (support/deferred_mf4.py)
