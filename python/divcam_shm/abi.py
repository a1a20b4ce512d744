"""The shared-memory ABI as Python sees it (include/divcam/shm_abi.h, docs/shm-protocol.md):
constants, the byte layouts of the header and the frame record, and the frame."""

import struct
from collections import namedtuple

MAGIC = 0x314D485343564944  # "DIVCSHM1"
ABI_VERSION = 2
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
HEADER = struct.Struct("<QIIIIQQQQIIIIQiIq")  # magic ... created_realtime_ns, 96 bytes
WAKE_FUTEX, HEAD_SEQUENCE, HEARTBEAT = 128, 136, 144
STATE = 84
FRAME = struct.Struct("<QqqQIIIIQdddII12d7dII")  # divcam_shm_frame, 248 bytes at slot + 8
assert HEADER.size == 96 and FRAME.size == 248

Header = namedtuple("Header", "magic abi_version header_size slot_header_size slot_count "
                    "slot_size slots_offset segment_size pixel_capacity fourcc width height "
                    "stride epoch producer_pid state created_realtime_ns")
Measurement = namedtuple("Measurement", "distance_m sigma_m flags rails_valid rails")
# Where the pixels are in the lens's coordinates (divcam_shm_geometry): output pixel (u, v)
# shows the undistorted point ((u - principal_x), (v - principal_y)) / pixels_per_unit of
# Eq. 1's normalised coordinates, whose ray is (xi, focal_c) when focal_c > 0.
Geometry = namedtuple("Geometry", "scale pixels_per_unit principal_x principal_y focal_c "
                      "source_center_x source_center_y source_width source_height")


class Error(Exception):
    """A segment that does not exist or cannot be read."""


class Frame:
    """One frame copied out of the segment: `fields` are FRAME's, unpacked."""

    def __init__(self, fields, pixels, missed, epoch, reattached):
        (self.sequence, self.capture_ns, self.publish_ns, self.source_sequence, self.fourcc,
         self.width, self.height, self.stride, self.pixel_bytes, self.alpha,
         distance_m, sigma_m, flags, rails_valid, *rest) = fields
        rails, geometry = rest[:12], rest[12:]
        self.measurement = Measurement(distance_m, sigma_m, flags, rails_valid,
                                       [tuple(rails[3 * i:3 * i + 3]) for i in range(4)])
        self.geometry = Geometry(*geometry)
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


def version_mismatch(path, version):
    """The error of a segment whose producer writes another ABI version."""
    return ("%s: its producer writes ABI version %d, this reader reads version %d (update the %s)"
            % (path, version, ABI_VERSION, "producer, divcamd" if version < ABI_VERSION
               else "consumer, divcam_shm"))
