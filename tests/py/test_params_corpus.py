"""One corpus of PARAMS.json files through both loaders: they accept and reject the same."""
from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

from conftest import REPO
from host_sim.sil import params as params_mod
from host_sim.sil.native import firmware_verdict

CORPUS = REPO / "tests" / "corpus" / "params"
FIRMWARE = REPO / "build" / "host" / "firmware"


def _files(kind: str) -> list[Path]:
    return sorted((CORPUS / kind).glob("*.json"))


def _firmware_check(path: Path) -> subprocess.CompletedProcess:
    return subprocess.run([str(FIRMWARE), "--check", "--params", str(path)],
                          capture_output=True, text=True, timeout=30)


def _python_schema_verdict(path: Path) -> str | None:
    try:
        params_mod.parse(path.read_bytes(), path, firmware_check=False)
    except ValueError as exc:
        return str(exc)
    return None


def test_corpus_is_there() -> None:
    assert len(_files("good")) >= 5 and len(_files("bad")) >= 30
    assert len(_files("bad_semantic")) >= 5


@pytest.mark.parametrize("path", _files("good"), ids=lambda p: p.name)
def test_good_files_load_everywhere(path: Path) -> None:
    assert firmware_verdict(path.read_bytes()) is None
    assert _python_schema_verdict(path) is None
    params_mod.load(path)
    proc = _firmware_check(path)
    assert proc.returncode == 0, proc.stderr


@pytest.mark.parametrize("path", _files("bad"), ids=lambda p: p.name)
def test_bad_files_are_rejected_by_both_loaders(path: Path) -> None:
    c_says = firmware_verdict(path.read_bytes())
    py_says = _python_schema_verdict(path)
    assert c_says is not None, "the C loader accepted it"
    assert py_says is not None, "the Python loader accepted it"
    assert str(path) in py_says
    proc = _firmware_check(path)
    assert proc.returncode == 1 and str(path) in proc.stderr, proc.stderr


@pytest.mark.parametrize("path", _files("bad_semantic"), ids=lambda p: p.name)
def test_semantic_faults_are_rejected_with_the_field(path: Path) -> None:
    c_says = firmware_verdict(path.read_bytes())
    assert c_says is not None, "ctl_validate accepted it"
    assert _python_schema_verdict(path) is None  # well-formed: the schema lets it through
    with pytest.raises(ValueError) as exc:
        params_mod.load(path)
    assert c_says in str(exc.value)
    assert _firmware_check(path).returncode == 1
