#!/usr/bin/env python3
"""Interoperability of divcam's recordings with independent PyPI packages: `mcap`,
`mcap-protobuf-support` with `foxglove-schemas-protobuf` for the Foxglove schemas,
`mcap-ros2-support` for ROS 2's sensor_msgs/msg/Image and CompressedImage, and
`jsonschema` for the JSON channels.

  mcap_interop.py read FILE --frames N     check a divcam recording (JSON messages validated
                                           against their channel's JSON Schema), print its
                                           frames, camera calibrations and JSON messages
  mcap_interop.py write FILE [--compression none|zstd|lz4]
                                           write divcam.RawFrame frames as an older divcam did
  mcap_interop.py write-images FILE --schemas foxglove|ros2 --jpeg J [--bgr RAW --size WxH --count N]
                 [--compression C]        write Foxglove or ROS 2 image frames as another tool would

`read` exits non-zero, naming the failed check, when the file is not what
docs/recording-format.md promises; the C++ test (tests/record/python_interop_test.cpp)
runs all three and checks what they print or write against the frames it knows.
"""
import argparse
import json
import struct
import sys

import jsonschema

from foxglove_schemas_protobuf.CameraCalibration_pb2 import CameraCalibration
from foxglove_schemas_protobuf.CompressedImage_pb2 import CompressedImage
from foxglove_schemas_protobuf.RawImage_pb2 import RawImage
from google.protobuf import descriptor_pb2
from mcap.reader import make_reader
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer
from mcap_protobuf.decoder import DecoderFactory
from mcap_protobuf.writer import Writer as ProtobufWriter
from mcap_ros2.decoder import DecoderFactory as Ros2DecoderFactory
from mcap_ros2.writer import Writer as Ros2Writer

FRAME_ENCODING = "x-divcam-rawframe"
FRAME_HEADER = struct.Struct("<4sIIIqQ")  # fourcc, width, height, stride, timestamp ns, sequence
ROS2_IMAGES = ("sensor_msgs/msg/Image", "sensor_msgs/msg/CompressedImage")
# The ROS 2 definitions as rosbag2 stores them (ros2msg: the type's .msg, then each
# dependency after a line of '=' and "MSG: <type>"), written here independently of divcam.
ROS2_HEADER = """
================================================================================
MSG: std_msgs/msg/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/msg/Time
int32 sec
uint32 nanosec
"""
ROS2_IMAGE = """std_msgs/Header header
uint32 height
uint32 width
string encoding
uint8 is_bigendian
uint32 step
uint8[] data""" + ROS2_HEADER
ROS2_COMPRESSED_IMAGE = """std_msgs/Header header
string format
uint8[] data""" + ROS2_HEADER


