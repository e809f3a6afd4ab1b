"""Read a recording (rosbag2-layout MCAP) into numpy arrays per topic, for analysis.

``load_bag(path)`` returns, per topic, the receive times, the header stamps (where the type has a
header), the decoded messages and every numeric field flattened to an array:
``data["/joint_states"].fields["position"]`` is an (N, joints) array,
``data["/odom"].fields["pose.pose.position.x"]`` an (N,) array. Executable ``bag_info PATH`` prints
a summary like ``ros2 bag info`` with a JSON last line.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from mcap.reader import make_reader
from rclpy.serialization import deserialize_message

from biped_msgs_py.msgdefs import message_class

__all__ = ["TopicData", "bag_file", "load_bag", "main"]

NUMERIC = (int, float, bool)


@dataclass
class TopicData:
    """One topic of a recording."""

    topic: str
    type: str
    log_time: np.ndarray
    messages: list = field(repr=False)
    stamp: np.ndarray | None = None
    fields: dict[str, np.ndarray] = field(default_factory=dict, repr=False)

    @property
    def names(self) -> list[str] | None:
        """Joint names of the first message for ``JointState``/``JointTrajectory`` topics."""
        if not self.messages:
            return None
        m = self.messages[0]
        return list(getattr(m, "name", None) or getattr(m, "joint_names", None) or []) or None


def bag_file(path: str | Path) -> Path:
    """Return the MCAP file of a bag folder (or the file itself)."""
    path = Path(path)
    if path.is_dir():
        files = sorted(path.glob("*.mcap"))
        if not files:
            raise FileNotFoundError(f"no .mcap file in {path}")
        return files[0]
    return path


def _flatten(msg, prefix: str, out: dict[str, object]) -> None:
    for name in msg.get_fields_and_field_types():
        value = getattr(msg, name)
        key = f"{prefix}{name}"
        if isinstance(value, NUMERIC):
            out[key] = value
        elif isinstance(value, np.ndarray) or (hasattr(value, "typecode") and hasattr(value, "tolist")):
            out[key] = np.asarray(value, dtype=float)
        elif isinstance(value, list | tuple) and value and all(isinstance(v, NUMERIC) for v in value):
            out[key] = np.asarray(value, dtype=float)
        elif hasattr(value, "get_fields_and_field_types"):
            _flatten(value, key + ".", out)


def _stack(rows: list[dict[str, object]]) -> dict[str, np.ndarray]:
    keys = set().union(*rows) if rows else set()
    out = {}
    for k in sorted(keys):
        vals = [r.get(k) for r in rows]
        if any(v is None for v in vals):
            continue
        shapes = {np.shape(v) for v in vals}
        if len(shapes) == 1:
            out[k] = np.asarray(vals, dtype=float)
    return out


def load_bag(path: str | Path, topics: Iterable[str] | None = None) -> dict[str, TopicData]:
    """Load a recording; ``topics`` limits it to some topics. Times are in seconds."""
    wanted = set(topics) if topics is not None else None
    raw: dict[str, tuple[str, list[int], list]] = {}
    with open(bag_file(path), "rb") as f:
        reader = make_reader(f)
        for schema, channel, message in reader.iter_messages(topics=list(wanted) if wanted else None):
            entry = raw.setdefault(channel.topic, (schema.name, [], []))
            entry[1].append(message.log_time)
            entry[2].append(message.data)
    out = {}
    for topic, (type_name, times, payloads) in raw.items():
        cls = message_class(type_name)
        msgs = [deserialize_message(d, cls) for d in payloads]
        rows = []
        for m in msgs:
            row: dict[str, object] = {}
            _flatten(m, "", row)
            rows.append(row)
        fields = _stack(rows)
        stamp = None
        if "header.stamp.sec" in fields:
            stamp = fields["header.stamp.sec"] + fields["header.stamp.nanosec"] * 1e-9
        out[topic] = TopicData(topic, type_name, np.asarray(times, dtype=np.int64) * 1e-9, msgs, stamp, fields)
    return out


def main(args: list[str] | None = None) -> None:
    """``bag_info PATH``: topics, types, counts, rates and duration; the last line is JSON."""
    parser = argparse.ArgumentParser(prog="bag_info", description="Summarise a recording")
    parser.add_argument("path", type=Path)
    ns = parser.parse_args(sys.argv[1:] if args is None else args)
    with open(bag_file(ns.path), "rb") as f:
        summary = make_reader(f).get_summary()
    if summary is None or summary.statistics is None:
        raise SystemExit(f"{ns.path}: no summary (file not closed cleanly?)")
    st = summary.statistics
    span = (st.message_end_time - st.message_start_time) * 1e-9
    topics = {}
    for cid, ch in summary.channels.items():
        n = st.channel_message_counts.get(cid, 0)
        topics[ch.topic] = {"type": summary.schemas[ch.schema_id].name, "count": n,
                            "rate_hz": round(n / span, 2) if span > 0 else None}
    print(f"Files:      {bag_file(ns.path)}\nDuration:   {span:.3f} s\nMessages:   {st.message_count}")
    for t, d in sorted(topics.items()):
        print(f"  {t:28s} {d['type']:40s} {d['count']:8d}  {d['rate_hz']} Hz")
    print(json.dumps({"duration_s": round(span, 3), "message_count": st.message_count, "topics": topics}))


if __name__ == "__main__":
    main()
