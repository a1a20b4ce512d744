#!/usr/bin/env python3
"""divcamd end to end on a replayed synthetic recording, with a consumer in another
process: the recording shows an AprilTag board and then two tracks (alpha and the track
distance known by construction); divcamd calibrates alpha from the board, publishes
undistorted frames and rail distances to shared memory; `divcam shm-dump` reads them.

Checks: the consumer sees every published frame, in order, none missed; every frame's
alpha is within 0.002 of the truth; every trusted distance is within 3 cm of the truth.

usage: daemon_e2e_test.py DIVCAM DIVCAMD WORKDIR
"""
import json
import os
import subprocess
import sys
import time

ALPHA = -0.25
DISTANCE = 4.5
BOARD = "kalibr:6x6:0.088:0.3"


def main():
    divcam, divcamd, workdir = sys.argv[1:4]
    os.makedirs(workdir, exist_ok=True)
    recording = os.path.join(workdir, "demo.mcap")
    scene = (f"synth:demo?alpha={ALPHA}&distance={DISTANCE}&board={BOARD}&size=1280x720"
             f"&board_frames=8&loop=8&noise=2")
    subprocess.run([divcam, "record", scene, "--frames", "24", "-o", recording], check=True,
                   stdout=subprocess.DEVNULL)

    shm_name = "divcam-e2e-%d" % os.getpid()
    config = os.path.join(workdir, "e2e.toml")
    with open(config, "w") as f:
        f.write(f"""
[source]
uri = "file:{recording}"
real_time = false
lossless = true
[calibration]
board = "{BOARD}"
frames = 4
[rails]
gauge_m = 1.5
[publish]
shm_name = "{shm_name}"
slots = 8
[http]
enabled = false
""")

    consumer = subprocess.Popen([divcam, "shm-dump", shm_name, "--json", "--timeout", "120"],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        daemon = subprocess.run([divcamd, "--config", config], capture_output=True, text=True,
                                timeout=600)
        assert daemon.returncode == 0, f"divcamd exited {daemon.returncode}:\n{daemon.stderr}"
        time.sleep(1.0)
    finally:
        consumer.terminate()
        out, err = consumer.communicate(timeout=10)
        try:
            os.unlink("/dev/shm/" + shm_name)
        except FileNotFoundError:
            pass

    summary = daemon.stdout
    print(summary)
    frames = [json.loads(line) for line in out.splitlines() if line.startswith("{")]
    published = int(summary.split(" captured, ")[1].split(" published")[0])
    assert published > 0, summary
    assert len(frames) == published, f"consumer saw {len(frames)} of {published} frames:\n{err}"
    sequences = [f["sequence"] for f in frames]
    assert sequences == list(range(sequences[0], sequences[0] + len(sequences))), sequences
    assert all(f["missed"] == 0 for f in frames), [f["missed"] for f in frames]

    alphas = {f["alpha"] for f in frames}
    for a in alphas:
        assert abs(a - ALPHA) <= 0.002, f"alpha {a} vs truth {ALPHA}"

    distances = [f["distance_m"] for f in frames if f["distance_m"] is not None]
    assert len(distances) >= len(frames) // 2, f"only {len(distances)} of {len(frames)} frames measured"
    worst = max(abs(d - DISTANCE) for d in distances)
    assert worst <= 0.03, f"worst track distance error {worst:.4f} m: {distances}"
    print(f"ok: {len(frames)} frames in order, alpha {sorted(alphas)}, "
          f"{len(distances)} distances, worst error {worst * 100:.2f} cm")


if __name__ == "__main__":
    main()
