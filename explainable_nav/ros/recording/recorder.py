"""Record ROS 2 messages to an MCAP file that rosbag2, rosbags, mcap_ros2 and Foxglove read.

The file follows rosbag2's MCAP storage (Jazzy): profile ``ros2``, one ``ros2msg`` schema per type
built from the installed ``.msg`` files, ``cdr`` messages (``rclpy.serialization``, cut to their exact size: :mod:`explainable_nav.ros.recording.cdr`), and per channel
the ``offered_qos_profiles`` metadata that ``ros2 bag play`` uses to re-create the publisher.

>>> import tempfile
>>> from std_msgs.msg import String
>>> with McapRecorder(tempfile.mkdtemp()) as recorder:
...     recorder.record("/chatter", String(data="hi"), 10)
True

Nothing recorded is lost when the process is stopped with Ctrl-C or SIGTERM: the file is closed
(chunk, index and summary written) at exit, and buffered messages are flushed to disk every
``flush_interval`` seconds in between, so even a SIGKILL costs at most that much.
Under ``rclpy.init()`` (which owns SIGINT/SIGTERM and lets the process exit normally) the recorder
closes from ``atexit``; without rclpy's handlers it installs its own, chained to the previous ones.
Create the recorder after ``rclpy.init()`` in a node.

A failing disk (full, removed, read-only) never raises into the caller: the first ``OSError``
stops the recording, keeps what was written, and is handed once to ``on_error`` (the nodes put
it on their status topic); ``record()`` then returns False. A file cut off by SIGKILL or a
crash lacks its summary; ``explainable-nav recover`` (:mod:`explainable_nav.ros.recording.recover`)
rewrites it whole.
"""

from __future__ import annotations

import atexit
import contextlib
import os
import signal
import threading
import time
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, BinaryIO, Callable, Iterator

from mcap.writer import CompressionType, Writer

from explainable_nav.ros.recording import cdr, schemas
__all__ = ["McapRecorder", "RecorderError"]

LIBRARY = "explainable_nav recorder"


class RecorderError(RuntimeError):
    """The output file cannot be created or a message cannot be recorded."""


def _as_qos(qos_profile: Any) -> Any:
    from rclpy.qos import QoSProfile

    if qos_profile is None:
        return QoSProfile(depth=10)
    if isinstance(qos_profile, int):
        return QoSProfile(depth=qos_profile)
    return qos_profile


def _open_new_file(path_or_dir: Path, prefix: str) -> tuple[Path, Any]:
    """An exclusively created file: the path itself if it ends in .mcap, else a new one in the dir."""
    if path_or_dir.suffix == ".mcap":
        path_or_dir.parent.mkdir(parents=True, exist_ok=True)
        try:
            return path_or_dir, open(path_or_dir, "xb")
        except FileExistsError:
            raise RecorderError(f"recording file {path_or_dir} exists already; choose a new name") from None
    path_or_dir.mkdir(parents=True, exist_ok=True)
    stamp = datetime.now(timezone.utc).strftime("%Y%m%dT%H%M%SZ")
    for attempt in range(1000):
        suffix = f"_{attempt}" if attempt else ""
        candidate = path_or_dir / f"{prefix}_{stamp}{suffix}.mcap"
        try:
            return candidate, open(candidate, "xb")
        except FileExistsError:
            continue
    raise RecorderError(f"cannot find a free file name in {path_or_dir}")


