"""The master's side of the firmware's XCP seed & key (firmware/comm/xcp.h), and its secret.

The secret is 16 bytes, kept in a file of 32 hexadecimal digits (whitespace ignored): the
Linux firmware reads it with --xcp-secret-file, `make target TARGET_XCP_SECRET=FILE` compiles
it into the MCU image, and the master computes keys from it. The key for a seed is the first
6 bytes (little-endian) of SipHash-2-4(secret, b"key" + seed + resource), with the
siphash24 package: an implementation independent of the firmware's.
"""
from __future__ import annotations

from pathlib import Path

import siphash24

from host_sim.support.files import read_text

SECRET_LEN = 16
KEY_LEN = 6
SECRET_FILE_LIMIT = 4096  # bytes: 32 digits and what whitespace a person puts around them


def parse_secret(text: str, where: str = "secret") -> bytes:
    """16 bytes from 32 hexadecimal digits; ValueError that says what is wrong otherwise."""
    digits = "".join(text.split())
    try:
        secret = bytes.fromhex(digits)
    except ValueError:
        raise ValueError(f"{where}: expected 32 hexadecimal digits, got {digits[:40]!r}") from None
    if len(secret) != SECRET_LEN:
        raise ValueError(f"{where}: expected 32 hexadecimal digits (16 bytes), "
                         f"got {len(secret)} bytes")
    return secret


def read_secret(path: str | Path) -> bytes:
    """The secret in a file (see the module docstring): a regular file of at most
    SECRET_FILE_LIMIT bytes (ValueError naming the file otherwise)."""
    return parse_secret(read_text(path, "seed & key secret file", SECRET_FILE_LIMIT), str(path))


def key_for(secret: bytes, seed: bytes, resource: int) -> bytes:
    """The key UNLOCK expects for seed and resource (XCP_RES_CALPAG 1, XCP_RES_DAQ 4)."""
    digest = siphash24.siphash24(b"key" + bytes(seed) + bytes([resource]), key=secret).digest()
    return digest[:KEY_LEN]


def seed_n_key(secret: bytes):  # noqa: ANN201 - the callable pyxcp takes
    """A pyxcp seed_n_key_function(resource, seed) -> key for this secret."""
    def function(resource: int, seed: bytes) -> bytes:
        return key_for(secret, seed, resource)
    function.__name__ = "rbfctl_siphash_key"
    return function
