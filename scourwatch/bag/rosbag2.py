"""rosbag2 bag folders with one MCAP file: write, inspect, check, recover, export. No rclpy here.

Layout (SPEC §5): ``<bag>/metadata.yaml`` + ``<bag>/<name>_0.mcap``; profile ``ros2``; schemas
``ros2msg`` with the full definition; messages ``cdr``; ``offered_qos_profiles`` and the type hash
in channel metadata; zstd chunks. The writer flushes every finished chunk to disk, so a recorder
killed with SIGKILL loses at most the chunk it was filling; ``recover`` rebuilds a valid bag from
the complete ones.
"""

from __future__ import annotations

import csv
import errno
import io
import json
import os
import struct
import zlib
from collections import defaultdict
from collections.abc import Iterator
from dataclasses import dataclass, field
from datetime import UTC
from pathlib import Path
from typing import Any

import yaml

from bridge_model.errors import UserError

MCAP_MAGIC = b"\x89MCAP0\r\n"
ROS_DISTRO = "jazzy"


class BagError(UserError):
    """The folder is not a readable bag; the message says what is wrong and where (one line)."""


# -- QoS ------------------------------------------------------------------------------------------


def qos_dict(reliability: str, durability: str, depth: int) -> dict[str, Any]:
    """A QoS profile as rosbag2 (version 9) writes it in metadata.yaml."""
    zero = {"sec": 0, "nsec": 0}
    return {
        "history": "keep_last",
        "depth": int(depth),
        "reliability": reliability,
        "durability": durability,
        "deadline": dict(zero),
        "lifespan": dict(zero),
        "liveliness": "automatic",
        "liveliness_lease_duration": dict(zero),
        "avoid_ros_namespace_conventions": False,
    }


# -- writing --------------------------------------------------------------------------------------


@dataclass
class _Topic:
    name: str
    type: str
    channel_id: int
    qos: list[dict[str, Any]]
    type_hash: str
    count: int = 0


class DiskFull(OSError):
    """The bag's filesystem has less free space than the writer keeps in reserve."""


