"""Reader of divcam's shared-memory frames (docs/shm-protocol.md); no build step.

    import divcam_shm
    with divcam_shm.Reader("cam0", timeout=5.0) as reader:
        frame = reader.next(timeout=1.0)          # None on timeout
        print(frame.sequence, frame.missed, frame.measurement.distance_m)
        image = frame.image()                     # numpy array, e.g. (H, W) for GREY

The segment is mapped read-only (PROT_READ), frames are copied out under each slot's
seqlock and the copy retried when the producer rewrote the slot meanwhile, `missed`
counts the frames of the epoch that went by unread, waiting sleeps on the header's
futex word, and a replaced segment (producer restart) is re-attached. Only a segment
owned by this user, root or `producer_uid`, and writable by its owner only, is trusted;
its header must describe the object it is in, and every read ends at its timeout.

Also a command line consumer: python3 -m divcam_shm NAME [--frames N] [--json]
[--timeout S] [--producer-uid UID].

Memory ordering: the reader's loads are plain loads from Python. That is enough on x86
(loads are not reordered with loads); on weakly ordered CPUs (ARM) a torn copy could in
rare cases go undetected, so use the C or C++ consumer there when that matters.
"""

import argparse
import ctypes
import ctypes.util
import errno
import json
import os
import platform
import struct
import sys
import time
from collections import namedtuple

MAGIC = 0x314D485343564944  # "DIVCSHM1"
ABI_VERSION = 1
HEADER_SIZE = 4096
SLOT_HEADER_SIZE = 256
SLOT_ALIGN = 4096
MIN_SLOTS, MAX_SLOTS = 2, 1024

STATE_INIT, STATE_LIVE, STATE_CLOSED, STATE_REPLACED = 0, 1, 2, 3
MEAS_DISTANCE_VALID = 1 << 0
MEAS_RAILS_DISABLED = 1 << 1
MEAS_FROM_EARLIER_FRAME = 1 << 2
MEAS_BOARD_IN_VIEW = 1 << 3

# Offsets in divcam_shm_header and divcam_shm_slot (include/divcam/shm_abi.h).
_HEADER = struct.Struct("<QIIIIQQQQIIIIQiIq")  # magic ... created_realtime_ns, 96 bytes
_WAKE_FUTEX, _HEAD_SEQUENCE, _HEARTBEAT = 128, 136, 144
_STATE = 84
_FRAME = struct.Struct("<QqqQIIIIQdddII12d")   # divcam_shm_frame, 184 bytes at slot + 8
assert _HEADER.size == 96 and _FRAME.size == 184

Header = namedtuple("Header", "magic abi_version header_size slot_header_size slot_count "
                    "slot_size slots_offset segment_size pixel_capacity fourcc width height "
                    "stride epoch producer_pid state created_realtime_ns")
Measurement = namedtuple("Measurement", "distance_m sigma_m flags rails_valid rails")

_BYTES_PER_PIXEL = {"GREY": 1, "YUYV": 2, "UYVY": 2, "BGR3": 3, "NV12": 1, "YU12": 1}  # plane 0
_PROT_READ, _MAP_SHARED, _FUTEX_WAIT = 1, 1, 0
_SYS_FUTEX = {"x86_64": 202, "aarch64": 98, "riscv64": 98, "armv7l": 240, "i686": 240}

_libc = ctypes.CDLL(ctypes.util.find_library("c"), use_errno=True)
_libc.mmap.restype = ctypes.c_void_p
_libc.mmap.argtypes = [ctypes.c_void_p, ctypes.c_size_t, ctypes.c_int, ctypes.c_int,
                       ctypes.c_int, ctypes.c_long]
_libc.munmap.argtypes = [ctypes.c_void_p, ctypes.c_size_t]
_libc.syscall.restype = ctypes.c_long


class _Timespec(ctypes.Structure):
    _fields_ = [("tv_sec", ctypes.c_long), ("tv_nsec", ctypes.c_long)]


class Error(Exception):
    """A segment that does not exist or cannot be read."""


