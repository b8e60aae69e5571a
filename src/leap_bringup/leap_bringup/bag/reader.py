"""Read a rosbag2 MCAP folder, tolerating a file cut short by a crash.

Files are read sequentially record by record; a truncated tail (the chunk being written when the
recorder died) ends that file's messages instead of failing, and is reported in ``FileScan``.
"""
import glob
import os
import struct
from dataclasses import dataclass, field

from mcap.exceptions import McapError
from mcap.records import Channel, Footer, Message, Schema
from mcap.stream_reader import StreamReader

from leap_bringup.bag import metadata as md


@dataclass
class BagMessage:
    topic: str
    type: str
    t_ns: int
    data: bytes


@dataclass
class FileScan:
    path: str
    complete: bool = False              # ended with an MCAP footer (summary present)
    error: str = ""                     # why reading stopped early, if it did
    record: md.FileRecord = None
    topics: dict = field(default_factory=dict)   # name -> TopicRecord (counts of this file)


def _channel_topic(channel, schemas, where):
    schema = schemas.get(channel.schema_id)
    type_name = schema.name if schema else ""
    qos = md.qos_list_from_yaml(channel.metadata.get("offered_qos_profiles", ""), where)
    return md.TopicRecord(channel.topic, type_name, channel.metadata.get("topic_type_hash", ""), qos)


def iter_file(path, scan=None):
    """Messages of one MCAP file in file order; fills ``scan`` (a FileScan) as it goes."""
    scan = scan or FileScan(path)
    scan.record = md.FileRecord(os.path.basename(path))
    schemas, channels = {}, {}
    try:
        with open(path, "rb") as fh:
            for rec in StreamReader(fh, validate_crcs=True).records:
                if isinstance(rec, Schema):
                    schemas[rec.id] = rec
                elif isinstance(rec, Channel):
                    channels[rec.id] = topic = _channel_topic(rec, schemas, path)
                    scan.topics.setdefault(topic.name, topic)
                elif isinstance(rec, Message):
                    topic = channels.get(rec.channel_id)
                    if topic is None:
                        raise md.BagError(f"{path}: message on undeclared channel {rec.channel_id}")
                    _count(scan, topic, rec.log_time)
                    yield BagMessage(topic.name, topic.type, rec.log_time, rec.data)
                elif isinstance(rec, Footer):
                    scan.complete = True
    except (McapError, struct.error, EOFError, ValueError) as exc:
        scan.error = f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__
    except FileNotFoundError:
        raise md.BagError(f"bag file {path}: not found") from None


def _count(scan, topic, t_ns):
    rec = scan.record
    if rec.message_count == 0:
        rec.start_ns = rec.end_ns = t_ns
    rec.start_ns, rec.end_ns = min(rec.start_ns, t_ns), max(rec.end_ns, t_ns)
    rec.message_count += 1
    scan.topics[topic.name].message_count += 1


def bag_files(directory):
    """The MCAP files of a bag folder: metadata.yaml's list when it is usable, else ``*.mcap``."""
    if not os.path.isdir(directory):
        if os.path.isfile(directory) and directory.endswith(".mcap"):
            return [directory]
        raise md.BagError(f"bag {directory}: no such folder")
    try:
        info = md.read_metadata(directory)
        files = [os.path.join(directory, p) for p in info["relative_file_paths"]]
        if all(os.path.exists(f) for f in files):
            return files
    except md.BagError:
        pass
    files = sorted(glob.glob(os.path.join(directory, "*.mcap")), key=_split_index)
    if not files:
        raise md.BagError(f"bag {directory}: no .mcap files")
    return files


def _split_index(path):
    stem = os.path.basename(path)[:-5]
    tail = stem.rsplit("_", 1)[-1]
    return (int(tail) if tail.isdigit() else -1, stem)


def read_messages(directory, topics=None, scans=None):
    """Every message of the bag, file after file (the recorder writes them in time order)."""
    wanted = set(topics) if topics else None
    for path in bag_files(directory):
        scan = FileScan(path)
        if scans is not None:
            scans.append(scan)
        for m in iter_file(path, scan):
            if wanted is None or m.topic in wanted:
                yield m


def read_decoded(directory, topics=None):
    """(BagMessage, decoded message) pairs: :func:`read_messages` decoded with rosbags' Jazzy
    type store (message classes with the ROS field names; no ROS install needed)."""
    from rosbags.typesys import Stores, get_typestore
    store = get_typestore(Stores.ROS2_JAZZY)
    for m in read_messages(directory, topics):
        yield m, store.deserialize_cdr(m.data, m.type)


def read_series(directory, topics):
    """(t0_ns, {topic: [(t_s, decoded message)]}) for each of ``topics`` (all of them keys, empty
    if not recorded), times in seconds from the bag's first message ``t0_ns`` (None: empty bag)."""
    series = {topic: [] for topic in topics}
    t0 = None
    for m, decoded in read_decoded(directory, topics=topics):
        t0 = m.t_ns if t0 is None else t0
        series[m.topic].append(((m.t_ns - t0) * 1e-9, decoded))
    return t0, series


def scan_bag(directory):
    """Read the whole bag once: per-file scans (counts, times, completeness) and merged topics."""
    scans = []
    for _ in read_messages(directory, scans=scans):
        pass
    topics = {}
    for scan in scans:
        for name, t in scan.topics.items():
            merged = topics.setdefault(name, md.TopicRecord(t.name, t.type, t.type_hash, t.offered_qos))
            merged.message_count += t.message_count
    return scans, list(topics.values())


def bag_topics(directory):
    """Topics of a bag (name, type, QoS) from metadata.yaml, or from the MCAP channels."""
    try:
        return md.topics_from_metadata(md.read_metadata(directory))
    except md.BagError:
        return scan_bag(directory)[1]