class BagWriter:
    """Writes one rosbag2 folder. ``add_topic`` once per topic, then ``write`` raw CDR bytes.

    The writer stops (``DiskFull``) while the filesystem still has ``reserve_bytes`` free — room
    for the chunk in memory and the summary — so that a full disk leaves a closed, valid bag
    rather than a torn one.
    """

    def __init__(
        self,
        folder: str | Path,
        chunk_size: int = 256 * 1024,
        overwrite: bool = False,
        reserve_bytes: int | None = None,
    ) -> None:
        from mcap.writer import CompressionType, Writer

        self.folder = Path(folder)
        if self.folder.exists() and any(self.folder.iterdir()):
            if not overwrite:
                raise BagError(f"{self.folder}: exists and is not empty (choose another bag name)")
            for p in self.folder.iterdir():
                if p.is_file():
                    p.unlink()
        self.folder.mkdir(parents=True, exist_ok=True)
        self.mcap_name = f"{self.folder.name}_0.mcap"
        self._file = open(self.folder / self.mcap_name, "wb")
        self._writer = Writer(self._file, chunk_size=chunk_size, compression=CompressionType.ZSTD)
        self._writer.start(profile="ros2", library="scourwatch")
        self._schemas: dict[str, int] = {}
        self.topics: dict[str, _Topic] = {}
        self.first_ns: int | None = None
        self.last_ns: int | None = None
        self.closed = False
        self.custom_data: dict[str, str] = {}
        """rosbag2's custom_data (metadata.yaml) and an MCAP metadata record ``scourwatch``, at close."""
        self._final_size = 0
        self.reserve_bytes = reserve_bytes if reserve_bytes is not None else 2 * chunk_size + 256 * 1024

    def free_bytes(self) -> int:
        st = os.statvfs(self.folder)
        return st.f_bavail * st.f_frsize

    def add_topic(
        self, name: str, type_name: str, definition: str, qos: list[dict[str, Any]], type_hash: str = ""
    ) -> None:
        if name in self.topics:
            return
        sid = self._schemas.get(type_name)
        if sid is None:
            sid = self._writer.register_schema(name=type_name, encoding="ros2msg", data=definition.encode())
            self._schemas[type_name] = sid
        cid = self._writer.register_channel(
            topic=name,
            message_encoding="cdr",
            schema_id=sid,
            metadata={
                "offered_qos_profiles": yaml.safe_dump(qos, sort_keys=False),
                "topic_type_hash": type_hash,
            },
        )
        self.topics[name] = _Topic(name, type_name, cid, qos, type_hash)

    def write(self, topic: str, data: bytes, log_time_ns: int, publish_time_ns: int | None = None) -> None:
        free = self.free_bytes()
        if free < self.reserve_bytes + len(data):
            raise DiskFull(
                errno.ENOSPC,
                f"disk nearly full: {free} bytes free, {self.reserve_bytes} kept to close the bag",
            )
        t = self.topics[topic]
        self._writer.add_message(
            channel_id=t.channel_id,
            log_time=log_time_ns,
            data=data,
            publish_time=publish_time_ns if publish_time_ns is not None else log_time_ns,
            sequence=t.count,
        )
        t.count += 1
        self.first_ns = log_time_ns if self.first_ns is None else min(self.first_ns, log_time_ns)
        self.last_ns = log_time_ns if self.last_ns is None else max(self.last_ns, log_time_ns)
        self._file.flush()  # a finished chunk reaches the disk at once (crash safety)

    @property
    def size_bytes(self) -> int:
        return self._final_size if self._file.closed else self._file.tell()

    def close(self) -> None:
        if self.closed:
            return
        if self.custom_data:
            self._writer.add_metadata("scourwatch", dict(self.custom_data))
        self._writer.finish()
        self._final_size = self._file.tell()
        self._file.close()
        write_metadata(
            self.folder, [self.mcap_name], self._topic_rows(), self.first_ns, self.last_ns, self.custom_data
        )
        self.closed = True

    def _topic_rows(self) -> list[tuple[str, str, list[dict[str, Any]], str, int]]:
        return [(t.name, t.type, t.qos, t.type_hash, t.count) for t in self.topics.values()]


def write_metadata(
    folder: Path,
    files: list[str],
    topics: list[tuple[str, str, list[dict[str, Any]], str, int]],
    first_ns: int | None,
    last_ns: int | None,
    custom_data: dict[str, str] | None = None,
) -> None:
    count = sum(t[4] for t in topics)
    start = first_ns or 0
    duration = (last_ns - first_ns) if (first_ns is not None and last_ns is not None) else 0
    info = {
        "version": 9,
        "storage_identifier": "mcap",
        "duration": {"nanoseconds": duration},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": count,
        "topics_with_message_count": [
            {
                "topic_metadata": {
                    "name": name,
                    "type": type_name,
                    "serialization_format": "cdr",
                    "offered_qos_profiles": qos,
                    "type_description_hash": th,
                },
                "message_count": n,
            }
            for name, type_name, qos, th, n in topics
        ],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": files,
        "files": [
            {
                "path": f,
                "starting_time": {"nanoseconds_since_epoch": start},
                "duration": {"nanoseconds": duration},
                "message_count": count,
            }
            for f in files
        ],
        "custom_data": dict(custom_data or {}),
        "ros_distro": ROS_DISTRO,
    }
    tmp = folder / "metadata.yaml.tmp"
    tmp.write_text(yaml.safe_dump({"rosbag2_bagfile_information": info}, sort_keys=False))
    tmp.replace(folder / "metadata.yaml")


# -- reading --------------------------------------------------------------------------------------


