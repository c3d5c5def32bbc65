"""Writing a set of outputs into a folder as a whole: staged beside it, moved into place at the end, under a lock.

The rules (`write_folder`):

* Every file is first written into a temporary folder beside the target (same file system); only when all of
  them are written is the target replaced, by two renames done with SIGINT and SIGTERM held back. A failed
  write (a full disk), an exception or Ctrl-C before that point leaves the target exactly as it was, and a
  write error names the file.
* The folder's previous outputs are replaced as a whole: what an earlier run wrote and this one does not
  (e.g. ``adev_accel.png`` of a run with other sensors) does not survive. Which files are ours is recorded in
  a manifest, `MANIFEST`.
* A folder holding files imuavar did not write is refused (`ForeignFilesError`) unless ``force``; then the new
  files are moved in one by one, our previous ones removed, and the other files left alone. The manifest also
  names the input; `check_writable` with ``source`` refuses a folder holding another input's outputs
  (`OtherInputError`; the command line's default folder: two logs of the same name, ``log.parquet`` and
  ``log.mat``, would otherwise replace each other in ``imuavar-out/log/``).
* One writer at a time: a lock file beside the target (``flock``, released when the process ends, however it
  ends) is held while staging and committing; a second run that finds it held fails at once
  (`OutputBusyError`) instead of mixing its files with the first one's.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import shutil
import signal
import tempfile
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path

from . import _json

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX: no lock (and a note in OutputBusyError's docstring)
    fcntl = None

MANIFEST = ".imuavar-outputs.json"
"""File in an output folder listing the files imuavar wrote there."""
LOCK_SUFFIX = ".imuavar-lock"  # of the lock file beside an output folder

_held: dict[Path, tuple[int, int]] = {}  # lock path -> (fd, depth), for re-entry within one process


class OutputBusyError(RuntimeError):
    """Another process is writing into the same output folder (it holds the folder's lock file)."""


class OutputNotWritableError(OSError):
    """Files cannot be created where an output is to go (a read-only or virtual file system, a file in the path)."""


class ForeignFilesError(FileExistsError):
    """The output folder holds files imuavar did not write."""


class OtherInputError(ForeignFilesError):
    """The output folder holds imuavar's outputs of another input."""


def input_id(source: str | os.PathLike[str]) -> str:
    """What a manifest records of the input: a file's or folder's real path, else the name (a data set's)."""
    return os.path.realpath(source) if os.path.exists(source) else str(source)


def not_writable(target: Path, where: Path, exc: OSError, what: str = "--out") -> OutputNotWritableError:
    """The one-line error for an output `target` (``--out``, or `what` names it) that cannot be created in `where`."""
    reason = exc.strerror or str(exc)
    return OutputNotWritableError(f"{what} {target}: cannot create files in {where} ({reason}); choose another {what}")


def check_creatable(target: str | os.PathLike[str], what: str = "--out") -> None:
    """Raise `OutputNotWritableError` unless files can be created where `target` is staged: beside it, in its
    nearest existing folder (a file is made and removed there; nothing is left). Run before the input is read."""
    where = Path(os.path.abspath(target)).parent
    while not where.exists():
        where = where.parent
    try:
        if not where.is_dir():
            raise NotADirectoryError(errno.ENOTDIR, "a file, not a folder")
        fd, probe = tempfile.mkstemp(prefix=".imuavar-probe-", dir=where)
    except OSError as exc:
        raise not_writable(target, where, exc, what) from None
    os.close(fd)
    os.unlink(probe)


def _lock_path(out_dir: Path) -> Path:
    return out_dir.parent / f".{out_dir.name}{LOCK_SUFFIX}"


@contextlib.contextmanager
def locked(out_dir: str | os.PathLike[str]) -> Iterator[Path]:
    """Hold the lock of output folder ``out_dir`` (creating its parent); re-entrant within a process.

    Raises
    ------
    OutputBusyError
        At once, if another process holds it.
    """
    out_dir = Path(os.path.abspath(out_dir))
    path = _lock_path(out_dir)
    if path in _held:
        fd, depth = _held[path]
        _held[path] = (fd, depth + 1)
        try:
            yield path
        finally:
            fd, depth = _held[path]
            _held[path] = (fd, depth - 1)
        return
    try:
        out_dir.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    except OSError as exc:
        raise not_writable(out_dir, out_dir.parent, exc) from None
    try:
        if fcntl is not None:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                raise OutputBusyError(f"another imuavar run is writing into {out_dir} (it holds {path}); wait "
                                      "for it to finish or choose another --out") from None
        _held[path] = (fd, 1)
        try:
            yield path
        finally:
            del _held[path]
    finally:
        os.close(fd)  # closing the descriptor releases the flock


def our_files(out_dir: Path) -> set[str]:
    """Names of the files the manifest of ``out_dir`` says imuavar wrote (empty if there is none).

    A folder from imuavar 0.1, which wrote no manifest, is recognised by its summary.json: the files its
    ``outputs`` list names are ours.
    """
    try:
        doc = json.loads((out_dir / MANIFEST).read_text(encoding="utf-8"))
        return {str(name) for name in doc["files"]} if doc.get("writer") == "imuavar" else set()
    except (OSError, ValueError, KeyError, TypeError):
        pass
    try:
        summary = json.loads((out_dir / "summary.json").read_text(encoding="utf-8"))
        if {"outputs", "axes", "fs_hz", "n_samples"} <= set(summary) and "summary.json" in summary["outputs"]:
            return {str(name) for name in summary["outputs"]}
    except (OSError, ValueError, TypeError):
        pass
    return set()


def foreign_files(out_dir: str | os.PathLike[str]) -> list[str]:
    """Entries of ``out_dir`` that imuavar did not write there (none if it does not exist)."""
    out_dir = Path(out_dir)
    if not out_dir.exists():
        return []
    if not out_dir.is_dir():
        raise NotADirectoryError(f"{out_dir} exists and is not a folder; choose another --out")
    ours = our_files(out_dir) | {MANIFEST}
    # a lock file is left beside each folder written (unlinking a lock another run may be opening is a race)
    return sorted(p.name for p in out_dir.iterdir() if p.name not in ours and not p.name.endswith(LOCK_SUFFIX))


def check_writable(out_dir: str | os.PathLike[str], force: bool, source: str | None = None) -> list[str]:
    """Raise `ForeignFilesError` if ``out_dir`` holds files we did not write and not ``force``, or
    `OtherInputError` if its manifest names an input other than ``source``; return the foreign files."""
    foreign = foreign_files(out_dir)
    if foreign and not force:
        shown = ", ".join(foreign[:3]) + (f" and {len(foreign) - 3} more" if len(foreign) > 3 else "")
        raise ForeignFilesError(f"{out_dir} holds files imuavar did not write ({shown}); choose a new or empty "
                                "--out, or pass --force to write into it anyway")
    if source is not None and not force:
        try:
            other = json.loads((Path(out_dir) / MANIFEST).read_text(encoding="utf-8")).get("input")
        except (OSError, ValueError, AttributeError):
            other = None
        if isinstance(other, str) and other != input_id(source):
            raise OtherInputError(f"{out_dir} holds the outputs of another input, {other}; choose another --out, "
                                  "or pass --force to replace them")
    return foreign


class Staging:
    """The temporary folder a run writes into; `path` gives the staged location of an output file."""

    def __init__(self, root: Path, target: Path) -> None:
        self.root, self.target = root, target
        self.names: list[str] = []

    @contextlib.contextmanager
    def file(self, name: str) -> Iterator[Path]:
        """Yield the staged path of output ``name``; an OSError while writing it names the final file."""
        try:
            yield self.root / name
        except OSError as exc:
            reason = exc.strerror or str(exc)
            raise OSError(exc.errno or errno.EIO, f"could not write {self.target / name}: {reason}; "
                          f"{self.target} was left as it was") from exc
        if name not in self.names:
            self.names.append(name)


def write_folder(out_dir: str | os.PathLike[str], write: Callable[[Staging], None], *, force: bool = False,
                 source: str | None = None) -> list[Path]:
    """Run ``write(staging)`` into a temporary folder, then replace ``out_dir``'s outputs by the files it wrote.

    See the module docstring for the rules; ``source``, the input the outputs are of, is recorded in the
    manifest. Returns the final paths of the files written (manifest excluded).

    Examples
    --------
    >>> import tempfile
    >>> out = Path(tempfile.mkdtemp()) / "out"
    >>> def write(stage):
    ...     with stage.file("a.txt") as path:
    ...         path.write_text("1")
    >>> [p.name for p in write_folder(out, write)]
    ['a.txt']
    """
    out_dir = Path(os.path.abspath(out_dir))
    with locked(out_dir):
        _remove_leftovers(out_dir)
        foreign = check_writable(out_dir, force)
        previous = our_files(out_dir) if out_dir.exists() else set()
        try:
            root = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.imuavar-tmp-", dir=out_dir.parent))
        except OSError as exc:
            raise not_writable(out_dir, out_dir.parent, exc) from None
        try:
            stage = Staging(root, out_dir)
            write(stage)
            _write_manifest(root, stage.names, source)
            _sync_folder(root, stage.names)
            with _signals_held():
                if foreign or _cannot_be_renamed(out_dir):
                    _merge(root, out_dir, stage.names, previous)
                else:
                    _swap(root, out_dir)
        finally:
            shutil.rmtree(root, ignore_errors=True)
        return [out_dir / name for name in stage.names]


def write_text_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file in the same folder and a rename."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            handle.write(text)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def _write_manifest(root: Path, names: Sequence[str], source: str | None = None) -> None:
    from . import __version__

    doc = {"writer": "imuavar", "imuavar_version": __version__, "files": list(names),
           **({"input": input_id(source)} if source is not None else {})}
    (root / MANIFEST).write_text(_json.dumps(doc, indent=2) + "\n", encoding="utf-8")


def _sync_folder(root: Path, names: Sequence[str]) -> None:
    for name in [*names, MANIFEST]:
        with open(root / name, "rb") as handle:
            os.fsync(handle.fileno())


def _swap(root: Path, out_dir: Path) -> None:
    """Replace ``out_dir`` (absent, empty, or holding only our outputs) by the staged folder."""
    if out_dir.exists():
        old = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.imuavar-old-", dir=out_dir.parent))
        os.rmdir(old)
        os.rename(out_dir, old)
        os.rename(root, out_dir)
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.rename(root, out_dir)


def _merge(root: Path, out_dir: Path, names: Sequence[str], previous: set[str]) -> None:
    """``force`` into a folder with other files: move ours in one by one, drop our stale ones, keep the rest."""
    for name in names:
        os.replace(root / name, out_dir / name)
    for name in previous - set(names):
        with contextlib.suppress(FileNotFoundError, IsADirectoryError):
            (out_dir / name).unlink()
    os.replace(root / MANIFEST, out_dir / MANIFEST)


def _cannot_be_renamed(out_dir: Path) -> bool:
    """The current directory (renaming it would strand the process) or a mount point."""
    if not out_dir.exists():
        return False
    return out_dir.samefile(Path.cwd()) or os.path.ismount(out_dir)


def _remove_leftovers(out_dir: Path) -> None:
    """Staging folders of runs into ``out_dir`` killed before they finished (we hold the lock: none is live)."""
    for pattern in (f".{out_dir.name}.imuavar-tmp-*", f".{out_dir.name}.imuavar-old-*"):
        for path in out_dir.parent.glob(pattern):
            shutil.rmtree(path, ignore_errors=True)


@contextlib.contextmanager
def _signals_held() -> Iterator[None]:
    """Defer SIGINT and SIGTERM (delivered on exit) so that the commit's renames are never cut in half."""
    if not hasattr(signal, "pthread_sigmask"):  # pragma: no cover - not POSIX
        yield
        return
    held = {signal.SIGINT, signal.SIGTERM}
    before = signal.pthread_sigmask(signal.SIG_BLOCK, held)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, before)
