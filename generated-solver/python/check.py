"""`cargo xtask capi`'s Python side: check.c's solves and lines again, from
Python through the generated modules (ctypes over libsocp_capi.so). xtask
compares every line with the Rust API's, bit for bit; the misuse checks
(a stage out of range, a NULL pointer, NaN and out-of-range parameters, an
iteration limit set from Python) end the script with status 1 when one
fails.

    SOCP_CAPI_LIB=target/capi/release/libsocp_capi.so python3 generated-solver/python/check.py
"""

import ctypes
import math
import struct
import sys

import landing_f32_n150
import landing_n150
import socp
import tiny_n3

failures = 0


def expect(ok, what):
    global failures
    if not ok:
        print(f"FAIL {what}")
        failures += 1


def b64(v):
    return struct.unpack("<Q", struct.pack("<d", v))[0]


def b32(v):
    return struct.unpack("<I", struct.pack("<f", v))[0]


def fnv(data):
    """FNV-1a over the bytes, as check.c and xtask hash them."""
    h = 0xCBF29CE484222325
    for byte in data:
        h ^= byte
        h = (h * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return h


def vec64(values):
    return struct.pack(f"<{len(values)}d", *values)


def line_info(spec, what, info):
    print(f"{spec} {what} status={info.status} it={info.iterations} cost={b64(info.cost_primal):016x} res={b64(info.res_primal):016x}")


def tiny():
    p = tiny_n3.default_params()
    s = tiny_n3.default_settings()
    info = tiny_n3.solve(p, s)
    expect(info.status_name == "Solved", "tiny_n3 solves its defaults")
    line_info("tiny_n3", "defaults", info)
    x, sl, z = tiny_n3.primal(), tiny_n3.slacks(), tiny_n3.duals()
    print(f"tiny_n3 vectors x={fnv(vec64(x)):016x} s={fnv(vec64(sl)):016x} z={fnv(vec64(z)):016x}")
    u = tiny_n3.var_u(tiny_n3.STAGES["u"][1])
    print(
        f"tiny_n3 accessors u={b64(u[0]):016x},{b64(u[1]):016x} speed3={b64(tiny_n3.out_speed(3)):016x} "
        f"effort={b64(tiny_n3.out_effort()):016x}"
    )

    seen = []
    socp.set_progress(lambda info: seen.append(info.iterations))
    info = tiny_n3.solve(p, s)
    socp.set_progress(None)
    print(f"tiny_n3 progress calls={len(seen)} last={seen[-1] if seen else 0} it={info.iterations}")

    try:
        tiny_n3.var_u(tiny_n3.STAGES["u"][1] + 1)
        expect(False, "a stage past the last raises IndexError")
    except IndexError:
        pass
    expect(tiny_n3._lib.tiny_n3_var_u(0, None) == socp.NULL_ARGUMENT, "a NULL out pointer is refused")
    expect(tiny_n3._lib.tiny_n3_solve(None, None, None) == socp.NULL_ARGUMENT, "a NULL params pointer is refused")
    bad = tiny_n3.default_params()
    bad.dt = math.nan
    expect(tiny_n3.solve(bad).status_name == "InvalidParameters", "a NaN parameter is InvalidParameters")
    bad.dt = 0.0
    expect(tiny_n3.solve(bad).status_name == "InvalidParameters", "an out-of-range parameter")

    s.max_iter = 3
    info = tiny_n3.solve(p, s)
    expect(info.status_name == "MaxIterations", "max_iter = 3 stops at the iteration limit")
    line_info("tiny_n3", "max_iter3", info)


def landing():
    p = landing_n150.default_params()
    p.r0[0] += 250.0
    info = landing_n150.solve(p)
    expect(info.status_name == "Solved", "landing_n150 solves a divert")
    line_info("landing_n150", "divert", info)
    print(f"landing_n150 vectors x={fnv(vec64(landing_n150.primal())):016x}")
    u = landing_n150.var_u(landing_n150.STAGES["u"][0])
    rf = landing_n150.out_final_position()
    print(
        f"landing_n150 accessors u0={b64(u[0]):016x},{b64(u[1]):016x} "
        f"propellant={b64(landing_n150.out_propellant()):016x} thrust0={b64(landing_n150.out_thrust(0)):016x} "
        f"rf={b64(rf[0]):016x},{b64(rf[1]):016x}"
    )


def landing_f32():
    s = landing_f32_n150.default_settings()
    expect(s.tol_feas == struct.unpack("<f", struct.pack("<f", 1e-6))[0], "an f32 spec's default settings are f32's")
    info = landing_f32_n150.solve(None, s)
    expect(info.status_name in ("Solved", "AlmostSolved"), "landing_f32_n150 solves its defaults")
    line_info("landing_f32_n150", "defaults", info)
    x = landing_f32_n150.primal()
    data = struct.pack(f"<{len(x)}f", *x)
    print(f"landing_f32_n150 vectors x={fnv(data):016x} propellant={b32(landing_f32_n150.out_propellant()):08x}")


def main():
    sizes = [
        ctypes.sizeof(socp.Settings),
        ctypes.sizeof(socp.Info),
        ctypes.sizeof(tiny_n3.Params),
        ctypes.sizeof(landing_n150.Params),
        ctypes.sizeof(landing_f32_n150.Params),
    ]
    print(
        f"sizes settings={sizes[0]} info={sizes[1]} tiny_n3_params={sizes[2]} "
        f"landing_n150_params={sizes[3]} landing_f32_n150_params={sizes[4]}"
    )
    tiny()
    landing()
    landing_f32()
    if failures:
        print(f"{failures} check(s) failed")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