def _metadata(folder: Path) -> dict[str, Any]:
    if not folder.exists():
        raise BagError(f"{folder}: no such bag folder")
    if not folder.is_dir():
        raise BagError(f"{folder}: not a bag folder (a rosbag2 bag is a directory with metadata.yaml)")
    meta = folder / "metadata.yaml"
    if not meta.exists():
        mcaps = sorted(folder.glob("*.mcap"))
        hint = f"; it holds {mcaps[0].name}: try 'scourwatch bag recover {folder}'" if mcaps else ""
        raise BagError(f"{folder}: not a bag: metadata.yaml is missing{hint}")
    try:
        data = yaml.safe_load(meta.read_text())
        info = data["rosbag2_bagfile_information"]
        if not isinstance(info, dict):
            raise TypeError("not a mapping")
    except (yaml.YAMLError, KeyError, TypeError) as exc:
        raise BagError(f"{meta}: not rosbag2 metadata ({type(exc).__name__}: {exc})") from None
    if info.get("storage_identifier") != "mcap":
        raise BagError(f"{meta}: storage {info.get('storage_identifier')!r} is not mcap")
    return info


def mcap_files(folder: Path, info: dict[str, Any] | None = None) -> list[Path]:
    info = info if info is not None else _metadata(folder)
    files = [folder / Path(p).name for p in info.get("relative_file_paths", [])]
    missing = [f.name for f in files if not f.exists()]
    if missing:
        raise BagError(f"{folder}: metadata.yaml lists {missing[0]}, which is missing")
    if not files:
        raise BagError(f"{folder}: metadata.yaml lists no MCAP file")
    return files


@dataclass
class TopicInfo:
    name: str
    type: str
    count: int
    qos: Any = None


@dataclass
class BagInfo:
    path: Path
    files: list[Path]
    size_bytes: int
    start_ns: int
    end_ns: int
    topics: list[TopicInfo]
    chunks: int
    compression: str
    custom_data: dict[str, str] = field(default_factory=dict)
    """metadata.yaml's custom_data (the recorder's alert verdicts: ``scourwatch.alerts_*``)."""

    @property
    def message_count(self) -> int:
        return sum(t.count for t in self.topics)

    @property
    def duration_s(self) -> float:
        return max(0, self.end_ns - self.start_ns) / 1e9

    def text(self) -> str:
        from datetime import datetime

        def ts(ns: int) -> str:
            return datetime.fromtimestamp(ns / 1e9, tz=UTC).strftime("%b %d %Y %H:%M:%S.%f")[:-3]

        lines = [
            f"Files:             {', '.join(f.name for f in self.files)}",
            f"Bag size:          {_human(self.size_bytes)}",
            "Storage id:        mcap",
            f"Duration:          {self.duration_s:.3f}s",
            f"Start:             {ts(self.start_ns)} ({self.start_ns / 1e9:.3f})",
            f"End:               {ts(self.end_ns)} ({self.end_ns / 1e9:.3f})",
            f"Messages:          {self.message_count}",
            f"Chunks:            {self.chunks} ({self.compression})",
            "Topic information:",
        ]
        width = max((len(t.name) for t in self.topics), default=0)
        for t in self.topics:
            lines.append(
                f"  Topic: {t.name:<{width}} | Type: {t.type} | Count: {t.count} | Serialization Format: cdr"
            )
        if "scourwatch.alerts_trusted" in self.custom_data:
            c = self.custom_data
            lines.append(
                f"Alerts:            {c['scourwatch.alerts_trusted']} trusted, "
                f"{c.get('scourwatch.alerts_flagged', '0')} flagged"
                f" (signers: {c.get('scourwatch.alert_signers', '?')})"
            )
            for flag in json.loads(c.get("scourwatch.alerts_flags", "[]") or "[]"):
                lines.append(f"  UNTRUSTED /scour/alerts #{flag.get('index')}: {flag.get('reason')}")
        return "\n".join(lines)


def _human(n: int) -> str:
    for unit in ("B", "KiB", "MiB", "GiB"):
        if n < 1024 or unit == "GiB":
            return f"{n:.1f} {unit}" if unit != "B" else f"{n} B"
        n /= 1024  # type: ignore[assignment]
    return f"{n} B"


