"""The command line, `python -m host_sim COMMAND ...` (and `host-sim`): the parser, put
together from one module per subcommand in this folder, and the exit statuses."""
from __future__ import annotations

import argparse
import os
import sys

from host_sim import __version__
from host_sim.cli import (
    a2l,
    bench,
    campaign,
    check,
    design,
    hil,
    monitor,
    paper,
    plants,
    rtbench,
    run,
    train,
    xcp,
)

# In the order --help lists them.
SUBCOMMANDS = (train, run, paper, hil, check, plants, design, campaign, rtbench, a2l, xcp,
               monitor, bench)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (exposed for the tests and the documentation check)."""
    ap = argparse.ArgumentParser(
        prog="python -m host_sim",
        description="Plant emulator and software-in-the-loop driver for the switching robust "
                    "adaptive RBF controller firmware.")
    ap.add_argument("--version", action="version", version=f"host_sim {__version__}")
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module in SUBCOMMANDS:
        module.add_parser(sub)
    return ap


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status: 0 done, 2 an error (said on stderr), 3 a paper
    claim does not hold, a design misses its target or a campaign is not accepted
    (--require), 4 lockstep differs from SIL, 5 a HIL plant left its operating region,
    6 a HIL run's firmware saw samples from two producers (the two-sources fault),
    128 + N stopped by signal N (130 for Ctrl-C, 143 for SIGTERM) with the partial result
    saved."""
    from host_sim.bus.firmware import FirmwareNotAnswering
    from host_sim.support.interrupt import (
        INTERRUPTIONS,
        exit_status,
        signal_name,
        signals_interrupt,
    )
    try:
        with signals_interrupt():
            args = build_parser().parse_args(argv)
            return int(args.func(args))
    except BrokenPipeError:  # the reader went away (| head): not an error of ours
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except INTERRUPTIONS as exc:
        print(f"host_sim: interrupted by {signal_name(exc)}", file=sys.stderr)
        return exit_status(exc)
    except (ValueError, OSError, FloatingPointError, FirmwareNotAnswering) as exc:
        print(f"host_sim: error: {exc}", file=sys.stderr)
        return 2
