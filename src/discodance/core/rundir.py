"""The run directory's files: every name, every write (atomic), the tables, and the lock.

A run is a directory (docs/runs.md). Each file here is written to a temporary name in the
same folder and renamed over the old one, so a reader (``discodance table``, a sweep deciding
what is done, a resume after a crash) sees the old file or the new one, never half of one.
A training process holds the directory's lock; a second writer is refused.
"""

from __future__ import annotations

import csv
import datetime
import fcntl
import hashlib
import io
import json
import os
import socket
from pathlib import Path

from discodance.core.errors import RunFileError, RunLocked

CONFIG = "config.json"            # the resolved configuration
MAZE = "maze.txt"                 # a drawn maze's map, copied in when the run starts: the run's own
PROVENANCE = "provenance.json"    # the versions, machine and command that made the run and each resume
EVAL = "eval.json"                # the final evaluation: the run's result (a sweep's "done" marker)
ROLLOUTS = "rollouts.npz"         # the rollouts behind eval.json, for figures
CHECKPOINT = "checkpoint.npz"     # the whole training state
PREVIOUS = "checkpoint.prev.npz"  # the checkpoint before it
METRICS = "metrics.csv"           # one row per chunk and seed
COVERAGE = "coverage.csv"         # one row per evaluation and seed
EVENTS = "events.csv"             # one row per growth of a seed's skill set
RETURNS = "returns.csv"           # finetuning: one row per evaluation and seed, the task's returns
SELECTION = "selection.json"      # finetuning: each pretrained skill's task return, the one chosen
TABLES = (METRICS, COVERAGE, EVENTS, RETURNS)
TENSORBOARD = "tb"                # tb/seed_<i>/: TensorBoard events
SKILLS_FIGURE = "skills.png"
COVERAGE_FIGURE = "coverage.png"
FRAMES_FIGURE = "frames.png"       # DMC: rendered frames of each skill
LOCK = ".lock"                    # held by the process training the run
SWEEP = "sweep.json"              # a sweep directory's record of its runs


def replace_atomically(path: Path, write, sync: bool = False) -> Path:
    """Write ``path`` through ``write(file)`` on a temporary file, then rename it into place
    (``sync``: flushed to disk first, for files that must survive a power cut)."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    try:
        with open(tmp, "wb") as f:
            write(f)
            if sync:
                f.flush()
                os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def write_text(path: Path, text: str) -> Path:
    return replace_atomically(path, lambda f: f.write(text.encode()))


def sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def write_json(path: Path, value) -> Path:
    return write_text(path, json.dumps(value, indent=2) + "\n")


def append_rows(path: Path, rows: list[dict]) -> None:
    """Append rows to a CSV table (a header first if the table is new), atomically."""
    path = Path(path)
    old = path.read_bytes() if path.exists() else b""
    text = io.StringIO()
    writer = csv.DictWriter(text, fieldnames=list(rows[0]), lineterminator="\n")
    if not old:
        writer.writeheader()
    writer.writerows(rows)
    replace_atomically(path, lambda f: f.write(old + text.getvalue().encode()))


def truncate_rows(path: Path, last_chunk: int) -> None:
    """Keep the header and the rows of chunks up to ``last_chunk`` (a resume drops the rows
    written after its checkpoint)."""
    path = Path(path)
    rows = read_table(path)
    if not rows:
        return
    text = io.StringIO()
    writer = csv.DictWriter(text, fieldnames=list(rows[0]), lineterminator="\n")
    writer.writeheader()
    writer.writerows(r for r in rows if r["chunk"] <= last_chunk)
    write_text(path, text.getvalue())


def read_table(path: Path) -> list[dict]:
    """Rows of a run's CSV table, every value a number (every table a run writes holds numbers
    only); RunFileError naming the file and line of anything else."""
    path = Path(path)
    if not path.exists():
        return []
    text = read_text(path)
    reader = csv.DictReader(io.StringIO(text, newline=""))
    rows = []
    try:
        for row in reader:
            if None in row or None in row.values():
                raise ValueError(f"{len(row) - (None in row)} fields where the header has {len(reader.fieldnames)}")
            rows.append({key: _number(value, key) for key, value in row.items()})
    except (ValueError, csv.Error) as err:
        raise RunFileError(f"{path} line {reader.line_num}: {err}; the table was changed outside discodance: restore "
                           f"it, or delete that line") from None
    if rows and "chunk" not in rows[0]:
        raise RunFileError(f"{path} has no chunk column; it is not a table discodance wrote: restore it")
    return rows


def _number(text: str, column: str):
    try:
        return int(text)
    except ValueError:
        try:
            return float(text)
        except ValueError:
            raise ValueError(f"{text!r} in column {column} is not a number") from None


def read_text(path: Path) -> str:
    """A run's text file as UTF-8; RunFileError if it is not (random bytes, another encoding)."""
    try:
        return Path(path).read_bytes().decode("utf-8")
    except UnicodeDecodeError as err:
        raise RunFileError(f"{path} is not UTF-8 text (byte {err.start + 1}); it was not written by discodance or "
                           f"is damaged: restore it from a backup") from None


