#!/usr/bin/env python3
"""The consumer SDK as a user gets it: the build installed into a temporary prefix
(`cmake --install`), the example consumers (examples/shm-consumer) compiled against that
tree through pkg-config and through CMake's find_package(divcam-shm), the Python package
(python/) pip-installed into a fresh venv, and all of them reading a running divcamd at
once: the C consumer (pkg-config and CMake builds), the C++ consumer, and the Python
reader through libdivcam-shm (ctypes) and through its pure-Python path.

divcamd runs the synthetic rails camera at 320x240 with a fixed alpha and the output
policy scale:0.8, so the truth of every published field is known: frame size and format,
alpha, and the geometry (pixels per unit = half the diagonal / 0.8 = 250, principal
point at the image center (159.5, 119.5) for a centered lens). Each consumer must see
increasing sequences whose gaps its `missed` counts explain.

usage: consumer_sdk_test.py SOURCE_DIR BUILD_DIR DIVCAMD WORKDIR CC SANITIZE(0|1)
"""
import glob
import json
import os
import shutil
import subprocess
import sys

import synth_daemon

WIDTH, HEIGHT = 320, 240
ALPHA = -0.2
SCALE = 0.8
FRAMES = 12          # read by each consumer
DAEMON_FRAMES = 90   # 3 s at 30 fps: ample for the consumers to attach and read


def run(args, **kwargs):
    done = subprocess.run(args, capture_output=True, text=True, **kwargs)
    assert done.returncode == 0, f"{' '.join(args)} exited {done.returncode}:\n{done.stdout}\n{done.stderr}"
    return done.stdout


def parse_line(line):
    """The example consumers' "key=value ..." line as a dict."""
    return dict(field.split("=", 1) for field in line.split())


def check_sequences(who, records):
    assert len(records) == FRAMES, f"{who}: {len(records)} frames, wanted {FRAMES}"
    for before, after in zip(records, records[1:]):
        assert after["sequence"] == before["sequence"] + 1 + after["missed"], \
            f"{who}: sequence {before['sequence']} then {after['sequence']} with missed {after['missed']}"


def check_geometry(who, g):
    for key, value in synth_daemon.expected_geometry(WIDTH, HEIGHT, SCALE).items():
        assert abs(float(g[key]) - value) <= 1e-9 * max(1.0, abs(value)), \
            f"{who}: geometry {key} = {g[key]}, truth {value}"


