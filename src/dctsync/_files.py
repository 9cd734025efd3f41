"""Every file dctsync writes appears whole or not at all: write beside, fsync, rename.

A file is written to a temporary name in its own folder (``.NAME.tmp-PID-THREAD``: the same file
system, so the rename is atomic), flushed and fsynced, then renamed over ``NAME`` and the folder
fsynced. If anything fails on the way (a full disk, a file size limit, Ctrl-C), the temporary
file is removed and ``NAME`` is as it was: an earlier file is never left truncated. A process
killed by SIGKILL mid-write can leave a temporary file, never a partial ``NAME``.

:class:`FileSet` does this for the several files of one command: every file is first written to
its temporary name, and only when all are written are they renamed, one after the other. A
failure while writing any of them leaves every file as it was.

A failure is raised as :class:`WriteError` (an ``OSError``) naming the file the caller asked
for, never the temporary name.
"""

from __future__ import annotations

import errno
import os
import stat
import threading
from contextlib import contextmanager
from pathlib import Path


class WriteError(OSError):
    """A write that failed; ``filename`` is the file asked for, which was left as it was."""


#: The longest file name most file systems take (NAME_MAX).
NAME_MAX = 255


def temporary_name(path: Path) -> Path:
    """Where ``path`` is written before it is renamed into place (beside it, hidden, unique per thread);
    the name is cut to :data:`NAME_MAX` bytes when the file's own is nearly that long."""
    suffix = f".tmp-{os.getpid()}-{threading.get_ident()}"
    name = path.name
    while len(f".{name}{suffix}".encode()) > NAME_MAX:
        name = name[:-1]
    return path.with_name(f".{name}{suffix}")


def _failure(error: OSError, path: Path) -> WriteError:
    if isinstance(error, WriteError):
        return error
    return WriteError(error.errno, error.strerror or str(error) or type(error).__name__, str(path))


def _fsync_folder(folder: Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:  # pragma: no cover - a platform without directory descriptors
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover - some file systems refuse fsync on a folder
        pass
    finally:
        os.close(fd)


class _Pending:
    """One file being written: its target and its temporary name (created empty, exclusively).

    A target that exists and is not a regular file (``/dev/null``, a named pipe, a terminal, through
    a link or not) is written in place: renaming over it would replace the device with a file. A
    folder is refused before anything is written.
    """

    def __init__(self, target, follow_links: bool):
        target = Path(target)
        try:
            mode = os.stat(target, follow_symlinks=follow_links).st_mode
        except OSError:
            mode = None
        if mode is not None and stat.S_ISDIR(mode):
            raise WriteError(errno.EISDIR, "is a folder", str(target))
        self.in_place = mode is not None and not stat.S_ISREG(mode) and not stat.S_ISLNK(mode)
        if self.in_place:  # opened by its name (through the link, if it is one), never renamed over
            self.target, self.tmp, self.fd = target, target, None
            return
        if follow_links and target.is_symlink():
            target = Path(os.path.realpath(target))  # replace the file the link names, keep the link
        self.target = target
        self.tmp = temporary_name(target)
        try:
            fd = os.open(self.tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0), 0o666)
        except OSError as error:
            raise _failure(error, target) from None
        try:
            if target.exists():  # the new file keeps the old one's permissions
                os.fchmod(fd, stat.S_IMODE(target.stat().st_mode))
        except OSError:
            pass
        self.fd = fd

    def write(self, data: bytes) -> None:
        if self.in_place:
            with open(self.target, "wb") as handle:
                handle.write(data)
            return
        with os.fdopen(self.fd, "wb") as handle:
            self.fd = None
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())

    def synced(self) -> None:
        """Flush what a writer wrote to the temporary name (by its name) to the disk."""
        if self.in_place:
            return
        if self.fd is not None:
            os.close(self.fd)
            self.fd = None
        fd = os.open(self.tmp, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)

    def discard(self) -> None:
        if self.in_place:
            return
        if self.fd is not None:
            os.close(self.fd)
            self.fd = None
        try:
            self.tmp.unlink()
        except OSError:
            pass

    def rename(self) -> None:
        if not self.in_place:
            os.replace(self.tmp, self.target)


