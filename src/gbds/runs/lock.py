"""One writer per run folder: an ``fcntl.flock`` on ``RUN/lock``, which holds the writer's pid as text.

The operating system releases a ``flock`` when the process that holds it ends, however it ends (a
SIGKILL, a crash, a power cut), so a lock left by a dead writer never blocks; the pid in the file only
names the holder in the message of a second writer. The file descriptor is not inherited by programs the
writer starts (close-on-exec); a child made by ``fork`` shares the lock until it exits. The lock file is
never opened through a symbolic link, nor written when it is a hard link to another file: a planted
``lock`` is refused with one line naming it.
"""

from __future__ import annotations

import errno
import fcntl
import os
import stat
from pathlib import Path

from gbds.exceptions import RunError, RunLocked

__all__ = ["LOCK_NAME", "FolderLock", "is_locked"]

#: The lock file's name inside a run folder.
LOCK_NAME = "lock"


class FolderLock:
    """The exclusive lock of one run folder, held from :meth:`acquire` to :meth:`release`.

    Args:
        folder: the run folder (its ``lock`` file is created if missing).
        fd: the open, locked descriptor of the lock file.
    """

    def __init__(self, folder: Path, fd: int) -> None:
        self.folder = folder
        self._fd: int | None = fd
        self._owner = os.getpid()  # a forked child shares the lock: only the owner clears the pid

    @classmethod
    def acquire(cls, folder: Path) -> FolderLock:
        """Take the folder's lock without waiting.

        Args:
            folder: the run folder.

        Returns:
            The held lock.

        Raises:
            RunLocked: another process holds it; the message names its pid.
        """
        fd = _open_lock(folder / LOCK_NAME)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            holder = _holder(fd)
            os.close(fd)
            raise RunLocked(
                f"{folder} is being written by another process ({holder}): wait for it to end, or stop it"
            ) from None
        try:
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        except OSError:
            pass  # the pid is only for the message of a second writer
        return cls(folder, fd)

    @property
    def held(self) -> bool:
        """Whether this object still holds the lock."""
        return self._fd is not None

    def release(self) -> None:
        """Release the lock (again: nothing happens); the file stays, empty."""
        fd, self._fd = self._fd, None
        if fd is None:
            return
        try:
            if os.getpid() == self._owner:
                os.ftruncate(fd, 0)
        except OSError:
            pass
        finally:
            os.close(fd)  # the flock ends when no process holds the descriptor any more


def _open_lock(path: Path) -> int:
    """The lock file, opened for writing only if it is a plain file of its own: a symbolic link (refused
    by ``O_NOFOLLOW``) or a hard link to another file would make the pid's write truncate that file."""
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_CLOEXEC, 0o644)
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise RunError(f"{path} is a symbolic link: gbds never writes through one; remove it") from None
        raise RunError(f"cannot open the lock file {path}: {exc.strerror}") from None
    info = os.fstat(fd)
    if not stat.S_ISREG(info.st_mode) or info.st_nlink != 1:
        os.close(fd)
        raise RunError(f"{path} is not a plain file of its own (a link or a device): remove it")
    return fd


def is_locked(folder: Path) -> bool:
    """Whether a live process holds ``folder``'s lock (a probe that takes and releases it at once).

    Args:
        folder: a run folder, or a folder being created.

    Returns:
        True when the lock is held by someone (this process included, through another descriptor).
    """
    try:
        fd = os.open(folder / LOCK_NAME, os.O_RDONLY | os.O_CLOEXEC)
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except OSError:
        return True
    finally:
        os.close(fd)
    return False


def _holder(fd: int) -> str:
    """The holder as the lock file names it: ``"pid 1234"``, or ``"pid unknown"``."""
    try:
        text = os.pread(fd, 32, 0).decode("ascii", "replace").strip()
    except OSError:
        text = ""
    return f"pid {text}" if text.isdigit() else "pid unknown"
