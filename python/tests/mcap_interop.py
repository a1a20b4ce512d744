#!/usr/bin/env python3
"""Interoperability of divcam's recordings with the independent `mcap` package (PyPI).

  mcap_interop.py read FILE --frames N      check a divcam recording, print a JSON summary
  mcap_interop.py write FILE [--zstd]       write a recording the way another tool would

`read` exits non-zero, naming the failed check, when the file is not what
docs/recording-format.md promises; the C++ test (tests/record/python_interop_test.cpp)
runs both directions.
"""
import argparse
import json
import struct
import sys

from mcap.reader import make_reader
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

FRAME_ENCODING = "x-divcam-rawframe"
FRAME_HEADER = struct.Struct("<4sIIIqQ")  # fourcc, width, height, stride, timestamp ns, sequence


def frame_bytes(fourcc, height, stride):
    """Bytes of all planes, as include/divcam/image/pixel_format.hpp lays them out."""
    if fourcc in (b"NV12", b"YU12"):
        return stride * height + stride * ((height + 1) // 2)
    return stride * height


def check(condition, what):
    if not condition:
        sys.exit("mcap_interop: check failed: " + what)


def read(path, expected_frames):
    # 1. The stream reader with CRC validation: every chunk CRC and the data section CRC.
    with open(path, "rb") as f:
        records = sum(1 for _ in StreamReader(f, validate_crcs=True).records)
    # 2. The seeking reader through the summary and the indexes.
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        check(summary is not None and summary.statistics is not None, "the file has a summary with statistics")
        frame_channels = {cid for cid, ch in summary.channels.items() if ch.message_encoding == FRAME_ENCODING}
        check(len(frame_channels) == 1, "one frame channel")
        (frame_channel,) = frame_channels
        schema = summary.schemas[summary.channels[frame_channel].schema_id]
        check(schema.name == "divcam.RawFrame" and schema.encoding == FRAME_ENCODING, "the frame schema")
        counted = summary.statistics.channel_message_counts[frame_channel]
        check(counted == expected_frames, f"statistics count {counted} frames, expected {expected_frames}")

        frames, formats, json_messages = 0, set(), 0
        for schema, channel, message in reader.iter_messages():
            if channel.message_encoding == "json":
                check(schema.encoding == "jsonschema", "JSON channels carry a JSON Schema")
                json.loads(schema.data)
                json.loads(message.data)
                json_messages += 1
                continue
            fourcc, width, height, stride, timestamp, sequence = FRAME_HEADER.unpack_from(message.data)
            payload = len(message.data) - FRAME_HEADER.size
            if fourcc == b"MJPG":
                check(message.data[FRAME_HEADER.size:FRAME_HEADER.size + 2] == b"\xff\xd8", "MJPEG frames are JPEGs")
            else:
                check(payload == frame_bytes(fourcc, height, stride),
                      f"{fourcc} {width}x{height} stride {stride} carries {payload} bytes")
            check(message.log_time == timestamp, "log_time is the capture timestamp")
            check(message.sequence == sequence & 0xFFFFFFFF, "the MCAP sequence is the frame's, mod 2^32")
            formats.add(f"{fourcc.decode()} {width}x{height}")
            frames += 1
        check(frames == expected_frames, f"iterated {frames} frames, expected {expected_frames}")
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
    print(json.dumps({"records": records, "frames": frames, "json_messages": json_messages,
                      "formats": sorted(formats), "metadata": metadata}))


def write(path, zstd):
    """Seven 16x8 GREY frames with pixel (x, y) of frame i = (7 i + x + 3 y) mod 256, a
    JSON channel and the calibration, as tests/record/python_interop_test.cpp expects."""
    with open(path, "wb") as f:
        writer = Writer(f, compression=CompressionType.ZSTD if zstd else CompressionType.NONE,
                        enable_data_crcs=True, chunk_size=300)
        writer.start(profile="", library="python mcap interop test")
        frame_schema = writer.register_schema("divcam.RawFrame", FRAME_ENCODING, b"raw frame")
        frames = writer.register_channel("/python/frames", FRAME_ENCODING, frame_schema)
        json_schema = writer.register_schema("Note", "jsonschema", json.dumps({"type": "object"}).encode())
        notes = writer.register_channel("/python/notes", "json", json_schema)
        writer.add_metadata("divcam.calibration", {"alpha": "-0.1", "width": "16", "height": "8"})
        for i in range(7):
            pixels = bytes((7 * i + x + 3 * y) % 256 for y in range(8) for x in range(16))
            timestamp = 1_000_000 + 2_000_000 * i
            header = FRAME_HEADER.pack(b"GREY", 16, 8, 16, timestamp, 40 + i)
            writer.add_message(frames, log_time=timestamp, publish_time=timestamp, sequence=40 + i,
                               data=header + pixels)
            writer.add_message(notes, log_time=timestamp, publish_time=timestamp, sequence=i,
                               data=json.dumps({"i": i}).encode())
        writer.finish()


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    r = sub.add_parser("read")
    r.add_argument("file")
    r.add_argument("--frames", type=int, required=True)
    w = sub.add_parser("write")
    w.add_argument("file")
    w.add_argument("--zstd", action="store_true")
    args = parser.parse_args()
    if args.command == "read":
        read(args.file, args.frames)
    else:
        write(args.file, args.zstd)


if __name__ == "__main__":
    main()