def info(folder: str | Path) -> BagInfo:
    """Like `ros2 bag info`, from the MCAP summary (checked against metadata.yaml by `check`)."""
    from mcap.exceptions import McapError
    from mcap.reader import make_reader

    folder = Path(folder)
    meta = _metadata(folder)
    files = mcap_files(folder, meta)
    counts: dict[str, int] = defaultdict(int)
    types: dict[str, str] = {}
    start, end, chunks, compression = None, None, 0, ""
    for f in files:
        try:
            with open(f, "rb") as fh:
                summary = make_reader(fh).get_summary()
        except (McapError, struct.error, ValueError, OSError) as exc:
            raise BagError(
                f"{f}: unreadable MCAP summary ({exc}); run 'scourwatch bag check {folder}'"
            ) from None
        if summary is None or summary.statistics is None:
            raise BagError(
                f"{f}: no MCAP summary (not closed cleanly?); run 'scourwatch bag recover {folder}'"
            )
        st = summary.statistics
        for cid, n in st.channel_message_counts.items():
            ch = summary.channels[cid]
            counts[ch.topic] += n
            types[ch.topic] = summary.schemas[ch.schema_id].name
        for ch in summary.channels.values():
            counts.setdefault(ch.topic, 0)
            types.setdefault(ch.topic, summary.schemas[ch.schema_id].name)
        if st.message_count:
            start = st.message_start_time if start is None else min(start, st.message_start_time)
            end = st.message_end_time if end is None else max(end, st.message_end_time)
        chunks += st.chunk_count
        compression = next((c.compression for c in summary.chunk_indexes), compression) or compression
    topics = [TopicInfo(n, types[n], counts[n]) for n in sorted(counts)]
    return BagInfo(
        folder,
        files,
        sum(f.stat().st_size for f in files),
        start or 0,
        end or 0,
        topics,
        chunks,
        compression or "none",
        {str(k): str(v) for k, v in (meta.get("custom_data") or {}).items()},
    )


@dataclass
class CheckReport:
    ok: bool
    messages: int = 0
    chunks_ok: int = 0
    problems: list[str] = field(default_factory=list)
    per_topic: dict[str, int] = field(default_factory=dict)

    def text(self) -> str:
        head = "OK" if self.ok else "PROBLEMS"
        lines = [f"{head}: {self.messages} messages readable in {self.chunks_ok} complete chunks"]
        lines += [f"  - {p}" for p in self.problems]
        return "\n".join(lines)


def _scan(path: Path) -> tuple[list[Any], dict[int, Any], dict[int, Any], list[str]]:
    """Read an MCAP record by record, validating CRCs.

    Returns the message records of every complete chunk (a list per chunk), the schemas, the
    channels, and the problems found (what and at which byte; a missing footer is one).
    """
    from mcap.exceptions import McapError
    from mcap.records import Channel, Chunk, Footer, Message, Schema
    from mcap.stream_reader import StreamReader, breakup_chunk

    problems: list[str] = []
    schemas: dict[int, Any] = {}
    channels: dict[int, Any] = {}
    chunk_records: list[list[Any]] = []
    complete = False
    data = path.read_bytes()
    if not data.startswith(MCAP_MAGIC):
        return [], {}, {}, [f"{path.name}: not an MCAP file (bad magic at byte 0)"]
    stream = io.BytesIO(data)
    reader = StreamReader(stream, skip_magic=False, emit_chunks=True, validate_crcs=True)
    it = iter(reader.records)
    loose: list[Any] = []
    while True:
        offset = stream.tell()
        try:
            rec = next(it)
        except StopIteration:
            break
        except (McapError, struct.error, ValueError, zlib.error, EOFError) as exc:
            problems.append(f"{path.name}: unreadable record at byte {offset} of {len(data)}: {exc}")
            break
        except Exception as exc:
            problems.append(
                f"{path.name}: unreadable record at byte {offset} of {len(data)}: {type(exc).__name__}: {exc}"
            )
            break
        if isinstance(rec, Chunk):
            try:
                inner = breakup_chunk(rec, validate_crc=True)
            except Exception as exc:
                problems.append(
                    f"{path.name}: chunk at byte {offset} is corrupt ({type(exc).__name__}: {exc})"
                )
                continue
            for r in inner:
                if isinstance(r, Schema):
                    schemas[r.id] = r
                elif isinstance(r, Channel):
                    channels[r.id] = r
            chunk_records.append([r for r in inner if isinstance(r, Message)])
        elif isinstance(rec, Schema):
            schemas[rec.id] = rec
        elif isinstance(rec, Channel):
            channels[rec.id] = rec
        elif isinstance(rec, Message):
            loose.append(rec)
        elif isinstance(rec, Footer):
            complete = True
    if loose:
        chunk_records.append(loose)
    if not complete and not problems:
        problems.append(f"{path.name}: ends at byte {len(data)} without a footer (truncated, or not closed)")
    return chunk_records, schemas, channels, problems


