"""Print instructions per controller step from a callgrind output file.

usage: python tools/callgrind_per_step.py CALLGRIND.OUT STEPS

The bench runs ctl_bench under ``valgrind --tool=callgrind --toggle-collect=ctl_step``, so the
file's total counts only ctl_step and its callees.
"""
from __future__ import annotations

import sys


def total_instructions(path: str) -> int:
    """Return the 'totals:' (or 'summary:') Ir count of a callgrind output file."""
    with open(path, encoding="utf-8") as fh:
        for line in fh:
            if line.startswith(("totals:", "summary:")):
                return int(line.split()[1])
    raise ValueError(f"{path}: no totals line; is it a callgrind output file?")


def main(argv: list[str]) -> int:
    """Entry point."""
    if len(argv) != 3:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    steps = int(argv[2])
    ir = total_instructions(argv[1])
    print(f"controller step (host, valgrind callgrind): {ir / steps:.0f} instructions/step "
          f"({ir} over {steps} steps)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
