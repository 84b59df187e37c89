"""Reading the project's TOML files (regression matrix, preflight thresholds): a file that cannot be read or
parsed is bad input, said in one line."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from planner.errors import InputError


def read_toml(path: Path, what: str) -> dict[str, Any]:
    """The parsed file; `what` names it in the error ("thresholds file", "regression matrix")."""
    try:
        return tomllib.loads(Path(path).read_text())
    except OSError as exc:
        raise InputError(f"cannot read the {what} {path}: {exc.strerror}") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: not valid TOML ({exc})") from None
