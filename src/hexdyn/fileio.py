"""Writing files safely: nothing half-written is left behind, and errors say which file.

Every file hexdyn writes goes through :func:`atomic_write`: the content goes to a temporary
file beside the target, which is renamed over the target when complete. The file gets the
usual permissions of a new file (``0o666`` less the process's umask), not the private ones of
a temporary file, so results can be shared.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

from hexdyn.errors import HexdynError, OutputError


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextmanager
def atomic_write(
    path: str | Path, mode: str = "w", *, error: type[HexdynError] = OutputError
) -> Iterator[IO[Any]]:
    """Open a temporary file beside ``path`` and rename it over ``path`` when the block ends.

    Args:
        path: the file to write; its folder is created if needed.
        mode: ``"w"`` (text, UTF-8) or ``"wb"``.
        error: the hexdyn error raised when the file cannot be written.

    Raises:
        OutputError (or ``error``): the folder cannot be created or the file written; the
            message names the file.
    """
    target = Path(path)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        if target.is_dir():
            raise IsADirectoryError(f"{target} is a folder")
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    except OSError as exc:
        raise error(f"cannot write {target}: {exc.strerror or exc}") from exc
    try:
        encoding = None if "b" in mode else "utf-8"
        newline = None if "b" in mode else ""
        with os.fdopen(fd, mode, encoding=encoding, newline=newline) as handle:
            yield handle
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, target)
    except OSError as exc:
        Path(tmp).unlink(missing_ok=True)
        raise error(f"cannot write {target}: {exc.strerror or exc}") from exc
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
