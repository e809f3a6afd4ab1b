"""Malformed messages and requests of any ROS type, built from its interface definition (test support).

:func:`fuzz_cases` gives, for one message or request class, one instance per kind of bad input a node must
refuse without dying: empty arrays, arrays whose lengths disagree, NaN, infinities, unknown and duplicate
names (and the right names with bad values, so validation is passed only by the names), a million-element
array, stamps of zero and far in the future, extreme integers and strings that do not parse.
"""

from __future__ import annotations

import array
import importlib
import math
import re

BIG = 1_000_000
FLOATS = {"float", "double", "float32", "float64"}
INTS = {"int8": (-128, 127), "uint8": (0, 255), "int16": (-2 ** 15, 2 ** 15 - 1), "uint16": (0, 2 ** 16 - 1),
        "int32": (-2 ** 31, 2 ** 31 - 1), "uint32": (0, 2 ** 32 - 1), "int64": (-2 ** 63, 2 ** 63 - 1),
        "uint64": (0, 2 ** 64 - 1), "byte": (0, 255), "octet": (0, 255), "char": (0, 255)}
TYPECODE = {"float": "f", "double": "d", "float32": "f", "float64": "d", "int8": "b", "uint8": "B", "int16": "h",
            "uint16": "H", "int32": "i", "uint32": "I", "int64": "q", "uint64": "Q"}
KINDS = ("empty", "lengths_disagree", "nan", "inf", "unknown_names", "duplicate_names", "known_names_nan",
         "huge", "stamp_zero", "stamp_future", "extreme_ints", "unparsable_strings")
NAMES = ["l_knee", "l_hip", "r_hip", "l_hip_pitch", "r_knee", "l_ankle_pitch"]
KEYS = ("trial", "travel_time_s", "distance_m", "completed", "fell", "left_lane", "timed_out")  # /trial_result


def _cls(type_name: str):
    pkg, _, name = type_name.partition("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


class _Maker:
    def __init__(self, kind: str, names: list[str]) -> None:
        self.kind, self.names, self.depth, self.seq = kind, names, 0, 0
        self.budget = 3 * BIG  # elements a huge case may hold in all (memory stays bounded)

    def number(self, t: str):
        if t in FLOATS:
            return {"nan": math.nan, "known_names_nan": math.nan, "inf": math.inf}.get(self.kind, 1.0 if
                                                                                      self.kind != "empty" else 0.0)
        if t == "boolean":
            return True
        lo, hi = INTS[t]
        return hi if self.kind == "extreme_ints" else lo if self.kind == "empty" else min(hi, 1)

    def string(self, field: str):
        if self.kind == "unparsable_strings":
            return "{[not: yaml, \x01 nor json \u00e9" + "x" * 10_000
        if self.kind in ("unknown_names", "known_names_nan") and "name" in field:
            return "no_such_joint"
        return "" if self.kind == "empty" else "odom" if "frame" in field else "nope"

    def length(self, field: str, of_messages: bool = False) -> int:
        self.seq += 1
        if self.kind == "empty":
            return 0
        if self.kind == "lengths_disagree":
            return self.seq % 4  # 1, 2, 3, 0, ... : every array another length
        if self.kind == "huge":
            if of_messages:
                return 2 if self.depth else 1000  # a thousand at the top; the arrays inside take the million
            if self.budget >= BIG:
                self.budget -= BIG
                return BIG
        return 3

    def value(self, field: str, t: str):
        m = re.fullmatch(r"sequence<(.+?)(?:, \d+)?>", t)
        arr = re.fullmatch(r"(.+)\[(\d+)\]", t)
        if m or arr:
            inner = (m or arr).group(1)
            n = int(arr.group(2)) if arr else self.length(field, "/" in inner)
            if m and re.fullmatch(r"sequence<.+, (\d+)>", t):
                n = min(n, int(t.rsplit(",", 1)[1].strip(" >")))
            if inner.startswith("string") or inner.startswith("wstring"):
                if "name" in field and self.kind in ("duplicate_names", "known_names_nan", "unknown_names"):
                    base = self.names if self.kind == "known_names_nan" else \
                        [self.names[0]] * 2 if self.kind == "duplicate_names" else ["no_such_joint", self.names[0]]
                    return list(base)
                return [self.string(field)] * min(n, 10_000)
            if inner in TYPECODE:
                if self.kind == "huge" and not arr:
                    return array.array(TYPECODE[inner], bytes(array.array(TYPECODE[inner]).itemsize * n))
                return [self.number(inner)] * n
            if inner in INTS or inner == "boolean":
                v = self.number(inner)
                return bytes([v]) * n if inner in ("octet", "byte") else [v] * n
            if "/" in inner:
                self.depth += 1
                try:
                    if inner == "diagnostic_msgs/KeyValue" and self.kind not in ("empty", "lengths_disagree"):
                        n = max(n, len(KEYS))  # every key a reader looks up, each with the case's value
                    return [self.message(_cls(inner)) for _ in range(min(n, 1000))]
                finally:
                    self.depth -= 1
            return []
        if t.startswith("string") or t.startswith("wstring"):
            return self.string(field)
        if t in ("octet", "byte"):
            return bytes([self.number(t)])
        if t in FLOATS or t in INTS or t == "boolean":
            return self.number(t)
        self.depth += 1
        try:
            return self.message(_cls(t))
        finally:
            self.depth -= 1

    def key_value(self):
        """A ``diagnostic_msgs/KeyValue`` whose value is a number a node parses (``trial``: ``inf``, ...)."""
        kv = _cls("diagnostic_msgs/KeyValue")()
        self.seq += 1
        kv.key = KEYS[self.seq % len(KEYS)] if self.kind != "unknown_names" else "no_such_key"
        kv.value = {"nan": "nan", "known_names_nan": "nan", "inf": "inf", "extreme_ints": "1e999",
                    "unparsable_strings": "{[not a number", "empty": "", "huge": "9" * 10_000,
                    "stamp_future": "-inf", "duplicate_names": "True"}.get(self.kind, "1")
        return kv

    def message(self, cls):
        if f"{cls.__module__.split('.')[0]}/{cls.__name__}" == "diagnostic_msgs/KeyValue":
            return self.key_value()
        msg = cls()
        for field, t in cls.get_fields_and_field_types().items():
            if t == "builtin_interfaces/Time" or (field == "stamp" and "Time" in t):
                stamp = _cls("builtin_interfaces/Time")()
                if self.kind == "stamp_future":
                    stamp.sec, stamp.nanosec = 2 ** 31 - 1, 999_999_999
                setattr(msg, field, stamp)
                continue
            try:
                setattr(msg, field, self.value(field, t))
            except (AssertionError, TypeError, ValueError, OverflowError):
                pass  # the type refuses that value itself (a bound): its default stays
        return msg


def fuzz_cases(cls, names: list[str] | None = None) -> list[tuple[str, object]]:
    """``(kind, instance)`` of ``cls`` for every kind in :data:`KINDS`."""
    return [(kind, _Maker(kind, list(names or NAMES)).message(cls)) for kind in KINDS]
