#!/usr/bin/env python3
"""divcamd's live page (`/`) in a real browser engine: Debian's chromium, headless, takes
a screenshot of the page while divcamd streams the synthetic rails camera, and the
screenshot must show the undistorted stream.

Truth: the synthetic camera standing still (motion=0) shows one picture in every frame;
`divcam undistort` of that frame with divcamd's lens, halved to the stream's width
(`[http] stream_width` = 320) by 2x2 means, is what the page's stream image shows. The
screenshot must hold it somewhere: the best normalised cross-correlation of the picture
over all its placements in the screenshot is at least 0.95 (a broken image, a blank or
black box, or the page without its stream correlates far less: the stream's JPEG costs a
little). Skipped (exit 77) when chromium is not installed.

usage: browser_view_test.py DIVCAM DIVCAMD WORKDIR
"""
import os
import shutil
import socket
import struct
import subprocess
import sys
import time
import urllib.request
import zlib

import numpy as np

import synth_daemon

WIDTH, HEIGHT = 640, 360
ALPHA = -0.2
# loop=1: the one picture is rendered once, so frames flow at once also in a slow build.
SCENE = f"synth:rails?size={WIDTH}x{HEIGHT}&fps=15&motion=0&loop=1&format=GREY"
MIN_CORRELATION = 0.95


