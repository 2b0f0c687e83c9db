"""The manual holds together: README.md and docs/*.md link only to files and headings that
exist, and every command they quote exists as quoted: each `make TARGET` is a target of the
Makefile, each `python -m host_sim COMMAND --option` (or `host-sim ...`) a subcommand with
that option, each `build/host/firmware --option` an option of the firmware, and each path of
the repository they name (firmware/, hal/, host_sim/, tools/, tests/, config/, docs/) a file
or folder of it."""
from __future__ import annotations

import argparse
import re
import subprocess
from functools import cache
from pathlib import Path

import pytest

from conftest import REPO
from host_sim.cli.main import build_parser

PAGES = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]
FENCE = re.compile(r"^```[^\n]*\n(.*?)^```", re.S | re.M)
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")
PATH = re.compile(r"(?<![\w./$-])((?:firmware|hal|host_sim|tools|tests|config|docs)/[\w./*-]*)")
MAKE = re.compile(r"(?<![\w/.$-])make((?:[ \t]+[^\s;&|)`]+)*)")
HOST_SIM = re.compile(r"(?:(?<![\w/.-])python3?|\.venv/bin/python)\s+-m\s+host_sim\s+"
                      r"([^;&|`]*)|(?<![\w/.-])host-sim\s+([^;&|`]*)")
FIRMWARE = re.compile(r"build/host/firmware((?:[ \t]+[^;&|`\s]+)*)")
OPTION = re.compile(r"^(--?[A-Za-z][\w-]*)")


def slug(heading: str) -> str:
    """The anchor GitHub makes of a heading: lower case, punctuation dropped but - and _,
    spaces as hyphens."""
    text = re.sub(r"[`*]", "", heading).strip().lower()
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


@cache
def anchors(page: Path) -> set[str]:
    """The anchors of a page's headings (a repeated heading gets -1, -2, ...)."""
    seen: dict[str, int] = {}
    out = set()
    for m in re.finditer(r"^#{1,6}\s+(.+?)\s*$", FENCE.sub("", page.read_text()), re.M):
        s = slug(m.group(1))
        out.add(f"{s}-{seen[s]}" if s in seen else s)
        seen[s] = seen.get(s, 0) + 1
    return out


def quoted(page: Path) -> list[str]:
    """What a page quotes as code: each line of its code blocks (without a trailing shell
    comment) and each inline code span."""
    text = page.read_text()
    lines = [re.sub(r"\s#\s.*$", "", ln) for block in FENCE.findall(text)
             for ln in block.splitlines()]
    spans = re.findall(r"`([^`\n]+)`", FENCE.sub("", text))
    return lines + spans


def make_targets() -> set[str]:
    text = (REPO / "Makefile").read_text()
    return set(re.findall(r"^([A-Za-z0-9_./%-]+)\s*:(?!=)", text, re.M)) | {
        t for line in re.findall(r"^\.PHONY:(.*(?:\\\n.*)*)", text, re.M)
        for t in line.replace("\\", " ").split()}


def subcommand_options() -> dict[str, set[str]]:
    """Each subcommand of python -m host_sim and the options it takes (with those of its own
    sub-actions, as xcp's)."""
    def options(p: argparse.ArgumentParser) -> set[str]:
        out = {s for a in p._actions for s in a.option_strings}  # noqa: SLF001
        for a in p._actions:  # noqa: SLF001
            if isinstance(a, argparse._SubParsersAction):  # noqa: SLF001
                for sp in a.choices.values():
                    out |= options(sp)
        return out
    ap = build_parser()
    sub = next(a for a in ap._actions if isinstance(a, argparse._SubParsersAction))  # noqa: SLF001
    return {"": options(ap), **{name: options(p) for name, p in sub.choices.items()}}


@cache
def firmware_options() -> set[str]:
    exe = REPO / "build" / "host" / "firmware"
    assert exe.exists(), "make builds build/host/firmware first"
    r = subprocess.run([str(exe), "--help"], capture_output=True, text=True, timeout=30)
    return set(re.findall(r"(?<![\w-])(--[a-z][\w-]*|-[A-Za-z])\b", r.stdout + r.stderr))


