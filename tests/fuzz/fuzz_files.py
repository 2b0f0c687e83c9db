"""`make fuzz` / `make fuzz-burst` harness of the files users share: plant files, scenarios and
campaigns generated and mutated (tests/fuzz/files_gen.py) and loaded as their commands load
them, under the property of tests/fuzz/files_check.py, for a time budget; a random loop
without coverage feedback, like tests/fuzz/driver.c.

    python tests/fuzz/fuzz_files.py --seconds 5 [--seed N] [--out build/fuzz] [--keep-going]

Prints one line in the style of the C harnesses ("fuzz_files: 5 s, N runs, no property
failed"). A failing input is saved as a folder build/fuzz/crash-files-<hash>/ (its files, and
FAILURE.txt with the property's message; `python tests/fuzz/fuzz_files.py --replay DIR` loads it
again) and the exit status is 1 (with --keep-going: after the budget, every distinct failure
saved).
"""
from __future__ import annotations

import argparse
import hashlib
import random
import re
import shutil
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import files_check  # noqa: E402
import files_gen  # noqa: E402

KINDS = ("plant", "scenario", "campaign")


def save(case: files_gen.Case, failure: str, out: Path) -> Path:
    """The failing case as out/crash-files-<hash>/: its files and FAILURE.txt."""
    digest = hashlib.sha1(repr(sorted(case.files.items())).encode()).hexdigest()[:12]
    folder = out / f"crash-files-{digest}"
    folder.mkdir(parents=True, exist_ok=True)
    for name, data in case.files.items():
        (folder / name).write_bytes(data)
    (folder / "FAILURE.txt").write_text(f"kind: {case.kind}\ntop: {case.top}\n"
                                        f"mutations: {'; '.join(case.note)}\n\n{failure}\n")
    return folder


def replay(folder: Path) -> int:
    """Load a saved case again (in a scratch folder) and say what the property says."""
    head = dict(line.split(": ", 1) for line in
                (folder / "FAILURE.txt").read_text().splitlines()[:2])
    files = {p.name: p.read_bytes() for p in folder.iterdir() if p.name != "FAILURE.txt"}
    case = files_gen.Case(head["kind"], head["top"], files)
    with tempfile.TemporaryDirectory(prefix="fuzz_files-") as tmp:
        try:
            out = files_check.check(case, Path(tmp) / "ex")
        except files_check.PropertyFailed as exc:
            print(f"fuzz_files: {folder}: FAILED: {exc}")
            return 1
    print(f"fuzz_files: {folder}: holds ({'accepted' if out.accepted else 'refused'}, "
          f"{out.cpu:.3f} s CPU): {out.text[:300]}")
    return 0


def main(argv: list[str] | None = None) -> int:
    """Run the property for --seconds; 0 when it held for every input."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--seed", type=int, default=None, help="default: from the clock")
    ap.add_argument("--out", type=Path, default=Path("build/fuzz"))
    ap.add_argument("--keep-going", action="store_true", help="save every distinct failure")
    ap.add_argument("--replay", type=Path, help="load a saved crash-files-* folder again")
    a = ap.parse_args(argv)
    if a.replay:
        return replay(a.replay)
    seed = a.seed if a.seed is not None else int(time.time() * 1000) % 2**32
    rng = random.Random(seed)
    draw = files_gen.RandomDraw(rng)
    runs = accepted = 0
    worst = (0.0, "")
    failures: dict[str, Path] = {}
    scratch = Path(tempfile.mkdtemp(prefix="fuzz_files-"))
    try:
        files_check.warm_up(scratch / "warm")
        end = time.monotonic() + a.seconds
        while time.monotonic() < end:
            kind = KINDS[runs % len(KINDS)]
            case = files_gen.gen_case(draw, kind)
            runs += 1
            try:
                out = files_check.check(case, scratch / kind)
            except files_check.PropertyFailed as exc:
                text = str(exc)
                key = re.sub(r"'[^']*'|\"[^\"]*\"|\d+|/\S*", "_",
                             text.split("): ", 1)[-1].split("\n")[0])[:70]
                if key not in failures:
                    failures[key] = save(case, text, a.out)
                    print(f"fuzz_files: property failed ({failures[key]}): {text[:600]}")
                if not a.keep_going:
                    break
                continue
            accepted += out.accepted
            if out.cpu > worst[0] and not out.text.startswith("known defect"):
                worst = (out.cpu, f"{kind}: {'; '.join(case.note) or 'unmutated'}")
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    known = ", ".join(f"{k}: {n}" for k, n in files_check.KNOWN_SEEN.items())
    detail = (f"seed {seed}, {accepted} accepted, worst CPU {worst[0]:.2f} s per load"
              + (f" ({worst[1][:60]})" if worst[1] else "")
              + (f"; known defects, counted: {known}" if known else ""))
    if failures:
        print(f"fuzz_files: {a.seconds:g} s, {runs} runs, {len(failures)} "
              f"{'property' if len(failures) == 1 else 'properties'} failed "
              f"({detail}); inputs in {a.out}/crash-files-*")
        return 1
    print(f"fuzz_files: {a.seconds:g} s, {runs} runs, no property failed ({detail})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
