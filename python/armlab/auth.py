"""armlab-controller's challenge-response authentication (common/include/armlab/common/auth.hpp).

The controller answers a session's Hello with a random nonce; the client proves it holds the
shared token with HMAC-SHA256(token, PROOF_CONTEXT || nonce). The token never crosses the wire.
"""

from __future__ import annotations

import hashlib
import hmac
from pathlib import Path

from .errors import ArmlabError

PROOF_CONTEXT = b"armlab.controller.v1 authenticate"
MIN_TOKEN_BYTES = 16  # a token file's shortest accepted token


def prove(token: str | bytes, nonce: bytes) -> bytes:
    """The 32-byte answer to ``nonce`` under ``token``."""
    key = token.encode() if isinstance(token, str) else token
    return hmac.new(key, PROOF_CONTEXT + nonce, hashlib.sha256).digest()


def read_token_file(path: str | Path) -> str:
    """The token in ``path``: its first line without surrounding whitespace, as the controller
    reads it. Raises ArmlabError for a missing file or a token under 16 characters."""
    try:
        text = Path(path).read_text()
    except OSError as e:
        raise ArmlabError(f"token file {path}: cannot read it ({e.strerror})") from e
    lines = text.splitlines()
    token = lines[0].strip() if lines else ""
    if len(token) < MIN_TOKEN_BYTES:
        raise ArmlabError(
            f"token file {path}: the token is {len(token)} characters long, at least "
            f"{MIN_TOKEN_BYTES} are needed (e.g. openssl rand -hex 32)"
        )
    return token
