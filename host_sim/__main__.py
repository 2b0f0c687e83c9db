"""`python -m host_sim`: the command line (host_sim/cli/)."""
import sys

from host_sim.cli.main import build_parser, main

__all__ = ["build_parser", "main"]

if __name__ == "__main__":
    sys.exit(main())