@contextmanager
def replacing(path, follow_links: bool = True):
    """Yield a temporary path beside ``path`` for a writer that needs a file name; rename it over
    ``path`` when the block ends without an error, else remove it (``path`` unchanged).

    A writer that picks its format from the name (matplotlib's ``savefig``) must be given the
    format: the temporary name does not end like ``path``. ``follow_links``: a ``path`` that is a
    symbolic link has the file it names replaced (the link stays); with False the link itself is
    replaced (the sweep's results folder writes nothing through a link).
    """
    with _renamed_into_place(_Pending(path, follow_links)) as pending:
        yield pending.tmp
        pending.synced()


def write_bytes(path, data: bytes, follow_links: bool = True) -> None:
    """Write ``data`` to ``path`` whole or not at all (see the module docstring)."""
    with _renamed_into_place(_Pending(path, follow_links)) as pending:
        pending.write(data)


@contextmanager
def _renamed_into_place(pending: _Pending):
    """Rename ``pending`` over its target when the block ends without an error; else remove it and
    raise the failure naming the target (the target unchanged)."""
    try:
        yield pending
        pending.rename()
    except OSError as error:
        pending.discard()
        raise _failure(error, pending.target) from None
    except BaseException:
        pending.discard()
        raise
    _fsync_folder(pending.target.parent)


def write_text(path, text: str, encoding: str = "utf-8") -> None:
    write_bytes(path, text.encode(encoding))


class FileSet:
    """The files of one command, renamed into place together once every one is written.

    Use through :func:`file_set`. :meth:`write_bytes`, :meth:`write_text` and :meth:`writing` (for
    a writer that needs a file name) write to a temporary name; :meth:`pending` is where a file's
    bytes are until then (to read back); :meth:`commit` renames them all, in the order written.
    Writing one file twice keeps the last. ``follow_links`` as for :func:`replacing`.
    """

    def __init__(self, follow_links: bool = True):
        self._files: dict[Path, _Pending] = {}
        self.follow_links = follow_links

    def _new(self, path) -> _Pending:
        key = Path(path)
        if key in self._files:
            self._files.pop(key).discard()
        pending = _Pending(key, self.follow_links)
        self._files[key] = pending
        return pending

    def write_bytes(self, path, data: bytes) -> Path:
        pending = self._new(path)
        try:
            pending.write(data)
        except OSError as error:
            raise _failure(error, pending.target) from None
        return Path(path)

    def write_text(self, path, text: str, encoding: str = "utf-8") -> Path:
        return self.write_bytes(path, text.encode(encoding))

    @contextmanager
    def writing(self, path):
        """Yield the temporary path a writer writes ``path`` to (by name)."""
        pending = self._new(path)
        try:
            yield pending.tmp
            pending.synced()
        except OSError as error:
            raise _failure(error, pending.target) from None

    def pending(self, path) -> Path:
        """Where ``path``'s new bytes are until :meth:`commit`."""
        return self._files[Path(path)].tmp

    def __contains__(self, path) -> bool:
        return Path(path) in self._files

    def commit(self) -> list[Path]:
        """Rename every file into place; return the paths, in the order written.

        A rename that fails (which a full disk does not cause) leaves the files renamed before it
        new and the rest as they were; the error names the file.
        """
        done = []
        files = list(self._files.items())
        try:
            for key, pending in files:
                try:
                    pending.rename()
                except OSError as error:
                    raise _failure(error, pending.target) from None
                done.append(key)
        finally:
            for key, pending in files[len(done):]:
                pending.discard()
            self._files.clear()
        for folder in {pending.target.parent for _, pending in files}:
            _fsync_folder(folder)
        return done

    def discard(self) -> None:
        for pending in self._files.values():
            pending.discard()
        self._files.clear()


@contextmanager
def file_set(follow_links: bool = True):
    """A :class:`FileSet` committed when the block ends without an error, discarded otherwise."""
    files = FileSet(follow_links)
    try:
        yield files
    except BaseException:
        files.discard()
        raise
    files.commit()