def check(folder: str | Path) -> CheckReport:
    """CRCs, summary, index and readability to the end; every problem with its place."""
    folder = Path(folder)
    report = CheckReport(ok=True)
    try:
        meta = _metadata(folder)
        files = mcap_files(folder, meta)
    except BagError as exc:
        mcaps = sorted(Path(folder).glob("*.mcap")) if Path(folder).is_dir() else []
        if not mcaps:
            raise
        report.problems.append(str(exc))
        meta, files = {}, mcaps
    for f in files:
        chunk_records, _, channels, problems = _scan(f)
        report.problems += problems
        report.chunks_ok += len(chunk_records)
        for recs in chunk_records:
            for m in recs:
                report.messages += 1
                ch = channels.get(m.channel_id)
                topic = ch.topic if ch else f"<channel {m.channel_id}>"
                report.per_topic[topic] = report.per_topic.get(topic, 0) + 1
    if meta and not report.problems:
        # The summary (what `info` reports) must agree with what was read, topic by topic.
        try:
            summary = {t.name: t.count for t in info(folder).topics if t.count}
            if summary != report.per_topic:
                report.problems.append("MCAP summary statistics disagree with the messages read")
        except BagError as exc:
            report.problems.append(str(exc))
    if meta:
        listed = {
            t["topic_metadata"]["name"]: t["message_count"] for t in meta.get("topics_with_message_count", [])
        }
        for topic, n in listed.items():
            if report.per_topic.get(topic, 0) != n:
                report.problems.append(
                    f"metadata.yaml: {topic} lists {n} messages, {report.per_topic.get(topic, 0)} readable"
                )
    report.ok = not report.problems
    return report


def recover(folder: str | Path, out: str | Path | None = None) -> tuple[Path, int]:
    """Write a valid bag of every complete chunk of a damaged one; returns (bag, messages kept)."""
    folder = Path(folder)
    mcaps = sorted(folder.glob("*.mcap")) if folder.is_dir() else []
    if not mcaps:
        raise BagError(f"{folder}: no MCAP file to recover")
    out = Path(out) if out else folder.with_name(folder.name + "_recovered")
    writer = BagWriter(out)
    kept = 0
    for f in mcaps:
        chunk_records, schemas, channels, _ = _scan(f)
        for recs in chunk_records:
            for m in sorted(recs, key=lambda r: r.log_time):
                ch = channels.get(m.channel_id)
                if ch is None:
                    continue
                sc = schemas.get(ch.schema_id)
                if ch.topic not in writer.topics:
                    qos = yaml.safe_load(ch.metadata.get("offered_qos_profiles", "[]")) or []
                    writer.add_topic(
                        ch.topic,
                        sc.name if sc else "unknown",
                        sc.data.decode() if sc else "",
                        qos,
                        ch.metadata.get("topic_type_hash", ""),
                    )
                writer.write(ch.topic, m.data, m.log_time, m.publish_time)
                kept += 1
    writer.close()
    return out, kept