class McapRecorder:
    """A thread-safe MCAP recorder; one file per instance (per run).

    ``path_or_dir``: a ``.mcap`` file to create, or a directory in which a new file named
    ``<prefix>_<UTC time>.mcap`` is created. ``flush_interval``: seconds between writes of buffered
    messages to disk (0 = after every message). ``handle_signals``: close cleanly on SIGINT/SIGTERM.
    ``on_error``: called once with a one-line reason when writing fails and the recording stops.
    ``stream``: an open binary file to write instead of creating one (tests use it to fail writes).
    """

    def __init__(self, path_or_dir: str | os.PathLike[str], *, prefix: str = "explainable_nav",
                 flush_interval: float = 1.0, compression: str = "zstd", handle_signals: bool = True,
                 on_error: Callable[[str], Any] | None = None, stream: BinaryIO | None = None) -> None:
        try:
            kind = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}[compression]
        except KeyError:
            raise RecorderError(f"compression {compression!r}: use zstd, lz4 or none") from None
        if flush_interval < 0:
            raise RecorderError(f"flush_interval {flush_interval}: must be >= 0 seconds")
        if stream is None:
            self.path, self._stream = _open_new_file(Path(path_or_dir), prefix)
        else:
            self.path, self._stream = Path(path_or_dir), stream
        self.on_error = on_error
        self.error: str | None = None  # why the recording stopped early, once it has
        self._writer = Writer(self._stream, compression=kind)
        try:
            self._writer.start(profile=schemas.PROFILE, library=LIBRARY)
        except OSError as exc:
            self._stream.close()
            raise RecorderError(_disk_reason(self.path, exc)) from None
        self._lock = threading.Lock()
        self._inside = threading.local()  # .active: this thread is in _locked(), for the signal handler
        self._pending_signal: tuple[int, Any] | None = None
        self._schemas: dict[str, int] = {}
        self._channels: dict[tuple[str, str], int] = {}
        self._sequence: dict[int, int] = {}
        self._dirty = False
        self._closed = False
        self._reported = False
        self.message_count = 0
        self._previous_handlers: dict[int, Any] = {}
        self._flush_interval = flush_interval
        self._stop_flusher = threading.Event()
        self._flusher: threading.Thread | None = None
        if flush_interval > 0:
            self._flusher = threading.Thread(target=self._flush_periodically, name="mcap-flush", daemon=True)
            self._flusher.start()
        # A strong reference on purpose: a recorder nobody closed still gets its summary at exit.
        atexit.register(self.close)
        if handle_signals:
            self._install_signal_handlers()

    # -- recording --------------------------------------------------------------------------

    def record(self, topic: str, msg: Any, qos_profile: Any = None, stamp_ns: int | None = None) -> bool:
        """Record ``msg`` on ``topic``; returns False (and records nothing) once closed.

        ``qos_profile``: the publisher's rclpy ``QoSProfile`` (an int = keep-last depth; None = 10);
        it is stored once per channel. ``stamp_ns``: log time, default now (wall clock, ns).
        """
        from rclpy.serialization import serialize_message

        name = schemas.type_name(msg)
        # the exact bytes: rmw's estimate may end in stray bytes that rosbags refuses (ros/recording/cdr.py)
        return self.record_serialized(topic, name, cdr.exact(msg, serialize_message(msg)), qos_profile, stamp_ns)

    def record_serialized(self, topic: str, type_name: str, data: bytes, qos_profile: Any = None,
                          stamp_ns: int | None = None) -> bool:
        """Record already-serialised CDR bytes (e.g. from a ``raw=True`` subscription)."""
        stamp = time.time_ns() if stamp_ns is None else int(stamp_ns)
        written = False
        with self._locked():
            if self._closed:
                return False
            try:
                channel = self._channel(topic, type_name, _as_qos(qos_profile))
                sequence = self._sequence[channel] = self._sequence[channel] + 1
                self._writer.add_message(channel_id=channel, log_time=stamp, data=data, publish_time=stamp,
                                         sequence=sequence)
                self.message_count += 1
                self._dirty = True
                if self._flush_interval == 0:
                    self._writer.flush()
                    self._dirty = False
                written = True
            except OSError as exc:
                self._fail(exc)
        self._report()
        return written

    @contextlib.contextmanager
    def _locked(self) -> Iterator[None]:
        """Hold the lock; a signal that arrives meanwhile in this thread is handled after release.
        The thread's mark is set before the acquire and cleared after the release: a signal in
        between (even while acquiring or releasing) must not close, as close() would wait on this
        thread's own lock for ever."""
        self._inside.active = True
        try:
            with self._lock:
                yield
        finally:
            self._inside.active = False
        pending, self._pending_signal = self._pending_signal, None
        if pending is not None:
            self._close_and_chain(*pending)

    def _channel(self, topic: str, type_name: str, qos_profile: Any) -> int:
        key = (topic, type_name)
        if key in self._channels:
            return self._channels[key]
        if type_name not in self._schemas:
            definition = schemas.message_definition(type_name)
            self._schemas[type_name] = self._writer.register_schema(
                name=type_name, encoding=schemas.SCHEMA_ENCODING, data=definition.encode("utf-8"))
        metadata = {"offered_qos_profiles": schemas.qos_yaml(qos_profile)}
        type_hash = schemas.type_hash(type_name)
        if type_hash:
            metadata["topic_type_hash"] = type_hash
        channel = self._writer.register_channel(topic=topic, message_encoding=schemas.MESSAGE_ENCODING,
                                                schema_id=self._schemas[type_name], metadata=metadata)
        self._channels[key] = channel
        self._sequence[channel] = 0
        return channel

    # -- durability -------------------------------------------------------------------------

    def _flush_periodically(self) -> None:
        while not self._stop_flusher.wait(self._flush_interval):
            with self._lock:
                if self._closed:
                    return
                if self._dirty:
                    try:
                        self._writer.flush()
                    except OSError as exc:
                        self._fail(exc)
                    self._dirty = False
            self._report()

    def _fail(self, exc: OSError) -> None:
        """Caller holds the lock: stop recording after a write error, keeping what is on disk."""
        self._closed = True
        self.error = _disk_reason(self.path, exc)
        self._stop_flusher.set()
        with contextlib.suppress(OSError):
            self._stream.close()  # what the kernel has is kept; `recover` makes it readable

    def _report(self) -> None:
        """Hand a write error to ``on_error`` once, outside the lock (it may record a status)."""
        with self._lock:
            error, callback = self.error, self.on_error
            if error is None or self._reported:
                return
            self._reported = True
        if callback is not None:
            callback(error)

    def close(self) -> None:
        """Write the summary (statistics, indexes) and close the file. Idempotent."""
        with self._locked():
            if self._closed:
                return
            self._closed = True
            try:
                self._writer.finish()
            except OSError as exc:
                self._fail(exc)
            finally:
                with contextlib.suppress(OSError):
                    self._stream.close()
        self._report()
        self._stop_flusher.set()
        atexit.unregister(self.close)
        self._restore_signal_handlers()

    @property
    def closed(self) -> bool:
        return self._closed

    def __enter__(self) -> "McapRecorder":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- signals ----------------------------------------------------------------------------

    def _install_signal_handlers(self) -> None:
        if threading.current_thread() is not threading.main_thread():
            return  # Python delivers signals to the main thread only; atexit still closes the file
        if _rclpy_owns_signals():
            return  # rclpy shuts the context down and the process exits normally: atexit closes
        for signum in (signal.SIGINT, signal.SIGTERM):
            previous = signal.getsignal(signum)
            if previous is None:
                continue  # installed by C code we cannot chain to; leave it alone
            self._previous_handlers[signum] = previous
            signal.signal(signum, self._on_signal)

    def _restore_signal_handlers(self) -> None:
        if threading.current_thread() is not threading.main_thread():
            return
        for signum, previous in self._previous_handlers.items():
            if signal.getsignal(signum) == self._on_signal:
                signal.signal(signum, previous)
        self._previous_handlers.clear()

    def _on_signal(self, signum: int, frame: Any) -> None:
        previous = self._previous_handlers.get(signum, signal.SIG_DFL)
        if getattr(self._inside, "active", False):
            # Interrupted while this thread holds the lock (inside record() or close()): closing
            # now would deadlock or cut a record in half; _locked() finishes, then handles it.
            self._pending_signal = (signum, previous)
            return
        self._close_and_chain(signum, previous, frame)

    def _close_and_chain(self, signum: int, previous: Any, frame: Any = None) -> None:
        self.close()  # restores the previous handlers
        if callable(previous):
            previous(signum, frame)
        elif previous == signal.SIG_DFL:
            # Die of the signal as the process would have without us (exit status -signum).
            signal.signal(signum, signal.SIG_DFL)
            os.kill(os.getpid(), signum)


def _disk_reason(path: Path, exc: OSError) -> str:
    what = exc.strerror or type(exc).__name__
    return (f"recording {path}: {what}; recording stopped (planning goes on), the file keeps what was written "
            f"before; free space and restart the node to record again")


def _rclpy_owns_signals() -> bool:
    try:
        from rclpy.signals import SignalHandlerOptions, get_current_signal_handlers_options
    except ImportError:
        return False
    return get_current_signal_handlers_options() != SignalHandlerOptions.NO
