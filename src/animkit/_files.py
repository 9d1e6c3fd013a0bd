"""Writing files safely: to a temporary name in the same folder, renamed when complete.

What is written takes the place of the old file without loosening it: the new file gets
the old one's permission bits (and owner and group, where this process may set them), and
a symlink is followed, so that the file it points to is replaced and the link stays.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path

from animkit.errors import InputError

__all__ = ["atomic_path", "keep_attributes", "write_target"]


def write_target(path: str | os.PathLike[str]) -> Path:
    """The file that writing ``path`` must replace: ``path`` itself, or for a symlink the
    file it points to (the link is kept)."""
    target = Path(path)
    if target.is_symlink():
        return Path(os.path.realpath(target))
    return target


def keep_attributes(new: Path, old: os.stat_result | None) -> None:
    """Give the file ``new`` the permission bits of ``old`` (a stat of the file it
    replaces; None: a new file, the umask's mode) and, where allowed, its owner and group."""
    if old is None:
        umask = os.umask(0)
        os.umask(umask)
        new.chmod(0o666 & ~umask)
        return
    mine = new.stat()
    if (mine.st_uid, mine.st_gid) != (old.st_uid, old.st_gid):
        try:
            os.chown(new, old.st_uid, old.st_gid)
        except OSError:
            with contextlib.suppress(OSError):
                os.chown(new, -1, old.st_gid)  # a group of ours, at least
    new.chmod(stat.S_IMODE(old.st_mode) & 0o777)


def _stat(path: Path) -> os.stat_result | None:
    try:
        return path.stat()
    except FileNotFoundError:
        return None


@contextlib.contextmanager
def atomic_path(
    path: str | os.PathLike[str], *, like: str | os.PathLike[str] | None = None
) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; move it onto ``path`` only on success.

    The temporary lies in a private folder (mode 0700) beside the target, so nobody else
    can read it while it is written, whatever mode the writer gives it. On success it
    gets the mode (and owner) of the file it replaces, or of ``like`` when given (a backup
    takes its original's), and replaces the target; a symlink target is followed. A
    failure (an exception inside the block) removes the temporary, so a broken or
    half-written output never appears under the real name.
    """
    target = write_target(path)
    folder = target.parent if str(target.parent) else Path(".")
    if not folder.is_dir():
        raise InputError(f"{Path(path)}: the folder {folder} does not exist")
    private = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".tmp", dir=folder))
    tmp_path = private / target.name
    try:
        yield tmp_path
        keep_attributes(tmp_path, _stat(Path(like)) if like is not None else _stat(target))
        os.replace(tmp_path, target)
    finally:
        shutil.rmtree(private, ignore_errors=True)