def problems(page: Path) -> list[str]:
    """Everything wrong with one page, a line each."""
    out = []
    rel = page.relative_to(REPO) if page.is_relative_to(REPO) else page
    for target in LINK.findall(FENCE.sub("", page.read_text())):
        if re.match(r"[a-z]+:", target):
            continue  # http:, https:, mailto:: not ours to check
        file, _, anchor = target.partition("#")
        dest = (page.parent / file).resolve() if file else page
        if not dest.exists():
            out.append(f"{rel}: link to {target}: no such file")
        elif anchor and (dest.suffix != ".md" or anchor not in anchors(dest)):
            out.append(f"{rel}: link to {target}: no such heading")
    targets, subs = make_targets(), subcommand_options()
    for code in quoted(page):
        for m in MAKE.finditer(code):
            for word in m.group(1).split():
                if "=" not in word and not word.startswith("-") and word not in targets:
                    out.append(f"{rel}: `{code.strip()}`: the Makefile has no target {word}")
        for m in HOST_SIM.finditer(code):
            words = (m.group(1) or m.group(2) or "").split()
            if not words:
                continue
            name = "" if words[0].startswith("-") else words[0]
            if name not in subs:
                out.append(f"{rel}: `{code.strip()}`: python -m host_sim has no command {name}")
                continue
            for word in words[0 if name == "" else 1:]:
                opt = OPTION.match(word)
                if opt and opt.group(1) not in subs[name] | {"-h", "--help"}:
                    out.append(f"{rel}: `{code.strip()}`: {name or 'host_sim'} has no "
                               f"option {opt.group(1)}")
        for m in FIRMWARE.finditer(code):
            for word in m.group(1).split():
                opt = OPTION.match(word.lstrip("["))
                if opt and opt.group(1) not in firmware_options():
                    out.append(f"{rel}: `{code.strip()}`: the firmware has no option "
                               f"{opt.group(1)}")
        for m in PATH.finditer(code):
            path = m.group(1).rstrip(".,:;")
            if not any(REPO.glob(path)) and not (REPO / path).exists():
                out.append(f"{rel}: `{code.strip()}`: no such path {path}")
    return out


@pytest.mark.parametrize("page", PAGES, ids=[str(p.relative_to(REPO)) for p in PAGES])
def test_links_and_quoted_commands_exist(page: Path) -> None:
    assert not problems(page)


def test_every_page_is_linked_from_the_readme() -> None:
    linked = {(REPO / t.partition("#")[0]).resolve()
              for t in LINK.findall((REPO / "README.md").read_text())}
    assert {p.resolve() for p in PAGES[1:]} <= linked


def test_the_readme_is_a_front_door() -> None:
    text = (REPO / "README.md").read_text()
    assert text.count("\n") <= 250
    first = FENCE.search(text)
    assert first is not None and first.group(1).split("\n")[0].startswith(
        "tools/setup.sh && make hil"), "the README starts with the two commands"


def test_the_checks_find_what_is_wrong(tmp_path: Path) -> None:
    """Each kind of fault in a page is reported, and nothing that is right."""
    page = tmp_path / "x.md"
    page.write_text("# A title\n\n[ok](#a-title) [bad](#no-title) [gone](nosuch.md)\n\n"
                    "```sh\nmake nosuchtarget   # a comment\npython -m host_sim run --nosuch\n"
                    "python -m host_sim frobnicate\nbuild/host/firmware --nosuch\n```\n"
                    "`host_sim/nosuch.py`, `make test`, `python -m host_sim hil --steps 5`, "
                    "`host_sim/sil/runner.py`, `make hil SCENARIO=x.toml CASE=adapt`\n")
    found = problems(page)
    assert len(found) == 7, found
    for what in ("#no-title: no such heading", "nosuch.md: no such file",
                 "no target nosuchtarget", "run has no option --nosuch",
                 "has no command frobnicate", "firmware has no option --nosuch",
                 "no such path host_sim/nosuch.py"):
        assert any(what in line for line in found), (what, found)
