#!/usr/bin/env python3
"""`divcam record shm:NAME` on a running divcamd: the recording holds what divcamd
published, and its failures are clear.

divcamd runs the synthetic rails camera standing still (motion=0, so every frame is the
same picture) at 320x240 GREY with alpha -0.2 and the output policy scale:0.8. Truth:

- the pixels: `divcam undistort` of the synthetic camera's frame with the same lens, and
  the frames read at the same time through the pure-Python shared-memory reader
  (python/divcam_shm, another implementation of the protocol), by sequence;
- the recording is read back with PyPI's mcap (python/tests/mcap_interop.py): size,
  encoding, sequences increasing, capture timestamps increasing, the metadata saying the
  frames are undistorted, with the lens's alpha and geometry.

Failures: a segment that does not exist; divcamd stopping mid-recording (exit 1 naming
the cause, the recording complete and readable, ending with divcamd's last frame, every
frame it lacks reported as a gap).

usage: shm_record_test.py DIVCAM DIVCAMD WORKDIR SOURCE_DIR
"""
import json
import os
import subprocess
import sys
import threading
import time

import synth_daemon

WIDTH, HEIGHT = 320, 240
ALPHA = -0.2
SCALE = 0.8
SCENE = f"synth:rails?size={WIDTH}x{HEIGHT}&fps=30&motion=0&format=GREY"
FRAMES = 15