class Frame:
    """One frame copied out of the segment."""

    def __init__(self, fields, pixels, missed, epoch, reattached):
        (self.sequence, self.capture_ns, self.publish_ns, self.source_sequence, self.fourcc,
         self.width, self.height, self.stride, self.pixel_bytes, self.alpha,
         distance_m, sigma_m, flags, rails_valid, *rails) = fields
        self.measurement = Measurement(distance_m, sigma_m, flags, rails_valid,
                                       [tuple(rails[3 * i:3 * i + 3]) for i in range(4)])
        self.pixels = pixels
        self.missed = missed
        self.epoch = epoch
        self.reattached = reattached

    @property
    def format(self):
        return struct.pack("<I", self.fourcc).decode("ascii", "replace")

    def image(self):
        """The pixels as a numpy array: (H, W) GREY, (H, W, 3) BGR24, (H, W, 2) YUYV/UYVY,
        (H*3/2, W) NV12 and YU12 (the layout OpenCV's cvtColor takes)."""
        import numpy as np
        rows_of = {"GREY": (self.height, 1), "BGR3": (self.height, 3), "YUYV": (self.height, 2),
                   "UYVY": (self.height, 2), "NV12": (self.height * 3 // 2, 1),
                   "YU12": (self.height * 3 // 2, 1)}
        if self.format not in rows_of:
            raise ValueError("pixel format %r has no array layout here" % self.format)
        rows, channels = rows_of[self.format]
        plane = np.frombuffer(self.pixels, dtype=np.uint8)[:rows * self.stride]
        plane = plane.reshape(rows, self.stride)[:, :self.width * channels]
        return plane.reshape(rows, self.width, channels) if channels > 1 else plane


class _Segment:
    """A read-only mapping of one segment object."""

    def __init__(self, path, producer_uid):
        self.fd = os.open(path, os.O_RDONLY | os.O_CLOEXEC)
        self.address = None
        try:
            st = os.fstat(self.fd)
            _check_owner(path, st, producer_uid)
            self.inode = (st.st_dev, st.st_ino)
            self.size = st.st_size
            if self.size < HEADER_SIZE:
                raise _NotReady()
            address = _libc.mmap(None, self.size, _PROT_READ, _MAP_SHARED, self.fd, 0)
            if address in (None, ctypes.c_void_p(-1).value):
                raise Error("%s: mmap: %s" % (path, os.strerror(ctypes.get_errno())))
            self.address = address
            self.header = Header(*_HEADER.unpack(self.read(0, _HEADER.size)))
            self._check(path)
        except BaseException:
            self.close()
            raise

    def _check(self, path):
        h = self.header
        if h.magic == 0:
            raise _NotReady()
        if h.magic != MAGIC:
            raise Error("%s is not a divcam segment (wrong magic)" % path)
        if h.abi_version != ABI_VERSION:
            raise Error("%s: its ABI version is %d, this reader knows %d"
                        % (path, h.abi_version, ABI_VERSION))
        if h.header_size != HEADER_SIZE or h.slot_header_size != SLOT_HEADER_SIZE:
            raise Error("%s: its header or slot header size differs from ABI version 1" % path)
        if not MIN_SLOTS <= h.slot_count <= MAX_SLOTS:
            raise Error("%s: it has %d slots, allowed %d to %d"
                        % (path, h.slot_count, MIN_SLOTS, MAX_SLOTS))
        # Python's integers do not wrap, so the sums are exact; they must give the object.
        slot_size = -(-(SLOT_HEADER_SIZE + h.pixel_capacity) // SLOT_ALIGN) * SLOT_ALIGN
        if (h.slots_offset != HEADER_SIZE or h.slot_size != slot_size
                or h.segment_size != h.slots_offset + h.slot_count * h.slot_size
                or h.segment_size != self.size):
            raise Error("%s: its layout (%d slots of %d pixel bytes) is inconsistent with the "
                        "object's %d bytes" % (path, h.slot_count, h.pixel_capacity, self.size))
        # A format this reader does not know is no error; a known one must fit.
        fmt = struct.pack("<I", h.fourcc).decode("ascii", "replace")
        if fmt in _BYTES_PER_PIXEL:
            if not (1 <= h.width <= 65535 and 1 <= h.height <= 65535):
                raise Error("%s: its frame size %dx%d is outside 1x1 to 65535x65535"
                            % (path, h.width, h.height))
            if h.stride < h.width * _BYTES_PER_PIXEL[fmt]:
                raise Error("%s: its stride %d is less than a row of %d pixels"
                            % (path, h.stride, h.width))
            rows = h.height + ((h.height + 1) // 2 if fmt in ("NV12", "YU12") else 0)
            if rows * h.stride > h.pixel_capacity:
                raise Error("%s: its %dx%d frames do not fit into its pixel capacity of %d bytes"
                            % (path, h.width, h.height, h.pixel_capacity))

    def read(self, offset, size):
        return ctypes.string_at(self.address + offset, size)

    def u64(self, offset):
        return ctypes.c_uint64.from_address(self.address + offset).value

    def u32(self, offset):
        return ctypes.c_uint32.from_address(self.address + offset).value

    def close(self):
        if self.address is not None:
            _libc.munmap(self.address, self.size)
            self.address = None
        if self.fd >= 0:
            os.close(self.fd)
            self.fd = -1


class _NotReady(Exception):
    pass


def _check_owner(path, st, producer_uid):
    """Trusts a segment of this user, root or producer_uid that only its owner may write."""
    if st.st_uid not in (os.geteuid(), 0, producer_uid):
        raise Error("%s is not trusted: it is owned by uid %d, not by this user (uid %d), root "
                    "or %s" % (path, st.st_uid, os.geteuid(),
                               "the producer uid %d" % producer_uid if producer_uid is not None
                               else "a configured producer uid"))
    if st.st_mode & 0o022:
        raise Error("%s is not trusted: others than its owner may write it (mode %04o)"
                    % (path, st.st_mode & 0o7777))


class Reader:
    """A consumer of the segment NAME (without the leading '/'). Trusted are segments of
    this user, root and, if given, producer_uid (the user the producer runs as)."""

    def __init__(self, name, timeout=0.0, producer_uid=None):
        name = name[1:] if name.startswith("/") else name
        if not name or "/" in name or name in (".", "..") or len(name) > 200:
            raise Error("shared-memory name %r is invalid: allowed are 1 to 200 characters "
                        "without '/'" % name)
        self.name = name
        self.producer_uid = producer_uid
        self._path = "/dev/shm/" + name  # where glibc's shm_open keeps the objects
        self.torn_reads = 0
        self.reattaches = 0
        self._reattached = False
        deadline = time.monotonic() + timeout
        while True:
            try:
                self._segment = _Segment(self._path, producer_uid)
                break
            except (FileNotFoundError, _NotReady):
                if time.monotonic() >= deadline:
                    raise Error("shared memory /%s does not exist or is still being created"
                                % name) from None
                time.sleep(0.01)
        head = self._segment.u64(_HEAD_SEQUENCE)
        self._last = head - 1 if head > 0 else 0  # history before attaching is not missed

    @property
    def header(self):
        return self._segment.header

    @property
    def epoch(self):
        return self._segment.header.epoch

    def heartbeat_age(self):
        """Seconds since the producer's last heartbeat (CLOCK_MONOTONIC)."""
        stamp = struct.unpack("<q", self._segment.read(_HEARTBEAT, 8))[0]
        return time.clock_gettime(time.CLOCK_MONOTONIC) - stamp * 1e-9

    def next(self, timeout=None):
        """The frame after the last one read, waiting up to `timeout` seconds (None: no
        limit). None on timeout."""
        return self._read(timeout, latest=False)

    def latest(self, timeout=None):
        """The newest frame (frames in between count as missed)."""
        return self._read(timeout, latest=True)

    def close(self):
        self._segment.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _read(self, timeout, latest):
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            s = self._segment
            wake = s.u32(_WAKE_FUTEX)  # before the head: a commit in between ends the wait
            head = s.u64(_HEAD_SEQUENCE)
            # Wanted frames that are all being rewritten (a producer that died mid-frame
            # leaves its slot odd) are waited for like new ones: next commit or deadline.
            if head > self._last:
                frame = self._copy(head, latest, deadline)
                if frame is not None:
                    return frame
            if s.u32(_STATE) != STATE_LIVE and self._reattach():
                continue
            remaining = None
            if deadline is not None:
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    if self._reattach():
                        continue
                    return None
            self._futex_wait(s, wake, remaining)

    def _copy(self, head, latest, deadline):
        s, h = self._segment, self._segment.header
        want = head if latest else self._last + 1
        if head - want >= h.slot_count:
            want = head - h.slot_count + 1
        while want <= head:
            slot = h.slots_offset + ((want - 1) % h.slot_count) * h.slot_size
            before = s.u64(slot)
            if before & 1:
                want += 1
                continue
            fields = _FRAME.unpack(s.read(slot + 8, _FRAME.size))
            pixels = s.read(slot + SLOT_HEADER_SIZE, min(fields[8], h.pixel_capacity))
            if s.u64(slot) != before:
                self.torn_reads += 1
                if deadline is not None and time.monotonic() >= deadline:
                    return None
                continue
            if fields[0] != want:
                want += 1
                continue
            frame = Frame(fields, pixels, want - self._last - 1, h.epoch, self._reattached)
            self._reattached = False
            self._last = want
            return frame
        return None

    def _reattach(self):
        try:
            st = os.stat(self._path)
            if (st.st_dev, st.st_ino) == self._segment.inode:
                return False
            successor = _Segment(self._path, self.producer_uid)
        except (OSError, _NotReady, Error):
            return False
        self._segment.close()
        self._segment = successor
        self._last = 0
        self._reattached = True
        self.reattaches += 1
        return True

    @staticmethod
    def _futex_wait(segment, expected, remaining):
        number = _SYS_FUTEX.get(platform.machine())
        if number is None:  # unknown ABI: sleep briefly instead
            time.sleep(min(remaining, 0.001) if remaining is not None else 0.001)
            return
        ts = None
        if remaining is not None:
            ts = _Timespec(int(remaining), int((remaining % 1) * 1e9))
        r = _libc.syscall(ctypes.c_long(number), ctypes.c_void_p(segment.address + _WAKE_FUTEX),
                          ctypes.c_int(_FUTEX_WAIT), ctypes.c_uint32(expected),
                          ctypes.byref(ts) if ts is not None else None, None, ctypes.c_int(0))
        if r == -1 and ctypes.get_errno() not in (errno.EAGAIN, errno.EINTR, errno.ETIMEDOUT):
            raise Error("futex wait: %s" % os.strerror(ctypes.get_errno()))


def _frame_record(frame):
    m = frame.measurement
    valid = bool(m.flags & MEAS_DISTANCE_VALID)
    now = time.clock_gettime_ns(time.CLOCK_MONOTONIC)
    return {"sequence": frame.sequence, "missed": frame.missed, "epoch": frame.epoch,
            "reattached": frame.reattached, "source_sequence": frame.source_sequence,
            "capture_ns": frame.capture_ns, "publish_ns": frame.publish_ns,
            "latency_ms": (now - frame.publish_ns) * 1e-6, "format": frame.format,
            "width": frame.width, "height": frame.height, "alpha": frame.alpha,
            "distance_m": m.distance_m if valid else None,
            "sigma_m": m.sigma_m if valid else None, "flags": m.flags,
            "rails": [list(r) for r in m.rails[:m.rails_valid]]}


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python3 -m divcam_shm",
                                     description="Print the frames of a divcam segment.")
    parser.add_argument("name", help="shared-memory name (the daemon's publish.shm_name)")
    parser.add_argument("--frames", type=int, default=0, help="stop after N frames (0: never)")
    parser.add_argument("--json", action="store_true", help="one JSON object per frame")
    parser.add_argument("--timeout", type=float, default=10.0,
                        help="seconds to wait for the segment and each frame (0: no limit)")
    parser.add_argument("--producer-uid", type=int, default=None,
                        help="also trust a segment owned by this uid (the producer's user)")
    args = parser.parse_args(argv)
    limit = None if args.timeout == 0 else args.timeout
    try:
        reader = Reader(args.name, timeout=limit if limit is not None else 1e9,
                        producer_uid=args.producer_uid)
        count = 0
        while args.frames == 0 or count < args.frames:
            frame = reader.next(timeout=limit)
            if frame is None:
                raise Error("no frame from /%s within %g s" % (args.name, args.timeout))
            record = _frame_record(frame)
            if args.json:
                print(json.dumps(record), flush=True)
            else:
                distance = ("%.4f m" % record["distance_m"]) if record["distance_m"] is not None \
                    else "-"
                print("seq %d missed %d latency %.3f ms distance %s"
                      % (frame.sequence, frame.missed, record["latency_ms"], distance), flush=True)
            count += 1
    except Error as e:
        print("divcam_shm: error: %s" % e, file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