def main():
    source, build, divcamd, workdir, cc, sanitize = sys.argv[1:7]
    sanitize = sanitize == "1"
    shutil.rmtree(workdir, ignore_errors=True)
    os.makedirs(workdir)
    prefix = os.path.join(workdir, "prefix")
    run(["cmake", "--install", build, "--prefix", prefix])
    libraries = glob.glob(os.path.join(prefix, "lib*", "**", "libdivcam-shm.so.2"), recursive=True)
    assert len(libraries) == 1, f"libdivcam-shm.so.2 not installed once under {prefix}: {libraries}"
    libdir = os.path.dirname(libraries[0])
    # A program built with the sanitizers' flags when the library has them (the ASan build).
    flags = ["-fsanitize=address,undefined"] if sanitize else []

    # The C example through pkg-config, as C99 with every warning an error.
    env = dict(os.environ, PKG_CONFIG_PATH=os.path.join(libdir, "pkgconfig"))
    pc = run(["pkg-config", "--cflags", "--libs", "divcam-shm"], env=env).split()
    c_pkgconfig = os.path.join(workdir, "shm_consumer_pkgconfig")
    run([cc, "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", *flags,
         os.path.join(source, "examples/shm-consumer/shm_consumer.c"), *pc, "-o", c_pkgconfig])
    # The C and C++ examples through find_package(divcam-shm).
    example = os.path.join(workdir, "example")
    run(["cmake", "-S", os.path.join(source, "examples/shm-consumer"), "-B", example, "-G", "Ninja",
         f"-DCMAKE_PREFIX_PATH={prefix}", f"-DCMAKE_C_FLAGS={' '.join(flags)}",
         f"-DCMAKE_CXX_FLAGS={' '.join(flags)}"])
    run(["cmake", "--build", example])

    # The Python package into a venv that sees Debian's setuptools, wheel and numpy.
    venv = os.path.join(workdir, "venv")
    run(["/usr/bin/python3", "-m", "venv", "--system-site-packages", venv])
    python = os.path.join(venv, "bin", "python")
    # From a copy: setuptools builds in the source folder.
    package = os.path.join(workdir, "python")
    shutil.copytree(os.path.join(source, "python"), package,
                    ignore=shutil.ignore_patterns("tests", "__pycache__", "build", "*.egg-info"))
    run([python, "-m", "pip", "install", "--no-build-isolation", "--no-index", "--quiet", package],
        cwd=workdir)
    native_env = dict(os.environ, LD_LIBRARY_PATH=libdir)
    if sanitize:
        # python is not instrumented: the ASan runtime must come first, and libstdc++
        # before the library is loaded, for ASan to intercept its exceptions.
        asan = run([cc, "-print-file-name=libasan.so"]).strip()
        native_env.update(LD_PRELOAD=f"{asan} libstdc++.so.6", ASAN_OPTIONS="detect_leaks=0")
    pure_env = dict(os.environ, DIVCAM_SHM_BACKEND="python")
    for env, backend in ((native_env, "native"), (pure_env, "python")):
        where = run([python, "-c", "import divcam_shm; print(divcam_shm.BACKEND, divcam_shm.__file__)"],
                    cwd=workdir, env=env).split()
        assert where[0] == backend, f"divcam_shm chose the {where[0]} reader, wanted {backend}"
        assert where[1].startswith(venv), f"divcam_shm imported from {where[1]}, not the venv"

    shm_name = "divcam-sdk-%d" % os.getpid()
    config = os.path.join(workdir, "sdk.toml")
    with open(config, "w") as f:
        f.write(synth_daemon.config(shm_name, f"synth:rails?size={WIDTH}x{HEIGHT}&fps=30", DAEMON_FRAMES, ALPHA,
                                    SCALE))
    lib_env = dict(os.environ, LD_LIBRARY_PATH=libdir)
    if sanitize:
        lib_env["ASAN_OPTIONS"] = "detect_leaks=1"
    consumers = {
        "C via pkg-config": ([c_pkgconfig, shm_name, str(FRAMES), "20"], lib_env),
        "C via CMake": ([os.path.join(example, "shm_consumer"), shm_name, str(FRAMES), "20"], lib_env),
        "C++ via CMake": ([os.path.join(example, "shm_consumer_cpp"), shm_name, str(FRAMES)], lib_env),
        "Python, native": ([python, "-m", "divcam_shm", shm_name, "--frames", str(FRAMES), "--json",
                            "--timeout", "20"], native_env),
        "Python, pure": ([python, "-m", "divcam_shm", shm_name, "--frames", str(FRAMES), "--json",
                          "--timeout", "20"], pure_env),
    }
    # The consumers wait for the segment to appear; divcamd stops after DAEMON_FRAMES.
    running = {who: subprocess.Popen(args, env=env, cwd=workdir, stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, text=True)
               for who, (args, env) in consumers.items()}
    try:
        daemon = subprocess.run([divcamd, "--config", config], capture_output=True, text=True,
                                timeout=120)
        assert daemon.returncode == 0, f"divcamd exited {daemon.returncode}:\n{daemon.stderr}"
        outputs = {}
        for who, process in running.items():
            out, err = process.communicate(timeout=30)
            assert process.returncode == 0, f"{who} exited {process.returncode}:\n{err}"
            outputs[who] = out
    finally:
        for process in running.values():
            if process.poll() is None:
                process.kill()
                process.wait()
        synth_daemon.remove_segment(shm_name)

    for who, out in outputs.items():
        lines = [line for line in out.splitlines() if line.strip()]
        if who.startswith("Python"):
            records = [json.loads(line) for line in lines]
            for r in records:
                assert (r["width"], r["height"], r["format"]) == (WIDTH, HEIGHT, "GREY"), f"{who}: {r}"
                assert r["alpha"] == ALPHA, f"{who}: alpha {r['alpha']}"
                check_geometry(who, r["geometry"])
        else:
            records = [parse_line(line) for line in lines]
            for r in records:
                assert (r["size"], r["format"], int(r["pixel_bytes"])) == \
                    (f"{WIDTH}x{HEIGHT}", "GREY", WIDTH * HEIGHT), f"{who}: {r}"
                assert float(r["alpha"]) == ALPHA, f"{who}: alpha {r['alpha']}"
                principal_x, principal_y = r["principal"].split(",")
                source_width, source_height = r["source"].split("x")
                check_geometry(who, dict(r, principal_x=principal_x, principal_y=principal_y,
                                         source_width=source_width, source_height=source_height))
                r["sequence"], r["missed"] = int(r["sequence"]), int(r["missed"])
        check_sequences(who, records)
        print(f"ok: {who}: frames {records[0]['sequence']} to {records[-1]['sequence']}, "
              f"missed {sum(r['missed'] for r in records)}")


if __name__ == "__main__":
    main()