def read_json(path: Path, kind: type = dict):
    """A run's JSON file, a ``kind`` at its top level; RunFileError naming the file otherwise."""
    try:
        value = json.loads(read_text(path))
    except json.JSONDecodeError as err:
        raise RunFileError(f"{path} is not valid JSON ({err.msg}, line {err.lineno} column {err.colno}); it is "
                           f"damaged or was cut short: restore it from a backup") from None
    if not isinstance(value, kind):
        raise RunFileError(f"{path} holds a JSON {type(value).__name__}, not the {kind.__name__} discodance writes; "
                           f"restore it from a backup")
    return value


def os_error(err: OSError) -> str:
    """An operating system's error as one sentence with its way out."""
    import errno
    what = f"{err.strerror or err}" + (f": {err.filename}" if err.filename else "")
    if err.errno == errno.ENOSPC:
        return f"{what} (the disk is full: free space, then run the command again)"
    if err.errno == errno.EDQUOT:
        return f"{what} (the disk quota is used up: free space, then run the command again)"
    if err.errno in (errno.EACCES, errno.EPERM):
        return f"{what} (permission denied: give a folder you can write to, or change its permissions)"
    if err.errno == errno.EROFS:
        return f"{what} (a read-only file system: give a folder on a writable one)"
    return what


def writable(folder: Path) -> None:
    """Refuse (RunFileError) a folder this process cannot write into, before any work that would
    end by writing there: the folder, or the nearest one above it that exists."""
    folder = Path(folder)
    probe = folder
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    if probe.exists() and not probe.is_dir():
        raise RunFileError(f"{probe} is a file, not a folder; give a folder")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise RunFileError(f"cannot write into {probe} (permission denied); give a folder you can write to "
                           f"(--out), or change its permissions")


def _try_flock(fd: int, path) -> bool:
    """Take the exclusive lock on ``fd``'s file if no other open file holds it. A file system
    that cannot lock is an error of its own, not a lock held by someone else."""
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return False
    except OSError as error:
        raise RunLocked(f"cannot lock {path}: {error.strerror}. Runs and sweeps lock their files so that two "
                        f"processes never write one run; put the output on a file system that supports flock "
                        f"(NFS with a lock service, NFSv4 or lockd; Lustre mounted with -o flock)") from None
    return True


def _flock_or_holder(fd: int, path) -> str | None:
    """Take the exclusive lock on ``fd``'s file: None if taken, else who holds it (its line)."""
    if _try_flock(fd, path):
        return None
    return os.read(fd, 4096).decode(errors="replace").strip() or "another process"


def claim(path: Path):
    """``path`` opened for appending under an exclusive lock, or None when another open file
    holds it. The lock lasts while this file, or a child process's inherited copy of it (its
    stdout, say), stays open: a sweep claims a run this way on the log its process writes."""
    f = open(path, "a")
    try:
        if _try_flock(f.fileno(), path):
            return f
    except BaseException:
        f.close()
        raise
    f.close()
    return None


def claimed(path: Path) -> bool:
    """Whether another open file holds ``path``'s lock (``claim``)."""
    if not Path(path).exists():
        return False
    fd = os.open(path, os.O_WRONLY | os.O_APPEND)  # (NFS grants an exclusive lock only to a writer)
    try:
        return not _try_flock(fd, path)
    finally:
        os.close(fd)


def lock_holder(run_dir: Path) -> str | None:
    """Who holds the run directory's lock (its holder's line), or None when no process does."""
    path = Path(run_dir) / LOCK
    if not path.exists():
        return None
    fd = os.open(path, os.O_RDONLY)  # (flock needs no write access: a folder read-only to us is fine)
    try:
        return _flock_or_holder(fd, path)
    finally:
        os.close(fd)  # and with it the lock, where this call took it


class RunLock:
    """An exclusive lock on a run directory for as long as a process writes it.

    ``fcntl.flock`` on ``.lock``: the kernel releases it when the holder exits, however it
    exits, so a crashed run never leaves a stale lock. The file names the holder (pid, host,
    time) for the refusal message.
    """

    def __init__(self, run_dir: Path):
        self.path = Path(run_dir) / LOCK
        self.fd = None

    def acquire(self) -> "RunLock":
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            holder = _flock_or_holder(fd, self.path)
        except BaseException:
            os.close(fd)
            raise
        if holder is not None:
            os.close(fd)
            raise RunLocked(f"{self.path.parent} is in use by {holder}: two processes writing one run "
                            f"would interleave its checkpoints and tables. Wait for that process to end "
                            f"(or stop it), or give this one another --out") from None
        since = datetime.datetime.now().isoformat(timespec="seconds")
        os.ftruncate(fd, 0)
        os.write(fd, f"pid {os.getpid()} on host {socket.gethostname()} (since {since})\n".encode())
        self.fd = fd
        return self

    def release(self) -> None:
        if self.fd is not None:
            os.close(self.fd)  # closing the descriptor drops the flock
            self.fd = None

    def __enter__(self) -> "RunLock":
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()