def frame_bytes(fourcc, height, stride):
    """Bytes of all planes, as include/divcam/image/pixel_format.hpp lays them out."""
    if fourcc in (b"NV12", b"YU12"):
        return stride * height + stride * ((height + 1) // 2)
    return stride * height


def check(condition, what):
    if not condition:
        sys.exit("mcap_interop: check failed: " + what)


def check_descriptor(schema, message_class):
    """The schema's FileDescriptorSet defines the message exactly as foxglove-schemas-protobuf does."""
    check(schema.encoding == "protobuf", f"{schema.name} has schema encoding protobuf")
    files = {f.name: f for f in descriptor_pb2.FileDescriptorSet.FromString(schema.data).file}
    reference = descriptor_pb2.FileDescriptorProto()
    message_class.DESCRIPTOR.file.CopyToProto(reference)
    check(reference.name in files, f"{schema.name}'s descriptor set holds {reference.name}")
    check("google/protobuf/timestamp.proto" in files, f"{schema.name}'s descriptor set holds its import")
    ours = files[reference.name]
    for message in (*ours.message_type, *reference.message_type):
        for field in message.field:
            field.ClearField("json_name")  # protoc fills in the derived JSON names, CopyToProto leaves them out
    check(ours.package == reference.package and ours.syntax == reference.syntax and
          list(ours.dependency) == list(reference.dependency), f"{schema.name}: package, syntax and imports")
    check(list(ours.message_type) == list(reference.message_type),
          f"{schema.name}: the message's fields are Foxglove's\n{ours.message_type}\n{reference.message_type}")


def read(path, expected_frames):
    # 1. The stream reader with CRC validation: every chunk CRC and the data section CRC.
    with open(path, "rb") as f:
        records = sum(1 for _ in StreamReader(f, validate_crcs=True).records)
    # 2. The seeking reader through the summary and the indexes, decoding the protobuf
    #    messages from the schemas in the file.
    with open(path, "rb") as f:
        reader = make_reader(f)
        factory, ros2_factory, decoders = DecoderFactory(), Ros2DecoderFactory(), {}
        summary = reader.get_summary()
        check(summary is not None and summary.statistics is not None, "the file has a summary with statistics")
        counted = 0
        for cid, channel in summary.channels.items():
            schema = summary.schemas[channel.schema_id]
            if schema.name == "foxglove.RawImage":
                check_descriptor(schema, RawImage)
            elif schema.name == "foxglove.CompressedImage":
                check_descriptor(schema, CompressedImage)
            elif schema.name in ROS2_IMAGES:
                check(schema.encoding == "ros2msg" and channel.message_encoding == "cdr",
                      f"{schema.name} has schema encoding ros2msg and message encoding cdr")
            elif channel.message_encoding != FRAME_ENCODING:
                continue
            counted += summary.statistics.channel_message_counts[cid]
        check(counted == expected_frames, f"statistics count {counted} frames, expected {expected_frames}")

        frames, calibrations, json_messages = [], [], []
        for schema, channel, message in reader.iter_messages():
            frame = {"topic": channel.topic, "schema": schema.name, "log_time": message.log_time,
                     "publish_time": message.publish_time, "sequence": message.sequence}
            if channel.message_encoding == "json":
                check(schema.encoding == "jsonschema", "JSON channels carry a JSON Schema")
                document = json.loads(message.data)
                # The message follows its channel's schema (a valid schema of its draft).
                jsonschema.validators.validator_for(json.loads(schema.data)).check_schema(json.loads(schema.data))
                jsonschema.validate(document, json.loads(schema.data))
                json_messages.append({"topic": channel.topic, "schema": schema.name, "log_time": message.log_time,
                                      "message": document})
                continue
            if schema.name == "foxglove.CameraCalibration":
                check_descriptor(schema, CameraCalibration)
                check(channel.message_encoding == "protobuf", "the calibration has message encoding protobuf")
                decoded = factory.decoder_for(channel.message_encoding, schema)(message.data)
                official = CameraCalibration.FromString(message.data)
                check(decoded.SerializeToString(deterministic=True) == official.SerializeToString(deterministic=True),
                      "mcap-protobuf-support and foxglove-schemas-protobuf decode the calibration alike")
                calibrations.append({"topic": channel.topic, "log_time": message.log_time,
                                     "timestamp_ns": official.timestamp.seconds * 1_000_000_000 +
                                     official.timestamp.nanos, "frame_id": official.frame_id,
                                     "width": official.width, "height": official.height,
                                     "distortion_model": official.distortion_model, "D": list(official.D),
                                     "K": list(official.K), "R": list(official.R), "P": list(official.P)})
                continue
            if schema.name in ("foxglove.RawImage", "foxglove.CompressedImage"):
                check(channel.message_encoding == "protobuf", "Foxglove images have message encoding protobuf")
                if schema.id not in decoders:
                    decoders[schema.id] = factory.decoder_for(channel.message_encoding, schema)
                decoded = decoders[schema.id](message.data)
                # The generated class of foxglove-schemas-protobuf reads the same message.
                official = (RawImage if schema.name == "foxglove.RawImage" else CompressedImage).FromString(message.data)
                check(decoded.DESCRIPTOR.full_name == schema.name and
                      decoded.SerializeToString(deterministic=True) == official.SerializeToString(deterministic=True),
                      "mcap-protobuf-support (from the file's schema) and foxglove-schemas-protobuf decode alike")
                frame.update(timestamp_ns=official.timestamp.seconds * 1_000_000_000 + official.timestamp.nanos,
                             frame_id=official.frame_id, data=official.data.hex())
                if schema.name == "foxglove.RawImage":
                    frame.update(width=official.width, height=official.height, encoding=official.encoding,
                                 step=official.step)
                else:
                    frame.update(format=official.format)
            elif schema.name in ROS2_IMAGES:
                if schema.id not in decoders:
                    decoders[schema.id] = ros2_factory.decoder_for(channel.message_encoding, schema)
                check(message.data[:4] == b"\x00\x01\x00\x00", "CDR little-endian encapsulation 00 01 00 00")
                decoded = decoders[schema.id](message.data)
                frame.update(timestamp_ns=decoded.header.stamp.sec * 1_000_000_000 + decoded.header.stamp.nanosec,
                             frame_id=decoded.header.frame_id, data=bytes(decoded.data).hex())
                if schema.name == "sensor_msgs/msg/Image":
                    frame.update(width=decoded.width, height=decoded.height, encoding=decoded.encoding,
                                 step=decoded.step, is_bigendian=decoded.is_bigendian)
                else:
                    frame.update(format=decoded.format)
            else:
                check(channel.message_encoding == FRAME_ENCODING and schema.name == "divcam.RawFrame",
                      f"channel {channel.topic} is a known frame channel")
                fourcc, width, height, stride, timestamp, sequence = FRAME_HEADER.unpack_from(message.data)
                payload = message.data[FRAME_HEADER.size:]
                check(len(payload) == frame_bytes(fourcc, height, stride),
                      f"{fourcc} {width}x{height} stride {stride} carries {len(payload)} bytes")
                check(message.sequence == sequence & 0xFFFFFFFF, "the MCAP sequence is the frame's, mod 2^32")
                frame.update(fourcc=fourcc.decode(), width=width, height=height, step=stride, timestamp_ns=timestamp,
                             frame_sequence=sequence, data=payload.hex())
            frames.append(frame)
        check(len(frames) == expected_frames, f"iterated {len(frames)} frames, expected {expected_frames}")
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
    print(json.dumps({"records": records, "frames": frames, "calibrations": calibrations,
                      "json_messages": json_messages, "metadata": metadata}))


def write(path, compression):
    """Seven 16x8 GREY frames with pixel (x, y) of frame i = (7 i + x + 3 y) mod 256, a
    JSON channel and the calibration, as tests/record/python_interop_test.cpp expects."""
    with open(path, "wb") as f:
        writer = Writer(f, compression=compression, enable_data_crcs=True, chunk_size=300)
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


class Ros2ImageWriter:
    """mcap-ros2-support's writer behind the calls write_images makes of the protobuf one."""

    def __init__(self, f, compression):
        self.writer = Ros2Writer(f, compression=compression, chunk_size=4096)
        self.schemas = {"Image": self.writer.register_msgdef("sensor_msgs/msg/Image", ROS2_IMAGE),
                        "CompressedImage": self.writer.register_msgdef("sensor_msgs/msg/CompressedImage",
                                                                       ROS2_COMPRESSED_IMAGE)}

    def write_message(self, topic, image, log_time, publish_time):
        fields = {"header": {"stamp": {"sec": image.timestamp.seconds, "nanosec": image.timestamp.nanos},
                             "frame_id": image.frame_id},
                  "data": image.data}
        if isinstance(image, RawImage):
            fields.update(height=image.height, width=image.width, encoding=image.encoding, is_bigendian=0,
                          step=image.step)
            schema = self.schemas["Image"]
        else:
            fields.update(format=image.format)
            schema = self.schemas["CompressedImage"]
        self.writer.write_message(topic, schema, fields, log_time=log_time, publish_time=publish_time)

    def finish(self):
        self.writer.finish()


def write_images(path, schemas, jpeg_path, bgr_path, size, count, compression):
    """Images the way another tool writes them: Foxglove's (mcap-protobuf-support's writer,
    foxglove-schemas-protobuf's classes) or ROS 2's (mcap-ros2-support's writer, the same
    fields as sensor_msgs/msg/Image and CompressedImage), as
    tests/record/python_interop_test.cpp expects:

    - /camera/image, RawImage: `count` bgr8 frames of the raw BGR bytes of --bgr; without it,
      three mono8 16x8 frames with pixel (x, y) of frame i = (7 i + x + 3 y) mod 256, then one
      rgb8 2x2 frame with a step of 8 whose pixel (x, y) is R = 10 x, G = 20 y, B = 99;
    - /camera/image/compressed, CompressedImage: the JPEG of --jpeg, format "jpeg";
    - /camera/depth, RawImage "mono16", an encoding divcam does not read.
    Timestamps: frame k has log time 1.7e18 + 40 ms k and an image timestamp of 5 s + 40 ms k;
    the writer leaves every sequence 0.
    """
    jpeg = open(jpeg_path, "rb").read()
    with open(path, "wb") as f:
        if schemas == "ros2":
            writer = Ros2ImageWriter(f, compression)
        else:
            writer = ProtobufWriter(f, compression=compression, chunk_size=4096)
        k = 0

        def stamp(message):
            nonlocal k
            message.timestamp.seconds = 5 + (40 * k) // 1000
            message.timestamp.nanos = ((40 * k) % 1000) * 1_000_000
            log_time = 1_700_000_000_000_000_000 + 40_000_000 * k
            k += 1
            return log_time

        if bgr_path:
            width, height = (int(v) for v in size.split("x"))
            pixels = open(bgr_path, "rb").read()
            check(len(pixels) == width * height * 3, "the --bgr file holds WxH BGR pixels")
            images = [RawImage(frame_id="cam", width=width, height=height, encoding="bgr8", step=3 * width,
                               data=pixels) for _ in range(count)]
        else:
            images = [RawImage(frame_id="cam", width=16, height=8, encoding="mono8", step=16,
                               data=bytes((7 * i + x + 3 * y) % 256 for y in range(8) for x in range(16)))
                      for i in range(3)]
            rgb = bytearray(16)
            for y in range(2):
                for x in range(2):
                    rgb[8 * y + 3 * x:8 * y + 3 * x + 3] = bytes((10 * x, 20 * y, 99))
            images.append(RawImage(frame_id="cam", width=2, height=2, encoding="rgb8", step=8, data=bytes(rgb)))
        for image in images:
            log_time = stamp(image)
            writer.write_message("/camera/image", image, log_time=log_time, publish_time=log_time)
        compressed = CompressedImage(frame_id="cam", format="jpeg", data=jpeg)
        log_time = stamp(compressed)
        writer.write_message("/camera/image/compressed", compressed, log_time=log_time, publish_time=log_time)
        depth = RawImage(frame_id="cam", width=2, height=2, encoding="mono16", step=4, data=bytes(8))
        log_time = stamp(depth)
        writer.write_message("/camera/depth", depth, log_time=log_time, publish_time=log_time)
        writer.finish()


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    r = sub.add_parser("read")
    r.add_argument("file")
    r.add_argument("--frames", type=int, required=True)
    w = sub.add_parser("write")
    w.add_argument("file")
    w.add_argument("--compression", choices=("none", "zstd", "lz4"), default="none")
    fw = sub.add_parser("write-images")
    fw.add_argument("file")
    fw.add_argument("--schemas", choices=("foxglove", "ros2"), required=True)
    fw.add_argument("--jpeg", required=True)
    fw.add_argument("--bgr")
    fw.add_argument("--size")
    fw.add_argument("--count", type=int, default=1)
    fw.add_argument("--compression", choices=("none", "zstd", "lz4"), default="none")
    args = parser.parse_args()
    if args.command == "read":
        read(args.file, args.frames)
    elif args.command == "write":
        write(args.file, CompressionType[args.compression.upper()])
    else:
        write_images(args.file, args.schemas, args.jpeg, args.bgr, args.size, args.count,
                     CompressionType[args.compression.upper()])


if __name__ == "__main__":
    main()