def iter_raw(
    folder: str | Path, topics: list[str] | None = None
) -> Iterator[tuple[str, str, bytes, int, int]]:
    """(topic, type, cdr bytes, log_time ns, publish_time ns) in log-time order."""
    from mcap.exceptions import McapError
    from mcap.reader import make_reader

    folder = Path(folder)
    for f in mcap_files(folder):
        try:
            with open(f, "rb") as fh:
                reader = make_reader(fh)
                for schema, channel, message in reader.iter_messages(topics=topics, log_time_order=True):
                    yield (
                        channel.topic,
                        schema.name if schema else "",
                        message.data,
                        message.log_time,
                        message.publish_time,
                    )
        except (McapError, struct.error, ValueError) as exc:
            raise BagError(f"{f}: unreadable ({exc}); run 'scourwatch bag check {folder}'") from None


def decoded(folder: str | Path, topics: list[str]) -> list[tuple[str, Any]]:
    """(topic, decoded message) of ``topics`` in log-time order (BagError if unreadable)."""
    from mcap.exceptions import McapError
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    out = []
    for f in mcap_files(Path(folder)):
        try:
            with open(f, "rb") as fh:
                reader = make_reader(fh, decoder_factories=[DecoderFactory()])
                for _, channel, _, msg in reader.iter_decoded_messages(topics=topics, log_time_order=True):
                    out.append((channel.topic, msg))
        except (McapError, struct.error, ValueError) as exc:
            raise BagError(f"{f}: unreadable ({exc}); run 'scourwatch bag check {folder}'") from None
    return out


def export_csv(folder: str | Path, topic: str, out: str | Path) -> int:
    """Decode one topic to CSV: one row per sample for AccelBlock, one per message otherwise."""
    from mcap_ros2.decoder import DecoderFactory

    folder = Path(folder)
    bi = info(folder)
    if topic not in {t.name for t in bi.topics}:
        raise BagError(f"{folder}: no topic {topic!r} (topics: {', '.join(t.name for t in bi.topics)})")
    from mcap.reader import make_reader

    rows = 0
    with open(out, "w", newline="") as fh:
        w = csv.writer(fh)
        header_done = False
        for f in bi.files:
            with open(f, "rb") as mf:
                reader = make_reader(mf, decoder_factories=[DecoderFactory()])
                for schema, _, message, msg in reader.iter_decoded_messages(topics=[topic]):
                    if schema is not None and schema.name == "scour_msgs/msg/AccelBlock":
                        if not header_done:
                            w.writerow(["pass_id", "sample_index", "time_s", "accel_m_s2", "log_time_ns"])
                            header_done = True
                        t0 = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
                        for k, a in enumerate(msg.accel):
                            w.writerow(
                                [
                                    msg.pass_id,
                                    msg.first_index + k,
                                    f"{t0 + k / msg.sample_rate_hz:.6f}",
                                    repr(a),
                                    message.log_time,
                                ]
                            )
                            rows += 1
                    else:
                        d = _flatten(msg)
                        if not header_done:
                            w.writerow(["log_time_ns", *d])
                            header_done = True
                        w.writerow([message.log_time, *d.values()])
                        rows += 1
    return rows


def _flatten(msg: Any, prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    slots = getattr(msg, "__slots__", None) or [k for k in vars(msg) if not k.startswith("_")]
    for k in slots:
        v = getattr(msg, k)
        key = f"{prefix}{k}"
        if hasattr(v, "__slots__") or (hasattr(v, "__dict__") and not isinstance(v, (str, bytes))):
            out.update(_flatten(v, key + "."))
        elif isinstance(v, (list, tuple)):
            out[key] = json.dumps(
                [_flatten(x) if hasattr(x, "__dict__") or hasattr(x, "__slots__") else x for x in v],
                default=str,
            )
        else:
            out[key] = v
    return out