def start_daemon(divcamd, workdir, shm_name, max_frames):
    """divcamd running, once its segment exists."""
    config = os.path.join(workdir, shm_name + ".toml")
    with open(config, "w") as f:
        f.write(synth_daemon.config(shm_name, SCENE, max_frames, ALPHA, SCALE))
    daemon = subprocess.Popen([divcamd, "--config", config], stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while not os.path.exists("/dev/shm/" + shm_name):
        assert daemon.poll() is None, f"divcamd exited {daemon.returncode}:\n{daemon.communicate()[1]}"
        assert time.monotonic() < deadline, "divcamd made no segment within 60 s"
        time.sleep(0.05)
    return daemon


def stop_daemon(daemon, shm_name):
    if daemon.poll() is None:
        daemon.terminate()
    out, err = daemon.communicate(timeout=60)
    synth_daemon.remove_segment(shm_name)
    return out, err


def read_recording(python, interop, path, frames):
    done = subprocess.run([python, interop, "read", path, "--frames", str(frames)],
                          capture_output=True, text=True)
    assert done.returncode == 0, f"mcap_interop read {path}: {done.stdout}\n{done.stderr}"
    return json.loads(done.stdout)


def read_pgm(path):
    data = open(path, "rb").read()
    magic, width, height, maximum, pixels = data.split(maxsplit=4)
    assert (magic, int(width), int(height), int(maximum)) == (b"P5", WIDTH, HEIGHT, 255), data[:20]
    return pixels


def undistorted_truth(divcam, workdir):
    """The synthetic camera's frame undistorted by `divcam undistort` with divcamd's lens."""
    raw = os.path.join(workdir, "raw.mcap")
    truth = os.path.join(workdir, "truth.pgm")
    subprocess.run([divcam, "record", SCENE, "--frames", "1", "-o", raw], check=True, capture_output=True)
    subprocess.run([divcam, "undistort", raw, "--alpha", str(ALPHA), "--policy", f"scale:{SCALE}",
                    "-o", truth], check=True, capture_output=True)
    return read_pgm(truth)


def check_frames(recording, seen):
    frames = recording["frames"]
    for f in frames:
        assert (f["schema"], f["width"], f["height"], f["encoding"], f["step"]) == \
            ("foxglove.RawImage", WIDTH, HEIGHT, "mono8", WIDTH), {k: v for k, v in f.items() if k != "data"}
    sequences = [f["sequence"] for f in frames]
    assert all(b > a for a, b in zip(sequences, sequences[1:])), f"sequences not increasing: {sequences}"
    stamps = [f["timestamp_ns"] for f in frames]
    assert all(b > a for a, b in zip(stamps, stamps[1:])), f"capture times not increasing: {stamps}"
    # The same frames through another reader of the segment, sequence by sequence.
    common = [f for f in frames if f["sequence"] in seen]
    assert common, f"the SDK reader saw none of the recorded sequences {sequences} (it saw {sorted(seen)})"
    for f in common:
        assert seen[f["sequence"]]["capture_ns"] == f["timestamp_ns"], f"frame {f['sequence']}: capture time"
        assert seen[f["sequence"]]["pixels"] == bytes.fromhex(f["data"]), f"frame {f['sequence']}: pixels differ"
    return frames, len(common)


def check_metadata(recording, shm_name):
    source = recording["metadata"]["divcam.source"]
    expected = {"source.backend": "shm", "source.uri": f"shm:{shm_name}", "shm.name": "/" + shm_name,
                "frames.undistorted": "true"}
    for key, value in expected.items():
        assert source.get(key) == value, f"divcam.source {key} = {source.get(key)}, wanted {value}"
    numbers = {"frames.alpha": ALPHA, **{"frames.geometry." + key: value
                                         for key, value in synth_daemon.expected_geometry(WIDTH, HEIGHT, SCALE).items()}}
    for key, value in numbers.items():
        assert abs(float(source[key]) - value) <= 1e-9 * max(1.0, abs(value)), f"{key} = {source[key]}, truth {value}"


def sdk_reader(shm_name, seen, stop):
    """Every frame the pure-Python reader gets, by sequence, until `stop`."""
    import divcam_shm
    with divcam_shm.Reader(shm_name, timeout=10) as reader:
        while not stop.is_set():
            frame = reader.next(timeout=0.2)
            if frame is not None:
                seen[frame.sequence] = {"capture_ns": frame.capture_ns, "pixels": bytes(frame.pixels)}


def test_records_what_divcamd_publishes(divcam, divcamd, workdir, python, interop):
    shm_name = "divcam-shmrec-%d" % os.getpid()
    truth = undistorted_truth(divcam, workdir)
    output = os.path.join(workdir, "live.mcap")
    daemon = start_daemon(divcamd, workdir, shm_name, 100000)
    seen, stop = {}, threading.Event()
    reader = threading.Thread(target=sdk_reader, args=(shm_name, seen, stop))
    reader.start()
    try:
        done = subprocess.run([divcam, "record", f"shm:{shm_name}", "--frames", str(FRAMES), "-o", output,
                               "--json"], capture_output=True, text=True, timeout=120)
        # A calibration describes the distorted camera: refused for divcamd's undistorted frames.
        with open(os.path.join(workdir, "lens.toml"), "w") as f:
            f.write(f'format = "divcam-calibration"\nversion = 1\n[image]\nwidth = {WIDTH}\nheight = {HEIGHT}\n'
                    f'[lens]\nmodel = "division"\nalpha = {ALPHA}\nalpha_sigma = 0.001\nc = 1.1\nalpha_hat = 0.0\n'
                    'center_px = [0.0, 0.0]\n[fit]\nlines = 10\npoints = 1000\nframes = 1\nrms_px = 0.1\n'
                    'p95_px = 0.2\ncoverage = 0.5\n')
        lens = subprocess.run([divcam, "record", f"shm:{shm_name}", "--frames", "1", "--calibration",
                               os.path.join(workdir, "lens.toml"), "-o", os.path.join(workdir, "lens.mcap")],
                              capture_output=True, text=True, timeout=60)
    finally:
        stop.set()
        reader.join()
        stop_daemon(daemon, shm_name)
    assert lens.returncode == 1 and "--calibration describes a distorted camera" in lens.stderr, \
        f"record --calibration of undistorted frames exited {lens.returncode}:\n{lens.stderr}"
    assert done.returncode == 0, f"divcam record exited {done.returncode}:\n{done.stderr}"
    summary = json.loads(done.stdout)
    recording = read_recording(python, interop, output, FRAMES)
    frames, compared = check_frames(recording, seen)
    gaps = sum(b["sequence"] - a["sequence"] - 1 for a, b in zip(frames, frames[1:]))
    assert summary["sequence_gaps"] == gaps, f"record reports {summary['sequence_gaps']} gaps, the file shows {gaps}"
    check_metadata(recording, shm_name)
    for f in frames:
        assert bytes.fromhex(f["data"]) == truth, f"frame {f['sequence']} is not the undistorted synthetic frame"
    print(f"ok: {FRAMES} frames, sequences {frames[0]['sequence']} to {frames[-1]['sequence']}, {gaps} gaps; "
          f"{compared} compared with the SDK reader's, all equal to divcam undistort's frame")


def test_missing_segment(divcam, workdir):
    output = os.path.join(workdir, "missing.mcap")
    started = time.monotonic()
    done = subprocess.run([divcam, "record", "shm:divcam-no-such-segment", "--frames", "3", "-o", output],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 1, f"exit {done.returncode}:\n{done.stderr}"
    assert "shm:divcam-no-such-segment: shared memory /divcam-no-such-segment does not exist" in done.stderr, \
        done.stderr
    assert not os.path.exists(output), "a recording was made of nothing"
    print(f"ok: missing segment after {time.monotonic() - started:.1f} s: {done.stderr.strip()}")


def test_producer_stops(divcam, divcamd, workdir, python, interop):
    """divcamd stops by itself after 90 frames while the recording wants more."""
    shm_name = "divcam-shmstop-%d" % os.getpid()
    output = os.path.join(workdir, "stopped.mcap")
    daemon = start_daemon(divcamd, workdir, shm_name, 90)
    try:
        done = subprocess.run([divcam, "record", f"shm:{shm_name}?wait_s=2", "--frames", "100000", "-o", output],
                              capture_output=True, text=True, timeout=120)
    finally:
        summary, err = stop_daemon(daemon, shm_name)
    assert daemon.returncode == 0, f"divcamd exited {daemon.returncode}:\n{err}"
    assert done.returncode == 1, f"divcam record exited {done.returncode}:\n{done.stderr}"
    assert f"shm:{shm_name}?wait_s=2: no frame for 2 s; is divcamd running? (its producer, pid {daemon.pid}, has exited)" \
        in done.stderr, done.stderr
    published = int(summary.split(" captured, ")[1].split(" published")[0])
    recorded = int(done.stderr.split("record: ")[1].split(" frames")[0])
    recording = read_recording(python, interop, output, recorded)
    sequences = [f["sequence"] for f in recording["frames"]]
    # Nothing lost before the failure: the ring drained to divcamd's last frame, and any frame
    # a loaded machine made the recorder miss is a gap the file reports.
    assert sequences[-1] == published, f"recorded {sequences}, published 1 to {published}"
    gaps = sum(b - a - 1 for a, b in zip(sequences, sequences[1:]))
    assert recording["metadata"]["divcam.frames"]["sequence_gaps"] == str(gaps), \
        f"{recording['metadata']['divcam.frames']}, the sequences {sequences} show {gaps} gaps"
    print(f"ok: divcamd stopped after {published} frames; the recording holds {sequences[0]} to {sequences[-1]}, "
          f"{gaps} gaps")


def main():
    divcam, divcamd, workdir, source = sys.argv[1:5]
    os.makedirs(workdir, exist_ok=True)
    python = os.path.join(source, ".venv-test", "bin", "python")
    assert os.path.exists(python), f"{python} is missing: run scripts/install-deps, which creates .venv-test " \
                                   "with the PyPI mcap packages"
    interop = os.path.join(source, "python", "tests", "mcap_interop.py")
    os.environ["DIVCAM_SHM_BACKEND"] = "python"  # the reader of its own, not libdivcam-shm
    sys.path.insert(0, os.path.join(source, "python"))
    test_missing_segment(divcam, workdir)
    test_records_what_divcamd_publishes(divcam, divcamd, workdir, python, interop)
    test_producer_stops(divcam, divcamd, workdir, python, interop)


if __name__ == "__main__":
    main()
