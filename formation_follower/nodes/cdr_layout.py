"""CDR layouts of the stamped messages the nodes exchange, as ``struct`` formats.

Layout (OMG XTypes 1.3, 7.4.3; ROS 2 messages are final structures): a 4-byte
encapsulation header (representation id, big-endian, then 2 option bytes), then the
fields in order, each aligned to its size relative to the end of that header: to 8
for ``float64`` in plain CDR (XCDR1, ids 0x0000 BE / 0x0001 LE, what Fast DDS and
rclpy write), to 4 in plain XCDR2 (ids 0x0006 BE / 0x0007 LE). A string is a
``uint32`` length that counts its terminating NUL, then the bytes. ``std_msgs/Header``
is ``int32 sec, uint32 nanosec, string frame_id``.

Every message here is a header, maybe more strings (Odometry's ``child_frame_id``),
then fixed-size fields (:class:`Layout`). One ``struct`` format covers a whole
message for given string lengths: :meth:`Layout.format` builds it, with the fields
not wanted (read: skipped; written: zero) and the alignment padding as pad bytes.
Frame ids are fixed per node, so the readers and writers compile it once per length.
"""

from __future__ import annotations

from dataclasses import dataclass

NS = 1_000_000_000  # nanoseconds per second

#: representation id -> (struct byte order, alignment of the 8-byte fields)
REPRESENTATIONS = {0x0000: (">", 8), 0x0001: ("<", 8), 0x0006: (">", 4), 0x0007: ("<", 4)}
#: the encapsulation header rclpy writes: plain CDR, little-endian, no options
ENCAPSULATION = b"\x00\x01\x00\x00"
#: sizes (bytes) of the field kinds, by struct format character
SIZES = {"d": 8, "f": 4, "B": 1, "i": 4, "I": 4}

#: ``(first, count)`` runs of field indices: which fields a reader reads or a writer writes
Runs = tuple[tuple[int, int], ...]


class CdrError(ValueError):
    """A buffer this reader does not handle (representation, truncation, encoding), or
    values a writer cannot pack."""


@dataclass(frozen=True)
class Layout:
    """The CDR layout of a stamped message: ``std_msgs/Header``, ``strings`` more
    strings, then fixed-size fields.

    Parameters
    ----------
    typename : str
        ``pkg/msg/Name`` (for the fallback to ``rclpy.serialization``).
    fields : str
        One struct format character per field after the strings, in order: ``d``
        float64, ``f`` float32, ``B`` uint8 (Range: ``"B" + "f" * 5``).
    strings : int
        Strings between the header and the fields (Odometry: 1, child_frame_id).
    """

    typename: str
    fields: str
    strings: int = 0

    def format(self, lengths: tuple[int, ...], select: Runs, align8: int = 8,
               tail: bool = True) -> str:
        """The struct format (no byte order) of a message after its encapsulation header.

        Parameters
        ----------
        lengths : tuple of int
            The strings' CDR lengths (bytes with the NUL): frame_id first.
        select : Runs
            The fields that get a format character; the others become pad bytes.
        align8 : int
            Alignment of the 8-byte fields: 8 (XCDR1) or 4 (XCDR2).
        tail : bool
            False: stop after the last selected field (a reader needs no more bytes).

        Returns
        -------
        str
            ``i I`` (stamp sec, nanosec), then per string ``I <n>s`` (length, bytes with
            the NUL), then the selected fields, with padding: unpacking gives sec,
            nanosec, (length, bytes) per string, then the selected values in order.
        """
        if len(lengths) != 1 + self.strings:
            raise ValueError(f"{self.typename}: {len(lengths)} strings, expected "
                             f"{1 + self.strings}")
        chosen = {j for first, count in select for j in range(first, first + count)}
        if not chosen <= set(range(len(self.fields))):
            raise ValueError(f"{self.typename}: fields {sorted(chosen)} outside "
                             f"0..{len(self.fields) - 1}")
        tokens: list[tuple[int, str]] = [(1, "i"), (1, "I")]
        pos = 8  # relative to the end of the encapsulation header

        def add(count: int, char: str) -> None:
            if count == 0:
                return
            if tokens and tokens[-1][1] == char and char != "s":
                tokens[-1] = (tokens[-1][0] + count, char)
            else:
                tokens.append((count, char))

        for n in lengths:
            add(-pos % 4, "x")
            pos += -pos % 4
            add(1, "I")
            tokens.append((n, "s"))
            pos += 4 + n
        last = max(chosen, default=-1) if not tail else len(self.fields) - 1
        for j, char in enumerate(self.fields[:last + 1]):
            size = SIZES[char]
            pad = -pos % min(size, align8)
            add(pad, "x")
            if j in chosen:
                add(1, char)
            else:
                add(size, "x")
            pos += pad + size
        return "".join(f"{c}{k}" if k == "s" or c > 1 else k for c, k in tokens)


#: the layouts of the stamped messages the nodes publish and read
ODOMETRY = Layout("nav_msgs/msg/Odometry", "d" * 85, strings=1)
POINT_STAMPED = Layout("geometry_msgs/msg/PointStamped", "d" * 3)
POSE_STAMPED = Layout("geometry_msgs/msg/PoseStamped", "d" * 7)
TWIST_STAMPED = Layout("geometry_msgs/msg/TwistStamped", "d" * 6)
RANGE = Layout("sensor_msgs/msg/Range", "B" + "f" * 5)

# Odometry's float64 fields: pose.position (0-2), pose.orientation (3-6),
# pose.covariance (7-42), twist.linear (43-45), twist.angular (46-48), twist.covariance.
#: what ``common.fill_odometry`` fills: the pose and the linear velocity
ODOMETRY_RUNS: Runs = ((0, 7), (43, 3))


def stamp_parts(t: float) -> tuple[int, int]:
    """(sec, nanosec) of a time in seconds, as ``common.time_msg`` rounds it.

    Raises
    ------
    ValueError
        A negative time (as ``rclpy.time.Time``).
    """
    ns = int(round(t * 1e9))
    if ns < 0:
        raise ValueError(f"stamp {t!r} s: negative")
    return divmod(ns, NS)
