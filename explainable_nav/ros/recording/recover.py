"""Make a cut-off MCAP recording whole: ``explainable-nav recover IN.mcap [OUT.mcap]``.

A recorder killed with SIGKILL (or a power cut, a full disk) leaves a file without its summary
and footer: standard readers (``mcap``'s indexed reader, ``rosbags``, ``ros2 bag``) refuse it.
The recorder flushes every second, so everything up to the last flush is on disk as complete
chunks; :func:`complete_records` reads those in order and stops at the cut, and :func:`recover`
writes them into a new file with a summary, chunk and message indexes and statistics. Schemas,
channels (their QoS and type-hash metadata), message times and sequence numbers, and metadata
records are copied as they are.
"""

from __future__ import annotations

import os
import stat
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

from mcap.exceptions import McapError
from mcap.records import Channel, Header, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

from explainable_nav.core.documents import is_file
from explainable_nav.errors import InputError
from explainable_nav.ros.recording import schemas
MCAP_MAGIC = b"\x89MCAP0\r\n"


class RecoverError(InputError):
    """The input cannot be recovered, or the output cannot be written; the message says why."""


@dataclass(frozen=True)
class Recovered:
    """What :func:`recover` wrote."""

    source: Path
    output: Path
    messages: int
    topics: int
    was_complete: bool  # the input had its summary already (nothing was cut off)

    def __str__(self) -> str:
        state = "was complete" if self.was_complete else "had no summary (cut off)"
        return (f"{self.source} {state}: wrote {self.messages} messages on {self.topics} topics "
                f"with summary and indexes to {self.output}")


def complete_records(path: Path) -> Iterator[Schema | Channel | Message | Metadata | Header]:
    """Every complete record of an MCAP file in file order, chunks unpacked, up to the cut."""
    with open(path, "rb") as stream:
        records = iter(StreamReader(stream).records)
        while True:
            try:
                record = next(records)
            except StopIteration:
                return
            except Exception:  # noqa: BLE001 - the cut (a half record or chunk, a bad CRC): stop there
                return
            yield record


def has_summary(path: Path) -> bool:
    """True when the file ends with the MCAP footer magic (the recorder closed it)."""
    size = path.stat().st_size
    if size < 2 * len(MCAP_MAGIC):
        return False
    with open(path, "rb") as stream:
        stream.seek(-len(MCAP_MAGIC), 2)
        return stream.read() == MCAP_MAGIC


def default_output(source: Path) -> Path:
    """``IN.mcap`` -> ``IN.recovered.mcap`` beside it."""
    return source.with_name(f"{source.stem}.recovered.mcap")


def not_a_recording(src: Path) -> str:
    """Why ``src``, which is not a regular file, cannot be recovered: missing, or what it is."""
    try:
        mode = os.stat(src).st_mode
    except OSError:
        return f"{src}: no such file; give the .mcap file the recorder wrote"
    kind = ("a folder" if stat.S_ISDIR(mode) else "a FIFO (named pipe)" if stat.S_ISFIFO(mode)
            else "a device" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode) else "a socket" if stat.S_ISSOCK(mode)
            else "not a regular file")
    return f"{src}: {kind}, not a recording; give the .mcap file the recorder wrote"


def recover(source: str | Path, output: str | Path | None = None) -> Recovered:
    """Rewrite ``source`` into ``output`` (a new file; default :func:`default_output`)."""
    src = Path(source)
    if not is_file(src):
        raise RecoverError(not_a_recording(src))
    with open(src, "rb") as stream:
        head = stream.read(len(MCAP_MAGIC))
    if not head:
        raise RecoverError(f"{src}: the file is empty (0 bytes): the recorder wrote nothing to it, e.g. "
                           "the disk was full when it started; there is nothing to recover")
    if head != MCAP_MAGIC:
        raise RecoverError(f"{src}: not an MCAP file (it does not start with the MCAP magic bytes)")
    out = Path(output) if output else default_output(src)
    if out.resolve() == src.resolve():
        raise RecoverError(f"{out}: the output must be a new file, not the input")
    try:
        handle = open(out, "xb")
    except FileExistsError:
        raise RecoverError(f"{out}: exists already; give a new output file name") from None
    except OSError as exc:
        raise RecoverError(f"{out}: cannot create it ({exc.strerror}); give a writable path") from None
    try:
        with handle:
            messages, topics = _rewrite(src, handle)
    except OSError as exc:
        out.unlink(missing_ok=True)
        raise RecoverError(f"{out}: cannot write it ({exc.strerror})") from None
    except McapError as exc:
        out.unlink(missing_ok=True)
        raise RecoverError(f"{src}: cannot be rewritten ({exc})") from None
    return Recovered(src, out, messages, topics, has_summary(src))


def _rewrite(src: Path, handle) -> tuple[int, int]:
    writer = Writer(handle, compression=CompressionType.ZSTD)
    started = False
    schema_ids: dict[int, int] = {}
    channel_ids: dict[int, int] = {}
    messages = 0
    for record in complete_records(src):
        if isinstance(record, Header):
            writer.start(profile=record.profile or schemas.PROFILE, library=record.library)
            started = True
            continue
        if not started:
            writer.start(profile=schemas.PROFILE, library="explainable_nav recover")
            started = True
        if isinstance(record, Schema):
            schema_ids[record.id] = writer.register_schema(record.name, record.encoding, record.data)
        elif isinstance(record, Channel):
            channel_ids[record.id] = writer.register_channel(record.topic, record.message_encoding,
                                                             schema_ids.get(record.schema_id, 0),
                                                             dict(record.metadata))
        elif isinstance(record, Message) and record.channel_id in channel_ids:
            writer.add_message(channel_ids[record.channel_id], record.log_time, record.data, record.publish_time,
                               record.sequence)
            messages += 1
        elif isinstance(record, Metadata):
            writer.add_metadata(record.name, dict(record.metadata))
    if not started:
        writer.start(profile=schemas.PROFILE, library="explainable_nav recover")
    writer.finish()
    return messages, len(channel_ids)
