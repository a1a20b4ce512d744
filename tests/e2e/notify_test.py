#!/usr/bin/env python3
"""divcamd under a stand-in for systemd: the test binds $NOTIFY_SOCKET itself and checks
READY=1 (only once the first frame is in shared memory), STATUS=, WATCHDOG=1 while frames
flow, RELOADING=1/READY=1 around SIGHUP, STOPPING=1 on SIGTERM and a clean exit within 1 s.

usage: notify_test.py DIVCAMD WORKDIR
"""
import os
import signal
import socket
import subprocess
import sys
import time


def write_pgm(path, width, height):
    # A gradient with a grid, so the undistorted frame is not uniform.
    rows = []
    for v in range(height):
        rows.append(bytes(((u * 255) // width) ^ (255 if (u // 16 + v // 16) % 2 else 0)
                          for u in range(width)))
    with open(path, "wb") as f:
        f.write(b"P5\n%d %d\n255\n" % (width, height) + b"".join(rows))


def main():
    divcamd, workdir = sys.argv[1], sys.argv[2]
    os.makedirs(workdir, exist_ok=True)
    image = os.path.join(workdir, "frame.pgm")
    write_pgm(image, 320, 240)
    shm_name = "divcam-notify-test-%d" % os.getpid()
    config = os.path.join(workdir, "notify.toml")

    def write_config(alpha):
        with open(config, "w") as f:
            f.write(f"""
[source]
uri = "{image}"
loop = true
real_time = true
[calibration]
alpha = {alpha}
[rails]
enabled = false
[publish]
shm_name = "{shm_name}"
[http]
enabled = false
""")

    write_config(-0.2)
    sock_path = os.path.join(workdir, "notify.sock")
    if os.path.exists(sock_path):
        os.unlink(sock_path)
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    sock.bind(sock_path)
    sock.settimeout(10)

    env = dict(os.environ, NOTIFY_SOCKET=sock_path, WATCHDOG_USEC="400000")
    env.pop("WATCHDOG_PID", None)
    daemon = subprocess.Popen([divcamd, "--config", config], env=env,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    received = []

    def expect(prefix, timeout=10.0):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            try:
                message = sock.recv(4096).decode()
            except socket.timeout:
                break
            received.append(message)
            if message.startswith(prefix):
                return message
        raise AssertionError(f"no {prefix} within {timeout} s; received {received}")

    try:
        expect("READY=1")
        # READY only after the first publication: the segment exists and holds a frame.
        segment = "/dev/shm/" + shm_name
        assert os.path.exists(segment), "READY=1 before the shared-memory segment exists"
        assert os.path.getsize(segment) > 0
        status = expect("STATUS=")
        assert "fps" in status and "alpha -0.2000" in status, status
        expect("WATCHDOG=1")
        expect("WATCHDOG=1")  # keeps coming while frames flow

        write_config(-0.1)
        daemon.send_signal(signal.SIGHUP)
        expect("RELOADING=1")
        expect("READY=1")
        deadline = time.monotonic() + 5
        while "alpha -0.1000" not in expect("STATUS="):
            assert time.monotonic() < deadline, "the reloaded alpha never showed in STATUS"

        stop_sent = time.monotonic()
        daemon.send_signal(signal.SIGTERM)
        expect("STOPPING=1")
        code = daemon.wait(timeout=5)
        elapsed = time.monotonic() - stop_sent
        assert code == 0, f"divcamd exited {code}: {daemon.stderr.read()}"
        assert elapsed < 1.0, f"divcamd took {elapsed:.2f} s to stop"
        summary = daemon.stdout.read()
        assert "stopped: SIGTERM" in summary, summary
    finally:
        if daemon.poll() is None:
            daemon.kill()
            daemon.wait()
        sock.close()
        os.unlink(sock_path)
        try:
            os.unlink("/dev/shm/" + shm_name)
        except FileNotFoundError:
            pass
    print("ok: notify protocol", " | ".join(received[:6]), "...")


if __name__ == "__main__":
    main()
