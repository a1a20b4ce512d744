"""Reader of divcam's shared-memory frames (docs/shm-protocol.md).

    import divcam_shm
    with divcam_shm.Reader("cam0", timeout=5.0) as reader:
        frame = reader.next(timeout=1.0)          # None on timeout
        print(frame.sequence, frame.missed, frame.measurement.distance_m)
        image = frame.image()                     # numpy array, e.g. (H, W) for GREY
        g = frame.geometry                        # output pixel (u, v) -> undistorted point
        xi = ((u - g.principal_x) / g.pixels_per_unit, (v - g.principal_y) / g.pixels_per_unit)

Reader is the NativeReader over the C library libdivcam-shm when it is installed (its
atomic loads order the seqlock on every CPU), else the PythonReader, which needs nothing
but the standard library and is exact on x86 (BACKEND says which). DIVCAM_SHM_LIBRARY
names the library's file if it is not on the loader's path; DIVCAM_SHM_BACKEND=python
chooses the PythonReader regardless.

Both map the segment read-only, copy frames out under each slot's seqlock and retry a
torn copy, count in `missed` the frames of the epoch that went by unread, sleep on the
header's futex word, and re-attach to a replaced segment (producer restart). Only a
segment owned by this user, root or `producer_uid`, and writable by its owner only, is
trusted; its header must describe the object it is in, and every read ends at its timeout.

Also a command line consumer: python3 -m divcam_shm NAME [--frames N] [--json]
[--timeout S] [--producer-uid UID].
"""

import argparse
import json
import os
import sys
import time

from .abi import (ABI_VERSION, MAGIC, MEAS_BOARD_IN_VIEW, MEAS_DISTANCE_VALID,  # noqa: F401
                  MEAS_FROM_EARLIER_FRAME, MEAS_RAILS_DISABLED, STATE_CLOSED, STATE_INIT,
                  STATE_LIVE, STATE_REPLACED, Error, Frame, Geometry, Header, Measurement)
from .native_reader import NativeReader, load_library
from .python_reader import PythonReader

_library = None if os.environ.get("DIVCAM_SHM_BACKEND") == "python" else load_library()
BACKEND = "native" if _library is not None else "python"


def Reader(name, timeout=0.0, producer_uid=None):
    """A consumer of the segment NAME (without the leading '/'), waiting up to `timeout`
    seconds for it to appear. Trusted are segments of this user, root and, if given,
    producer_uid (the user the producer runs as)."""
    if _library is not None:
        return NativeReader(name, timeout, producer_uid, library=_library)
    return PythonReader(name, timeout, producer_uid)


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
            "rails": [list(r) for r in m.rails[:m.rails_valid]],
            "geometry": frame.geometry._asdict()}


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