def read_png(path):
    """An 8-bit RGB or RGBA PNG (what chromium writes) as an (H, W) array of grey levels."""
    data = open(path, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    at, idat = 8, b""
    while at < len(data):
        length, kind = struct.unpack(">I4s", data[at:at + 8])
        chunk = data[at + 8:at + 8 + length]
        if kind == b"IHDR":
            width, height, depth, colour, _, _, interlace = struct.unpack(">IIBBBBB", chunk)
            assert depth == 8 and colour in (2, 6) and interlace == 0, f"PNG of depth {depth}, colour {colour}"
        elif kind == b"IDAT":
            idat += chunk
        at += 12 + length
    bpp = 3 if colour == 2 else 4
    raw = zlib.decompress(idat)
    stride = width * bpp
    rows, prior = [], bytearray(stride)
    for y in range(height):  # the five filters of the PNG specification, section 9
        kind = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        if kind == 1:
            for i in range(bpp, stride):
                line[i] = (line[i] + line[i - bpp]) & 255
        elif kind == 2:
            line = bytearray((np.frombuffer(line, np.uint8) + np.frombuffer(prior, np.uint8)).tobytes())
        elif kind == 3:
            for i in range(stride):
                left = line[i - bpp] if i >= bpp else 0
                line[i] = (line[i] + ((left + prior[i]) >> 1)) & 255
        elif kind == 4:
            for i in range(stride):
                a = line[i - bpp] if i >= bpp else 0
                b = prior[i]
                c = prior[i - bpp] if i >= bpp else 0
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(line)
        prior = line
    pixels = np.frombuffer(b"".join(rows), np.uint8).reshape(height, width, bpp)[:, :, :3]
    return pixels.astype(np.float64).mean(axis=2)


def read_pgm(path):
    magic, width, height, maximum, pixels = open(path, "rb").read().split(maxsplit=4)
    assert magic == b"P5" and int(maximum) == 255, f"{path}: {magic} max {maximum}"
    return np.frombuffer(pixels, np.uint8).reshape(int(height), int(width)).astype(np.float64)


def best_correlation(image, template):
    """The largest normalised cross-correlation of `template` over every placement inside
    `image`, and where: sums over windows by FFT, window means and energies by integral
    images."""
    h, w = template.shape
    t = template - template.mean()
    t_norm = np.sqrt((t * t).sum())
    shape = (image.shape[0] + h, image.shape[1] + w)
    products = np.fft.irfft2(np.fft.rfft2(image, shape) * np.conj(np.fft.rfft2(t, shape)), shape)
    products = products[:image.shape[0] - h + 1, :image.shape[1] - w + 1]

    def window_sums(values):
        s = np.pad(values.cumsum(0).cumsum(1), ((1, 0), (1, 0)))
        return s[h:, w:] - s[:-h, w:] - s[h:, :-w] + s[:-h, :-w]

    n = h * w
    sums, squares = window_sums(image), window_sums(image * image)
    energy = np.maximum(squares - sums * sums / n, 1e-9)
    correlation = products / (np.sqrt(energy) * t_norm)
    correlation[energy < 1e-3 * n] = 0.0  # flat windows (a blank box) match nothing
    y, x = np.unravel_index(np.argmax(correlation), correlation.shape)
    return correlation[y, x], (int(x), int(y))


def undistorted_stream_frame(divcam, workdir):
    raw, truth = os.path.join(workdir, "raw.mcap"), os.path.join(workdir, "truth.pgm")
    subprocess.run([divcam, "record", SCENE, "--frames", "1", "-o", raw], check=True, capture_output=True)
    subprocess.run([divcam, "undistort", raw, "--alpha", str(ALPHA), "--policy", "scale:1", "-o", truth], check=True,
                   capture_output=True)
    full = read_pgm(truth)
    return full.reshape(HEIGHT // 2, 2, WIDTH // 2, 2).mean(axis=(1, 3))  # the 320-wide stream


def main():
    divcam, divcamd, workdir = sys.argv[1:4]
    chromium = shutil.which("chromium")
    if chromium is None:
        print("skipped: chromium is not installed (apt-get install chromium): the page is checked by its HTML "
              "and the stream's bytes in cli.live_view_over_http only")
        sys.exit(77)
    os.makedirs(workdir, exist_ok=True)
    template = undistorted_stream_frame(divcam, workdir)

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    shm_name = "divcam-browser-%d" % os.getpid()
    config = os.path.join(workdir, "browser.toml")
    with open(config, "w") as f:
        f.write(synth_daemon.config(shm_name, SCENE, 100000, ALPHA, 1).replace(
            "[http]\nenabled = false\n", f"[http]\nport = {port}\nstream_fps = 10\nstream_width = {WIDTH // 2}\n"))
    daemon = subprocess.Popen([divcamd, "--config", config], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                              text=True)
    screenshot = os.path.join(workdir, "page.png")
    try:
        deadline = time.monotonic() + 60
        while True:
            assert daemon.poll() is None, f"divcamd exited {daemon.returncode}:\n{daemon.stderr.read()}"
            try:  # frames published and one encoded as the stream's would be
                if urllib.request.urlopen(f"http://127.0.0.1:{port}/healthz", timeout=1).read().strip() == b"ok" and \
                        urllib.request.urlopen(f"http://127.0.0.1:{port}/snapshot.jpg", timeout=10).status == 200:
                    break
            except OSError:
                pass
            assert time.monotonic() < deadline, "divcamd served no /healthz ok and /snapshot.jpg within 60 s"
            time.sleep(0.2)
        started = time.monotonic()
        # The stream never ends, so the page never finishes loading: --timeout takes the
        # screenshot after 5 s. --no-sandbox: the container gives chromium no user namespaces.
        shot = subprocess.run([chromium, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                               f"--user-data-dir={os.path.join(workdir, 'profile')}", "--window-size=1024,768",
                               "--timeout=5000", f"--screenshot={screenshot}", f"http://127.0.0.1:{port}/"],
                              capture_output=True, text=True, timeout=120)
        took = time.monotonic() - started
    finally:
        daemon.terminate()
        daemon.wait(timeout=60)
        synth_daemon.remove_segment(shm_name)
    assert shot.returncode == 0 and os.path.exists(screenshot), f"chromium exited {shot.returncode}:\n{shot.stderr}"
    page = read_png(screenshot)
    correlation, (x, y) = best_correlation(page, template)
    assert correlation >= MIN_CORRELATION, \
        f"the screenshot {screenshot} does not show the stream: best correlation {correlation:.3f} at ({x}, {y})"
    region = page[y:y + template.shape[0], x:x + template.shape[1]]
    print(f"ok: chromium took {took:.1f} s; the stream shows at ({x}, {y}) with correlation {correlation:.4f}, "
          f"mean grey difference {np.abs(region - template).mean():.2f}")


if __name__ == "__main__":
    main()
