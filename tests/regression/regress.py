#!/usr/bin/python3
"""Regression checks of the shipped scenes against analytic values (run by ctest).

Usage: regress.py CHECK --build BUILD --inputs INPUTS --tools TOOLS --work WORKDIR [--mpiexec mpirun]

Each check runs bplbm-mpi on a shipped input and asserts numbers against a reference with a stated
tolerance; it prints what it measured and ends with a line 'N passed, M failed'.
"""
import argparse
import csv
import json
import math
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import time
import tomllib

import h5py
import numpy as np

ARGS = None
RESULTS = []
# wellbore-small.cfg with water breaks 162 bonds in its first stage on this repository's machine (seed 1;
# with the 1000 x more viscous fluid it broke 3): docs/wellbore.md, "Water". The bound leaves room for
# another CPU's round-off.
WATER_STAGE1_MIN_BREAKS = 20
# In a sanitized build (tools/test --sanitize) wall-time bounds are not asserted: the sanitizers slow every run.
SANITIZED = os.environ.get("BPLBM_SANITIZED") == "1"


def within(wall, limit):
    """A wall-time bound: wall < limit, or anything in a sanitized build."""
    return SANITIZED or wall < limit


def expect(ok, what):
    RESULTS.append(bool(ok))
    print(("PASS " if ok else "FAIL ") + what, flush=True)


def solver_command(inputfile, out, ranks, sets, extra):
    cmd = [ARGS.mpiexec, "--oversubscribe", "-np", str(ranks), os.path.join(ARGS.build, "bplbm-mpi"),
           inputfile, "--set", "output.dir=" + out, "--set", "run.progress_interval=1e9"]
    for s in sets:
        cmd += ["--set", s]
    return cmd + list(extra)


def run(inputfile, name, ranks=2, sets=(), extra=(), expect_code=0, fresh=True):
    """Runs the solver (in a new output directory unless fresh=False); returns (exit code, summary dict or
    None, output text, wall seconds)."""
    out = os.path.join(ARGS.work, name)
    if fresh:
        shutil.rmtree(out, ignore_errors=True)
    cmd = solver_command(inputfile, out, ranks, sets, extra)
    t0 = time.time()
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    wall = time.time() - t0
    text = p.stdout + p.stderr
    if expect_code is not None and p.returncode != expect_code:
        print(text[-4000:])
        print("command:", " ".join(cmd))
    summary = None
    path = os.path.join(out, "summary.json")
    if os.path.exists(path):
        with open(path) as f:
            summary = json.load(f)
    return p.returncode, summary, text, wall


def inp(name):
    return os.path.join(ARGS.inputs, name)


def final_fields(name):
    out = os.path.join(ARGS.work, name)
    files = sorted(f for f in os.listdir(out) if f.startswith("fields-") and f.endswith(".h5"))
    return os.path.join(out, files[-1])


def datasets(path):
    with h5py.File(path, "r") as f:
        return {k: np.array(f[k]) for k in f.keys()}


def bitwise_equal(a, b):
    da, db = datasets(a), datasets(b)
    if da.keys() != db.keys():
        return False
    return all(da[k].dtype == db[k].dtype and da[k].shape == db[k].shape and da[k].tobytes() == db[k].tobytes()
               for k in da)


# --- checks ---------------------------------------------------------------------------------------------

def check_poiseuille_trt():
    """TRT with magic 3/16 and half-way bounce-back reproduces Poiseuille flow exactly (tolerance 1e-8)."""
    code, s, _, _ = run(inp("poiseuille.cfg"), "poiseuille-trt", sets=["fluid.collision=trt"])
    expect(code == 0, "poiseuille.cfg trt exits 0")
    err = s["error_linf_rel"]
    expect(err <= 1e-8, f"poiseuille trt error_linf_rel = {err:.3e} <= 1e-8")


def observed_orders(errors):
    return [math.log(errors[i] / errors[i + 1]) / math.log(2.0) for i in range(len(errors) - 1)]


def expect_second_order(label, cfg, runs, key):
    """Runs each (name, sets) of a refinement on 2 ranks; observed orders of `key` must lie in [1.8, 2.2]."""
    errors = []
    for name, sets in runs:
        code, s, _, _ = run(inp(cfg), name, sets=sets)
        expect(code == 0, f"{label} {name} exits 0")
        errors.append(s[key])
    orders = observed_orders(errors)
    print("errors", errors, "orders", orders)
    for o in orders:
        expect(1.8 <= o <= 2.2, f"{label} order {o:.3f} in [1.8, 2.2]")


def check_poiseuille_bgk_order():
    """BGK's wall slip error falls as h^2 (ny = 8, 16, 32 at fixed tau): observed order within [1.8, 2.2]."""
    expect_second_order("poiseuille bgk", "poiseuille.cfg",
                        [(f"poiseuille-bgk-{ny}", ["fluid.collision=bgk", f"domain.ny={ny}",
                                                   f"domain.length_x={4e-3 / ny!r}", "run.end_time=2.9296875"])
                         for ny in (8, 16, 32)], "error_linf_rel")


def check_poiseuille_rr_order():
    """The recursive-regularized operator, Poiseuille as for BGK (ny = 8, 16, 32 at fixed tau): second order."""
    expect_second_order("poiseuille rr", "poiseuille.cfg",
                        [(f"poiseuille-rr-{ny}", ["fluid.collision=rr", f"domain.ny={ny}",
                                                  f"domain.length_x={4e-3 / ny!r}", "run.end_time=2.9296875"])
                         for ny in (8, 16, 32)], "error_linf_rel")


def check_taylor_green_rr_order():
    """Taylor-Green with the recursive-regularized operator, 32/64/128 cells on 2 ranks: order in [1.8, 2.2]."""
    expect_second_order("taylor-green rr", "taylor-green.cfg",
                        [(f"tg-rr-{n}", [f"domain.nx={n}", f"domain.ny={n}", "fluid.collision=rr"])
                         for n in (32, 64, 128)], "error_l2_rel")


def check_taylor_green_low_viscosity():
    """Taylor-Green at lattice viscosity 4e-6 (tau - 1/2 = 1.2e-5, u0 = 0.01 lattice, 64^2, rr, 2e5 steps
    on 2 ranks), in double and in single precision: nu_eff / nu within 1 % of 1 (docs/model.md §2.2;
    measured 1.00006 and 1.00099; single lost 14 % of the viscosity when its collision made the momentum as
    rho (j / rho) in float)."""
    for precision in ("double", "single"):
        code, s, _, _ = run(inp("taylor-green.cfg"), f"tg-low-viscosity-{precision}",
                            sets=["domain.nx=64", "domain.ny=64", "fluid.collision=rr", "fluid.viscosity=6.25e-8",
                                  "fluid.tau=0.500012", "run.end_time=3125", "output.interval=0",
                                  f"fluid.precision={precision}"])
        expect(code == 0, f"taylor-green at tau - 1/2 = 1.2e-5 in {precision} exits 0 (exit {code})")
        ratio = s["viscosity_ratio"]
        expect(abs(ratio - 1.0) <= 0.01, f"{precision}: nu_eff / nu = {ratio:.6f} within 1 % of 1")


def check_double_shear_layer():
    """double-shear-layer.cfg (128^2, rr) at Re = 1e4, and at Re = 1e6 with the bulk rate 1 and with the
    Smagorinsky model, to t = 2 L / u0 on 2 ranks: each finishes and its kinetic energy never exceeds the
    initial one (docs/double-shear-layer.md; BGK and TRT blow up at Re = 1e6)."""
    for name, sets in (("dsl-rr-re1e4", []),
                       ("dsl-rr-bulk-re1e6", ["fluid.viscosity=1e-6", "fluid.bulk_rate=1.0"]),
                       ("dsl-rr-les-re1e6", ["fluid.viscosity=1e-6", "fluid.les=smagorinsky"])):
        code, s, _, _ = run(inp("double-shear-layer.cfg"), name, sets=sets + ["output.interval=0"])
        expect(code == 0 and s["status"] == "ok", f"{name} finishes (exit {code})")
        ratio = s["kinetic_energy_max_ratio"]
        expect(ratio <= 1.0, f"{name}: largest E / E(0) = {ratio:.9f} <= 1")


def check_taylor_green_order():
    """Taylor-Green vortex, diffusive scaling, 32/64/128 cells on 2 ranks: observed order in [1.8, 2.2]."""
    expect_second_order("taylor-green", "taylor-green.cfg",
                        [(f"tg-{n}", [f"domain.nx={n}", f"domain.ny={n}"]) for n in (32, 64, 128)], "error_l2_rel")


def check_decomposition_bitwise():
    """taylor-green.cfg, poiseuille.cfg and dfg-2d1.cfg (a fixed immersed cylinder, coarser and shorter) on
    1, 2, 3, 4 ranks (and a 1 x 4 grid): identical HDF5 datasets; cd equal to 1e-12 relative."""
    dfg = ["domain.nx=440", "domain.ny=82", "run.steps=400"]
    for cfg, sets in (("taylor-green.cfg", []), ("poiseuille.cfg", ["run.steps=5000"]), ("dfg-2d1.cfg", dfg)):
        ref = None
        ref_cd = None
        for ranks, extra in ((1, []), (2, []), (3, []), (4, []), (4, ["-da_processors_x", "1", "-da_processors_y", "4"])):
            name = f"decomp-{cfg}-{ranks}-{len(extra)}"
            code, s, _, _ = run(inp(cfg), name, ranks=ranks, sets=sets, extra=extra)
            expect(code == 0, f"{cfg} on {ranks} ranks {' '.join(extra)} exits 0")
            path = final_fields(name)
            if "cd" in s:
                if ref_cd is None:
                    ref_cd = s["cd"]
                else:
                    expect(abs(s["cd"] - ref_cd) <= 1e-12 * abs(ref_cd),
                           f"{cfg}: cd on {ranks} ranks {s['cd']!r} equals {ref_cd!r} to 1e-12")
            if ref is None:
                ref = path
            else:
                expect(bitwise_equal(ref, path), f"{cfg}: {ranks} ranks {' '.join(extra)} bitwise equal to 1 rank")


def check_restart_bitwise():
    """400 steps straight on 2 ranks == 200 steps + checkpoint on 2 ranks, restarted on 3 ranks to 400;
    a restart with other physics is refused."""
    cfg = inp("taylor-green.cfg")
    code, _, _, _ = run(cfg, "restart-straight", ranks=2, sets=["run.steps=400"])
    expect(code == 0, "straight run exits 0")
    code, _, _, _ = run(cfg, "restart-first", ranks=2, sets=["run.steps=200", "output.checkpoint_interval=200"])
    expect(code == 0, "first half exits 0")
    checkpoint = os.path.join(ARGS.work, "restart-first", "checkpoint-200.h5")
    expect(os.path.exists(checkpoint), "checkpoint-200.h5 written")
    code, s, _, _ = run(cfg, "restart-second", ranks=3, sets=["run.steps=400"], extra=["--restart", checkpoint])
    expect(code == 0 and s["final_step"] == 400, "restarted run on 3 ranks reaches step 400")
    expect(bitwise_equal(final_fields("restart-straight"), final_fields("restart-second")),
           "restarted fields bitwise equal to the straight run")
    code, _, text, _ = run(cfg, "restart-other-physics", ranks=2, sets=["run.steps=400", "fluid.tau=0.7"],
                           extra=["--restart", checkpoint], expect_code=2)
    expect(code == 2 and "fluid.tau" in text, "a restart with other physics (fluid.tau) is refused with exit 2")
    # Single precision: checkpoints hold its values exactly, so a restart is bitwise too; a restart in the
    # other precision is refused naming the key.
    single = ["fluid.precision=single"]
    code, _, _, _ = run(cfg, "restart-single-straight", ranks=2, sets=["run.steps=400"] + single)
    expect(code == 0, "single-precision straight run exits 0")
    code, _, _, _ = run(cfg, "restart-single-first", ranks=2,
                        sets=["run.steps=200", "output.checkpoint_interval=200"] + single)
    checkpoint = os.path.join(ARGS.work, "restart-single-first", "checkpoint-200.h5")
    code, s, _, _ = run(cfg, "restart-single-second", ranks=3, sets=["run.steps=400"] + single,
                        extra=["--restart", checkpoint])
    expect(code == 0 and s["final_step"] == 400, "single-precision restart on 3 ranks reaches step 400")
    expect(bitwise_equal(final_fields("restart-single-straight"), final_fields("restart-single-second")),
           "single-precision restarted fields bitwise equal to the straight run")
    expect(not bitwise_equal(final_fields("restart-straight"), final_fields("restart-single-straight")),
           "single- and double-precision fields differ (the key took effect)")
    code, _, text, _ = run(cfg, "restart-single-in-double", ranks=2, sets=["run.steps=400"],
                           extra=["--restart", checkpoint], expect_code=2)
    expect(code == 2 and "fluid.precision" in text, "a restart in the other precision is refused with exit 2")


def damaged_copy(source, target, how):
    """Copies a checkpoint (unless target is source), then truncates the copy to half or flips one bit inside
    dataset f3's data."""
    if target != source:
        shutil.copy(source, target)
    if how == "truncated":
        os.truncate(target, os.path.getsize(target) // 2)
        return
    with h5py.File(target, "r") as f:
        offset = f["f3"].id.get_offset() + 8 * 37 + 3
    with open(target, "r+b") as f:
        f.seek(offset)
        byte = f.read(1)[0]
        f.seek(offset)
        f.write(bytes([byte ^ 0x10]))


def check_damaged_checkpoint():
    """A checkpoint truncated to half and one with a bit flipped in a population dataset: --restart refuses
    each with exit 4 naming the file (and the dataset) in under 5 s, before the scene is built (no start-up
    print-out); --restart latest skips a damaged newest checkpoint for the older whole one and reaches the
    straight run's fields bitwise; a leftover temporary is removed at start."""
    cfg = inp("taylor-green.cfg")
    code, _, _, _ = run(cfg, "damaged-straight", sets=["run.steps=400"])
    expect(code == 0, "straight run exits 0")
    code, _, _, _ = run(cfg, "damaged-first", sets=["run.steps=300", "output.checkpoint_interval=100"])
    expect(code == 0, "run with checkpoints at 100, 200, 300 exits 0")
    first = os.path.join(ARGS.work, "damaged-first")
    for how, needle in (("truncated", "truncated"), ("flipped", "dataset 'f3' does not match its digest")):
        bad = os.path.join(ARGS.work, f"damaged-{how}.h5")
        damaged_copy(os.path.join(first, "checkpoint-300.h5"), bad, how)
        code, _, text, wall = run(cfg, f"damaged-{how}", sets=["run.steps=400"], extra=["--restart", bad],
                                  expect_code=4)
        expect(code == 4 and bad in text and needle in text and within(wall, 5) and "# resolved configuration" not in text,
               f"{how} checkpoint: exit {code} (want 4), names the file and '{needle}': {needle in text}, "
               f"{wall:.1f} s (< 5), refused before the scene is built")
    newest = os.path.join(first, "checkpoint-300.h5")
    damaged_copy(newest, newest, "flipped")
    leftover = os.path.join(first, "checkpoint-400.h5.tmp")
    with open(leftover, "wb") as f:
        f.write(b"left by a killed run")
    code, s, text, _ = run(cfg, "damaged-first", sets=["run.steps=400"], extra=["--restart", "latest"], fresh=False)
    expect(code == 0 and "skipping" in text and "checkpoint-200.h5" in text and s["steps"] == 200,
           "--restart latest skips the damaged checkpoint-300.h5 and continues from checkpoint-200.h5")
    expect(bitwise_equal(final_fields("damaged-straight"), final_fields("damaged-first")),
           "fields bitwise equal to the straight run's")
    expect(not os.path.exists(leftover), "the leftover checkpoint-400.h5.tmp is removed at start")


def series_text(name):
    with open(os.path.join(ARGS.work, name, "series.csv")) as f:
        return f.read()


def check_interrupt_resume():
    """taylor-green.cfg, 10000 steps on 2 ranks: run.wall_limit (reached at the first poll) and SIGUSR1 to
    mpirun each stop the run with exit 5, a checkpoint at the stop and summary.json status 'interrupted';
    --restart latest (on 3 and 2 ranks) continues each to the end with fields bitwise equal and series.csv identical
    to the straight run's; in a directory without checkpoints --restart latest starts afresh."""
    cfg = inp("taylor-green.cfg")
    steps = ["run.steps=10000"]
    code, _, _, _ = run(cfg, "interrupt-straight", sets=steps)
    expect(code == 0, "straight run exits 0")

    def stopped(name, code, s, how):
        expect(code == 5, f"{how}: exit 5 (got {code})")
        ok = s is not None and s.get("status") == "interrupted" and s.get("exit_code") == 5
        expect(ok, f"{how}: summary.json status 'interrupted', exit_code 5")
        if s is None:
            return
        step = s["final_step"]
        expect(0 < step < 10000, f"{how}: stopped before the end (step {step})")
        expect(os.path.exists(os.path.join(ARGS.work, name, f"checkpoint-{step}.h5")),
               f"{how}: checkpoint-{step}.h5 written")

    def resumed(name, how, ranks):
        code, s, text, _ = run(cfg, name, ranks=ranks, sets=steps, extra=["--restart", "latest"], fresh=False)
        expect(code == 0 and s is not None and s["final_step"] == 10000 and "continuing from" in text,
               f"{how}: --restart latest on {ranks} ranks continues to step 10000")
        expect(bitwise_equal(final_fields("interrupt-straight"), final_fields(name)),
               f"{how}: fields bitwise equal to the straight run")
        expect(series_text(name) == series_text("interrupt-straight"),
               f"{how}: series.csv identical to the straight run's")

    code, s, _, _ = run(cfg, "interrupt-wall", sets=steps + ["run.wall_limit=1e-9"], expect_code=5)
    stopped("interrupt-wall", code, s, "run.wall_limit")
    resumed("interrupt-wall", "run.wall_limit", 3)

    out = os.path.join(ARGS.work, "interrupt-signal")
    shutil.rmtree(out, ignore_errors=True)
    p = subprocess.Popen(solver_command(cfg, out, 2, steps, []), stdout=subprocess.DEVNULL,
                         stderr=subprocess.DEVNULL)
    series_path = os.path.join(out, "series.csv")
    deadline = time.time() + 60
    while time.time() < deadline and p.poll() is None:  # signal once the loop has written a few rows
        if os.path.exists(series_path) and series_text("interrupt-signal").count("\n") >= 4:
            break
        time.sleep(0.01)
    p.send_signal(signal.SIGUSR1)
    code = p.wait(timeout=120)
    s = json.load(open(os.path.join(out, "summary.json"))) if os.path.exists(os.path.join(out, "summary.json")) else None
    stopped("interrupt-signal", code, s, "SIGUSR1 to mpirun")
    resumed("interrupt-signal", "SIGUSR1 to mpirun", 2)

    code, s, text, _ = run(cfg, "interrupt-fresh", sets=["run.steps=200"], extra=["--restart", "latest"])
    expect(code == 0 and s["final_step"] == 200 and "no checkpoint" in text,
           "--restart latest without a checkpoint starts afresh")


def check_interrupt_preparation():
    """A signal during the sample preparation (wellbore-small.cfg with a 10 s consolidation, minutes long):
    SIGUSR1 to mpirun 4 s after the start (Open MPI passes it straight on): every rank stops within 20 s with
    exit 5, summary.json says "interrupted" and why, and no checkpoint is written."""
    out = os.path.join(ARGS.work, "interrupt-preparation")
    shutil.rmtree(out, ignore_errors=True)
    p = subprocess.Popen(solver_command(inp("wellbore-small.cfg"), out, 2, ["preparation.consolidation_time=10"], []),
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    time.sleep(4.0)
    p.send_signal(signal.SIGUSR1)
    t0 = time.time()
    try:
        code = p.wait(timeout=60)
    except subprocess.TimeoutExpired:
        p.kill()
        code = None
    took = time.time() - t0
    expect(code == 5 and took < 20.0, f"exit 5 {took:.1f} s after the signal (got {code})")
    path = os.path.join(out, "summary.json")
    s = json.load(open(path)) if os.path.exists(path) else {}
    expect(s.get("status") == "interrupted" and s.get("exit_code") == 5 and
           "sample preparation" in s.get("message", ""),
           f"summary.json: interrupted during the sample preparation ({s.get('message')})")
    left = [f for f in os.listdir(out) if f.startswith("checkpoint-")] if os.path.isdir(out) else []
    expect(not left, f"no checkpoint written ({left})")


def relative_difference(a, b):
    """Largest |a - b| over the largest |a|, dataset by dataset, for two HDF5 files of the same datasets."""
    da, db = datasets(a), datasets(b)
    if da.keys() != db.keys():
        return math.inf
    worst = 0.0
    for k in da:
        x, y = da[k].astype(float), db[k].astype(float)
        if x.shape != y.shape:
            return math.inf
        worst = max(worst, float(np.max(np.abs(x - y))) / max(float(np.max(np.abs(x))), 1e-300))
    return worst


def check_coupled_restart():
    """Two discs settling in settling-disc.cfg's channel (coupled, moving particles), 2000 steps straight on
    2 ranks == 1000 steps + checkpoint (populations and DEM state) on 2 ranks, restarted on 3 ranks and on 2
    ranks to 2000: fields and particle state bitwise (each cell's momentum is rounded before it is summed, so
    the fluid force on a disc does not depend on the order of the sum: docs/model.md §9). Particle outputs
    (particles-STEP.h5 with every field output, particles.xmf) resolve and agree the same way."""
    cfg = inp("settling-disc.cfg")
    sets = ["particles.x=[0.008,0.0115]", "particles.y=[0.0016,0.0045]", "particles.radius=[0.00125,0.001]",
            "output.final=true", "output.interval=1000"]
    code, s0, _, _ = run(cfg, "coupled-straight", ranks=2, sets=sets + ["run.steps=2000"])
    expect(code == 0, "straight coupled run exits 0")
    files = sorted(f for f in os.listdir(os.path.join(ARGS.work, "coupled-straight")) if f.startswith("particles-"))
    expect(files == ["particles-00000000.h5", "particles-00001000.h5", "particles-00002000.h5"],
           f"particle files with the field outputs: {files}")
    p = subprocess.run([os.path.join(ARGS.tools, "check-xdmf"), os.path.join(ARGS.work, "coupled-straight")],
                       capture_output=True, text=True)
    expect(p.returncode == 0, "tools/check-xdmf passes on fields.xmf and particles.xmf")
    code, _, _, _ = run(cfg, "coupled-first", ranks=2,
                        sets=sets + ["run.steps=1000", "output.checkpoint_interval=1000"])
    checkpoint = os.path.join(ARGS.work, "coupled-first", "checkpoint-1000.h5")
    expect(code == 0 and os.path.exists(checkpoint), "first half exits 0 and writes checkpoint-1000.h5")
    with h5py.File(checkpoint) as f:
        expect("dem" in f and f["dem/particle_id"].shape == (2,), "the checkpoint holds the DEM state of 2 discs")
    for ranks in (3, 2):
        name = f"coupled-second-{ranks}"
        code, s, _, _ = run(cfg, name, ranks=ranks, sets=sets + ["run.steps=2000"], extra=["--restart", checkpoint])
        expect(code == 0 and s["final_step"] == 2000, f"restart on {ranks} ranks reaches step 2000")
        diff = relative_difference(final_fields("coupled-straight"), final_fields(name))
        keys = ["final_x_m", "final_y_m", "re_final", "re_max", "terminal_velocity_m_s"]
        worst = max(abs(s[k] - s0[k]) / abs(s0[k]) for k in keys)
        pdiff = relative_difference(os.path.join(ARGS.work, "coupled-straight", "particles-00002000.h5"),
                                    os.path.join(ARGS.work, name, "particles-00002000.h5"))
        worst = max(worst, pdiff)
        expect(diff == 0.0 and worst == 0.0,
               f"{ranks} ranks: fields and particles bitwise equal to the straight run ({diff:.2g}, {worst:.2g})")
    code, _, text, _ = run(cfg, "coupled-other-physics", ranks=2, sets=sets + ["run.steps=2000", "contact.k_n=2e5"],
                           extra=["--restart", checkpoint], expect_code=2)
    expect(code == 2 and "contact.k_n" in text, "a restart with another contact law (contact.k_n) is refused, exit 2")
    code, _, text, _ = run(inp("taylor-green.cfg"), "coupled-into-fluid", ranks=2, sets=["run.steps=2000"],
                           extra=["--restart", checkpoint], expect_code=None)
    expect(code == 2 and "scene.type" in text, f"a fluid scene refuses a coupled checkpoint naming scene.type "
                                               f"(exit {code})")


def check_dem_restart():
    """bench-dem.cfg (3591 bonded discs): 500 steps straight on 1 rank == 250 steps + checkpoint on 2 ranks,
    restarted on 4 ranks to 500: the final particle file bitwise equal, the same bond_breaks.csv, series.csv
    continued from step 250, particles.xmf listing both outputs."""
    cfg = inp("bench-dem.cfg")
    code, s0, _, _ = run(cfg, "dem-restart-straight", ranks=1, sets=["run.steps=500"])
    expect(code == 0, "straight DEM run exits 0")
    code, _, _, _ = run(cfg, "dem-restart", ranks=2, sets=["run.steps=250", "output.checkpoint_interval=250"])
    checkpoint = os.path.join(ARGS.work, "dem-restart", "checkpoint-250.h5")
    expect(code == 0 and os.path.exists(checkpoint), "first half exits 0 and writes checkpoint-250.h5")
    # Continue in the same directory, as a user would.
    cmd = [ARGS.mpiexec, "--oversubscribe", "-np", "4", os.path.join(ARGS.build, "bplbm-mpi"), cfg,
           "--set", "output.dir=" + os.path.join(ARGS.work, "dem-restart"), "--set", "run.progress_interval=1e9",
           "--set", "run.steps=500", "--restart", checkpoint]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    if p.returncode != 0:
        print((p.stdout + p.stderr)[-3000:])
    with open(os.path.join(ARGS.work, "dem-restart", "summary.json")) as f:
        s = json.load(f)
    expect(p.returncode == 0 and s["final_step"] == 500 and s["steps"] == 250,
           "restart on 4 ranks runs steps 251-500")
    a = os.path.join(ARGS.work, "dem-restart-straight", "particles-00000500.h5")
    b = os.path.join(ARGS.work, "dem-restart", "particles-00000500.h5")
    expect(bitwise_equal(a, b), "final particle file bitwise equal to the straight run")
    with open(os.path.join(ARGS.work, "dem-restart-straight", "bond_breaks.csv")) as f1, \
            open(os.path.join(ARGS.work, "dem-restart", "bond_breaks.csv")) as f2:
        same = f1.read() == f2.read()
    expect(same and s["broken_bonds"] == s0["broken_bonds"] > 0,
           f"the same {s['broken_bonds']} broken bonds (bond_breaks.csv identical)")
    steps = series("dem-restart")["step"]
    expect(list(steps) == sorted(set(steps)) and steps[-1] == 500, "series.csv continues without repeated steps")
    p = subprocess.run([os.path.join(ARGS.tools, "check-xdmf"), os.path.join(ARGS.work, "dem-restart")],
                       capture_output=True, text=True)
    with open(os.path.join(ARGS.work, "dem-restart", "particles.xmf")) as f:
        outputs = f.read().count('<Grid Name="particles_')
    expect(p.returncode == 0 and outputs == 2, f"particles.xmf resolves and lists {outputs} outputs (2)")

    # The checkpoint as a prepared sample: particles.generator = "checkpoint" takes its discs and intact bonds.
    lines = []
    for line in open(cfg).read().splitlines():
        key = line.split("=")[0].strip()
        if key in ("count", "radius_min", "radius_max", "region", "hole", "seed", "relax_steps", "tolerance",
                   "rest_state"):
            continue
        lines.append('generator = "checkpoint"\nfile = "%s"' % checkpoint if key == "generator" else line)
    sample_cfg = os.path.join(ARGS.work, "from-sample.cfg")
    with open(sample_cfg, "w") as f:
        f.write("\n".join(lines) + "\n")
    code, s, _, _ = run(sample_cfg, "dem-from-sample", ranks=2, sets=["run.steps=10", "output.interval=10"])
    with h5py.File(checkpoint) as c, h5py.File(os.path.join(ARGS.work, "dem-from-sample",
                                                            "particles-00000000.h5")) as q:
        order = np.argsort(c["dem/particle_id"][...])
        same = np.array_equal(q["position"][:, 0], c["dem/particle_x"][...][order]) and \
            np.array_equal(q["radius"][...], c["dem/particle_radius"][...][order])
        intact = int(np.sum(q["bond_state"][...] == 0))
        expected = c["dem/bond_id_a"].shape[0]
    expect(code == 0 and same and s["bonds_initial"] == expected == intact,
           f"a run from the checkpoint as sample starts with its discs and its {expected} intact bonds ({intact})")


def check_pressure_schedule():
    """channel.cfg with boundary.left.pressure_schedule = [0.025, 0.05] Pa, 0.1 s (1024 steps) per stage, 2
    ranks: series.csv's pressure_left_pa follows the schedule; after 30000 steps the mid-channel profile
    matches plane Poiseuille flow for the last stage within 1 %; a restart mid-stage (step 1500, 2 -> 3 ranks)
    continues bit for bit across the next stage change."""
    text = open(inp("channel.cfg")).read()
    text = text.replace("pressure = 0.05", "pressure_schedule = [0.025, 0.05]", 1)
    cfg = os.path.join(ARGS.work, "channel-schedule.cfg")
    with open(cfg, "w") as f:
        f.write(text)
    sets = ["boundary.schedule_interval=0.1", "output.interval=0"]
    code, s, _, _ = run(cfg, "schedule", sets=sets + ["run.steps=30000"])
    expect(code == 0, "channel with a pressure schedule exits 0")
    ser = series("schedule")
    first = ser["pressure_left_pa"][ser["step"] <= 1024]
    second = ser["pressure_left_pa"][ser["step"] > 1024]
    expect(np.all(first == 0.025) and np.all(second == 0.05) and len(first) > 0 and len(second) > 0,
           "pressure_left_pa is 0.025 Pa up to step 1024 and 0.05 Pa after")
    expect(s["error_linf_rel"] <= 0.01, f"final profile vs Poiseuille of the last stage: {s['error_linf_rel']:.3g} "
                                        "<= 0.01")
    code, _, _, _ = run(cfg, "schedule-straight", sets=sets + ["run.steps=2500", "output.final=true"])
    code1, _, _, _ = run(cfg, "schedule-first", sets=sets + ["run.steps=1500", "output.checkpoint_interval=1500"])
    checkpoint = os.path.join(ARGS.work, "schedule-first", "checkpoint-1500.h5")
    code2, _, _, _ = run(cfg, "schedule-second", ranks=3, sets=sets + ["run.steps=2500", "output.final=true"],
                         extra=["--restart", checkpoint])
    expect(code == code1 == code2 == 0 and bitwise_equal(final_fields("schedule-straight"),
                                                          final_fields("schedule-second")),
           "restart at step 1500 on 3 ranks: fields at step 2500 bitwise equal to the straight run")


def check_disc_in_channel():
    """disc-in-channel.cfg (coupled scene with Zou-He pressure sides), 2 ranks: the neutrally buoyant disc on
    the axis moves on average at 0.97-1.0 of the undisturbed centreline speed 0.02 m/s (it lags by
    O((D/H)^2) ~ 1.6 %), within 1 % at every check, and stays on the axis (|y - 0.01| < 1e-9 m); started near the outlet it reaches the
    pressure nodes and the run stops on every rank with exit 1 naming the step."""
    code, s, _, wall = run(inp("disc-in-channel.cfg"), "disc-in-channel")
    expect(code == 0, f"disc-in-channel.cfg exits 0 ({wall:.1f} s)")
    ser = series("disc-in-channel")
    ratio = ser["vx_m_s"] / 0.02
    expect(0.97 <= ratio.mean() <= 1.0 and np.all((ratio >= 0.97) & (ratio <= 1.0)),
           f"disc speed / u_max: mean {ratio.mean():.4f} within [0.97, 1.0], range [{ratio.min():.4f}, "
           f"{ratio.max():.4f}] within [0.97, 1.0]")
    expect(np.max(np.abs(ser["y_m"] - 0.01)) < 1e-9, "the disc stays on the axis")
    code, s, text, wall = run(inp("disc-in-channel.cfg"), "disc-at-outlet", sets=["particles.x=[0.0565]"],
                              expect_code=1)
    expect(code == 1 and "step" in text and "pressure or velocity boundary" in text and s["status"] == "error"
           and within(wall, 60), f"a disc reaching the outlet stops the run: exit {code}, summary {s['status']}, "
                          f"{wall:.1f} s")


def check_closed_box_mass():
    """Closed box, 10^4 steps: |mass drift| <= 1e-12 relative."""
    code, s, _, _ = run(inp("closed-box.cfg"), "closed-box")
    expect(code == 0, "closed-box exits 0")
    expect(s["steps"] == 10000, "closed box ran 10^4 steps")
    expect(abs(s["mass_drift"]) <= 1e-12, f"closed box mass drift {s['mass_drift']:.3e} <= 1e-12")


def check_channel_pressure():
    """Zou-He pressure-driven channel: mid-channel profile within 1 % of plane Poiseuille flow."""
    code, s, _, _ = run(inp("channel.cfg"), "channel")
    expect(code == 0, "channel exits 0")
    expect(s["error_linf_rel"] <= 0.01, f"channel error_linf_rel = {s['error_linf_rel']:.3e} <= 0.01")


def check_xdmf():
    """Every XDMF DataItem resolves to an existing HDF5 dataset of the stated shape."""
    code, _, _, _ = run(inp("channel.cfg"), "xdmf", sets=["run.steps=2000", "output.interval=500"])
    expect(code == 0, "channel with outputs exits 0")
    p = subprocess.run([os.path.join(ARGS.tools, "check-xdmf"), os.path.join(ARGS.work, "xdmf")],
                       capture_output=True, text=True)
    print(p.stdout[-2000:])
    expect(p.returncode == 0, "tools/check-xdmf passes")


def check_paraview():
    """ParaView (pvbatch, if installed) opens the XDMF index: all outputs and arrays, grid in the x-y plane;
    and a DEM run's particles.xmf, written by 1 rank and by 2 and 4 ranks of a decomposed DEM: grains as
    vertices, bonds as lines, with their arrays."""
    pvbatch = shutil.which("pvbatch") or shutil.which("pvbatch3.11")
    if pvbatch is None:
        print("pvbatch not found: skipped (apt-get install paraview python3-paraview)")
        sys.exit(77)

    def opens(script, name, xmf, what):
        p = subprocess.run([pvbatch, os.path.join(os.path.dirname(__file__), script),
                            os.path.join(ARGS.work, name, xmf)], capture_output=True, text=True, timeout=300)
        print(p.stdout[-3000:])
        if "No module named 'paraview'" in p.stdout + p.stderr:
            expect(False, "pvbatch runs, but without ParaView's Python modules: apt-get install python3-paraview")
        if p.returncode != 0:
            print(p.stderr[-3000:])
        expect(p.returncode == 0, what)

    code, _, _, _ = run(inp("channel.cfg"), "paraview", sets=["run.steps=2000", "output.interval=500"])
    expect(code == 0, "channel with outputs exits 0")
    opens("paraview_open.py", "paraview", "fields.xmf", "ParaView's Xdmf3 reader reads every output")
    code, _, _, _ = run(inp("bench-dem.cfg"), "paraview-dem", ranks=1,
                        sets=["run.steps=20", "output.interval=10", "particles.relax_steps=200"])
    expect(code == 0, "bench-dem with outputs exits 0")
    opens("paraview_particles.py", "paraview-dem", "particles.xmf",
          "ParaView reads the particles (vertices) and bonds (lines) of every DEM output")
    for ranks in (2, 4):
        name = f"paraview-dem-{ranks}"
        code, _, _, _ = run(inp("bench-dem.cfg"), name, ranks=ranks,
                            sets=["run.steps=20", "output.interval=10", "particles.relax_steps=200",
                                  "dem.parallel=decomposed"])
        expect(code == 0, f"bench-dem decomposed on {ranks} ranks with outputs exits 0")
        opens("paraview_particles.py", name, "particles.xmf",
              f"ParaView reads the particles and bonds written by {ranks} ranks (decomposed DEM)")


def check_dfg():
    """DFG 2D-1 (immersed cylinder, D/h = 40): cd and delta_p within 1 % of Schaefer & Turek, recirculation
    length in the accepted band widened by 2 %, cl within 15 % (its reference is small and sensitive)."""
    code, s, _, _ = run(inp("dfg-2d1.cfg"), "dfg-2d1", sets=["output.final=false"])
    expect(code == 0, "dfg-2d1.cfg exits 0")
    cd, dp, cl, la = s["cd"], s["delta_p"], s["cl"], s["recirculation_length"]
    expect(abs(cd / 5.57953523384 - 1) <= 0.01, f"cd = {cd:.5f} within 1 % of 5.57954")
    expect(abs(dp / 0.11752016697 - 1) <= 0.01, f"delta_p = {dp:.5f} within 1 % of 0.11752")
    expect(0.0842 * 0.98 <= la <= 0.0852 * 1.02, f"recirculation_length = {la:.5f} near 0.0842-0.0852")
    expect(abs(cl / 0.010618948146 - 1) <= 0.15, f"cl = {cl:.5f} within 15 % of 0.010619")


def series(name):
    """series.csv of run `name` as a dict of numpy columns."""
    path = os.path.join(ARGS.work, name, "series.csv")
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def printed_stages(text):
    """The stage list rank 0 prints at start-up: (step stages in order, output stages, restart stages)."""
    lines = text.splitlines()
    start = next(i for i, l in enumerate(lines) if l.startswith("# time step (stages in order"))
    step, output, restart = [], [], []
    for line in lines[start + 1:]:
        m = re.match(r"^\s+\d+\. (\S+)( \*)?$", line)
        if m:
            step.append(m.group(1))
            continue
        for prefix, into in (("  with every output: ", output), ("  after a restart: ", restart)):
            if line.startswith(prefix) and line[len(prefix):] != "none":
                into.extend(line[len(prefix):].split(", "))
        if line.startswith("  after a restart: "):
            break
    return step, output, restart


def check_stage_list(text, s):
    """The coupled step printed at start-up is the wellbore's step in its order, and summary.json's stage
    times (time_<name>_s, in the order the loop made its timers) name the same stages."""
    step, output, restart = printed_stages(text)
    expect(step == ["coupling_cover", "pressure_schedule", "halo", "boundary", "collide_stream", "coupling_dem",
                    "particle_outlet", "wellbore_erosion"], f"printed coupled step {step}")
    timed = [k[len("time_"):-len("_s")] for k in s if k.startswith("time_") and k.endswith("_s") and k != "time_s"]
    expect(timed == step + ["check", "io"] + output + restart,
           f"summary stage times {timed} follow the printed list {step} + check, io + {output} + {restart}")


def check_wellbore_small():
    """wellbore-small.cfg (water) on 2 ranks, its first two stages (docs/model.md §7; the whole schedule is
    the README's main job): finishes (its wall time printed, not asserted); bonds break in the first stage (with water the grains
    are not held by the viscous damping of a 1000 x more viscous fluid: docs/wellbore.md, "Water"); the
    erosion ratio never decreases and is positive at the end of the second stage; the series columns
    docs/wellbore.md lists exist; tools/plot writes erosion.png, probes.png and one snapshot per stage."""
    code, s, text, wall = run(inp("wellbore-small.cfg"), "wellbore-small", ranks=2, sets=["run.end_time=0.2"])
    expect(code == 0 and s is not None and s["status"] == "ok", f"wellbore-small exits 0 ({wall:.0f} s)")
    # The wall time is reported, not asserted: it moves with the machine's load (docs/wellbore.md, "Cost").
    print(f"wellbore-small to 0.2 s: wall time {wall:.0f} s")
    check_stage_list(text, s)
    c = series("wellbore-small")
    for key in ("time_s", "pressure_difference_pa", "erosion_ratio", "broken_bonds", "probe_a_speed_m_s",
                "probe_b_speed_m_s"):
        expect(key in c, f"series.csv has {key}")
    with open(inp("wellbore-small.cfg"), "rb") as f:
        interval = tomllib.load(f)["boundary"]["schedule_interval"]
    first = c["time_s"] <= interval * (1.0 + 1e-9)
    r = c["erosion_ratio"]
    stage1_breaks = c["broken_bonds"][first].max()
    expect(stage1_breaks >= WATER_STAGE1_MIN_BREAKS,
           f"bonds break in the first stage ({stage1_breaks:.0f} >= {WATER_STAGE1_MIN_BREAKS})")
    expect(r[-1] > 0.0, f"erosion ratio at the end of the second stage {r[-1]:.4g} > 0")
    expect(np.all(np.diff(r) >= 0.0), "erosion ratio never decreases")
    expect(s["broken_bonds"] > 0, f"broken_bonds {s['broken_bonds']} > 0")
    expect(s["erosion_ratio"] == r[-1] or abs(s["erosion_ratio"] - r[-1]) <= 1e-12,
           "summary erosion_ratio equals the last series row")
    out = os.path.join(ARGS.work, "wellbore-small")
    p = subprocess.run([os.path.join(ARGS.tools, "plot"), out], capture_output=True, text=True)
    pngs = sorted(f for f in os.listdir(out) if f.endswith(".png"))
    expect(p.returncode == 0 and "erosion.png" in pngs and "probes.png" in pngs,
           f"tools/plot writes erosion.png and probes.png (exit {p.returncode})")
    snaps = [f for f in pngs if f.startswith("snapshot-")]
    expect(len(snaps) >= 2, f"tools/plot writes a snapshot per stage ({len(snaps)})")


def particle_file_bytes(name, step):
    """Every dataset of particles-STEP.h5 of run `name`, as bytes."""
    with h5py.File(os.path.join(ARGS.work, name, f"particles-{step:08d}.h5"), "r") as h:
        return {k: np.array(h[k]).tobytes() for k in h.keys() if isinstance(h[k], h5py.Dataset)}


def check_wellbore_restart():
    """wellbore-small.cfg with the DEM spread over the ranks (dem.parallel = "decomposed", docs/model.md §9),
    9000 steps (27 bonds broken from step 4900 on; the grains move too little to change owner yet): on 2
    ranks with a checkpoint at step 7500, that checkpoint continued on 3 ranks and, replicated, on 1 rank,
    and the replicated DEM on 1 rank give the same erosion curve (erosion_ratio, eroded and removed
    particles, broken bonds) at every check, and particle files and bond_breaks.csv bitwise equal at the
    end; the decomposed run exchanges with its neighbour only (summary dem_exchange_*)."""
    cfg = inp("wellbore-small.cfg")
    sets = ["run.check_interval=100", "output.interval=4500", "run.steps=9000"]
    dec = sets + ["dem.parallel=decomposed"]
    code, s2, _, _ = run(cfg, "wellbore-dec2", ranks=2, sets=dec + ["output.checkpoint_interval=7500"])
    checkpoint = os.path.join(ARGS.work, "wellbore-dec2", "checkpoint-7500.h5")
    expect(code == 0 and os.path.exists(checkpoint) and s2["dem_parallel"] == "decomposed",
           "decomposed on 2 ranks to step 9000 exits 0 and writes checkpoint-7500.h5")
    expect(s2["dem_exchange_neighbours"] == 1 and s2["dem_exchange_messages_per_dem_step"] > 1.0,
           f"2 ranks: one neighbour, {s2['dem_exchange_messages_per_dem_step']:.2f} messages per DEM step (a "
           f"ghost refresh per sub-step, and per lattice step the forces sent back and the end-of-step "
           f"velocities), the ghosts built {s2['dem_exchange_rebuilds']} time(s)")
    code, s1, _, _ = run(cfg, "wellbore-rep1", ranks=1, sets=sets + ["dem.parallel=replicated"])
    expect(code == 0 and s1["dem_parallel"] == "replicated", "replicated on 1 rank exits 0")
    code, s3, _, _ = run(cfg, "wellbore-dec3", ranks=3, sets=dec, extra=["--restart", checkpoint])
    expect(code == 0 and s3["final_step"] == 9000, "the checkpoint continued on 3 ranks reaches step 9000")
    # dem.parallel is not physics: the decomposed run's checkpoint continues replicated too.
    code, s4, _, _ = run(cfg, "wellbore-rep-from-dec", ranks=1, sets=sets + ["dem.parallel=replicated"],
                         extra=["--restart", checkpoint])
    expect(code == 0 and s4["final_step"] == 9000, "the checkpoint continued replicated on 1 rank reaches step 9000")
    ref = series("wellbore-rep1")
    expect(ref["broken_bonds"][-1] >= 20, f"bonds break ({ref['broken_bonds'][-1]:.0f})")
    for name, label in (("wellbore-dec2", "2 ranks"), ("wellbore-dec3", "3 ranks from the checkpoint"),
                        ("wellbore-rep-from-dec", "replicated on 1 rank from the checkpoint")):
        got = series(name)
        rows = {int(t): k for k, t in enumerate(got["step"])}
        first = 0 if name == "wellbore-dec2" else 7500  # a restart's series.csv starts after its checkpoint
        pairs = [(k, rows.get(int(t))) for k, t in enumerate(ref["step"]) if t > first]
        same = len(pairs) > 0 and all(j is not None for _, j in pairs)
        for key in ("erosion_ratio", "eroded_particles", "removed_particles", "broken_bonds"):
            same = same and all(ref[key][i] == got[key][j] for i, j in pairs)
        expect(same, f"{label}: the erosion curve equals the replicated 1-rank run's at all {len(pairs)} checks")
        a, b = particle_file_bytes("wellbore-rep1", 9000), particle_file_bytes(name, 9000)
        expect(a.keys() == b.keys() and all(a[k] == b[k] for k in a),
               f"{label}: particles-00009000.h5 bitwise the replicated 1-rank run's ({len(a)} datasets)")
        with open(os.path.join(ARGS.work, "wellbore-rep1", "bond_breaks.csv")) as f, \
                open(os.path.join(ARGS.work, name, "bond_breaks.csv")) as g:
            expect(f.read() == g.read(), f"{label}: bond_breaks.csv equal")


def check_moving_disc_galilean():
    """A disc moving at -U through fluid at rest (2 ranks) feels the drag of the fixed disc in a stream U
    (3 ranks): final cd within 1 %, time-mean cd within 2 % (the impulsive starts ring differently)."""
    code_m, s_m, _, _ = run(inp("moving-disc.cfg"), "moving-disc")
    code_f, s_f, _, _ = run(inp("moving-disc.cfg"), "fixed-disc", ranks=3,
                            sets=["obstacles.velocity_x=[0.0]", "initial.type=uniform", "initial.velocity_x=1.0",
                                  "initial.velocity_y=0.0"])
    expect(code_m == 0 and code_f == 0, "both runs exit 0")
    cd_m, cd_f = s_m["cd"], s_f["cd"]
    expect(abs(cd_m / cd_f - 1) <= 0.01, f"final cd moving {cd_m:.5f} vs fixed {cd_f:.5f} within 1 %")
    mean_m, mean_f = series("moving-disc")["cd"].mean(), series("fixed-disc")["cd"].mean()
    expect(abs(mean_m / mean_f - 1) <= 0.02, f"time-mean cd moving {mean_m:.5f} vs fixed {mean_f:.5f} within 2 %")


def check_stability_guard():
    """The stability guard stops with exit 3, names step and cell, and writes status 'unstable'."""
    code, s, text, _ = run(inp("taylor-green.cfg"), "unstable", sets=["run.max_lattice_velocity=1e-4"],
                           expect_code=3)
    expect(code == 3, f"exit code 3 (got {code})")
    expect(s is not None and s["status"] == "unstable", "summary.json status is 'unstable'")
    expect("step" in text and "cell (" in text, "message names the step and the cell")
    # The last state is written for inspection, never with NaN in it.
    code, s, text, _ = run(inp("taylor-green.cfg"), "blowup",
                           sets=["time.dt=8.138e-4", "fluid.viscosity=1e-8", "fluid.collision=bgk",
                                 "initial.velocity=5.0", "run.steps=5000", "run.check_interval=1000",
                                 "run.max_lattice_velocity=1.0", "output.interval=100"], expect_code=3)
    expect(code == 3, f"BGK blow-up: exit code 3 (got {code})")
    out = os.path.join(ARGS.work, "blowup")
    files = sorted(os.path.join(out, f) for f in os.listdir(out) if f.startswith("fields-") and f.endswith(".h5"))
    expect(len(files) > 0, "fields were written")
    bad = []
    for path in files:
        with h5py.File(path, "r") as f:
            bad += [f"{os.path.basename(path)}/{key}" for key in f if not np.all(np.isfinite(f[key][...]))]
    expect(not bad, f"no NaN or Inf in the {len(files)} field files {bad if bad else ''}")
    with h5py.File(files[-1], "r") as f:
        marked = int(np.sum(f["finite"][...] == 0)) if "finite" in f else -1
    expect(marked >= 0, f"the last state carries the field 'finite' ({marked} non-finite cells marked)")


def check_dem_collision():
    """Two equal discs, one head-on collision (linear spring-dashpot, xi = 0.5, no_tension = false):
    restitution within 0.5 % of exp(-pi xi / sqrt(1 - xi^2)), contact time within 1 % of
    pi / (omega_n sqrt(1 - xi^2)). The time step (0.001 of critical) keeps the discretisation error ~0.2 %."""
    code, s, _, _ = run(inp("dem-collision.cfg"), "dem-collision", ranks=1)
    expect(code == 0, "dem-collision.cfg exits 0")
    xi = s["damping_ratio"]
    e_exact = math.exp(-math.pi * xi / math.sqrt(1 - xi * xi))
    expect(abs(s["restitution_expected"] / e_exact - 1) < 1e-12, "restitution_expected is the formula's")
    e, tc, tc_exact = s["restitution"], s["contact_time_s"], s["contact_time_expected_s"]
    expect(s["collisions"] == 1, "exactly one contact")
    expect(abs(e / e_exact - 1) <= 0.005, f"restitution {e:.6f} within 0.5 % of {e_exact:.6f}")
    expect(abs(tc / tc_exact - 1) <= 0.01, f"contact time {tc:.6e} s within 1 % of {tc_exact:.6e} s")


def check_bond_tension():
    """A bonded pair pulled apart at 5 um/s: peak tension within 1 % of F_bn, break separation within 1 % of
    delta_2 (a tension break); the series traces the linear-softening law (force within 1 % + 0.05 N of
    Wang et al. 2019, eq. 6, at every row, the dashpot adding 0.012 N)."""
    code, s, _, _ = run(inp("bond-tension.cfg"), "bond-tension", ranks=1)
    expect(code == 0, "bond-tension.cfg exits 0")
    peak, fbn = s["peak_force_n"], s["critical_bond_force_n"]
    sep, d2 = s["break_separation_m"], s["delta2_m"]
    expect(abs(peak / fbn - 1) <= 0.01, f"peak force {peak:.5f} N within 1 % of {fbn} N")
    expect(sep is not None and abs(sep / d2 - 1) <= 0.01, f"break separation {sep} m within 1 % of {d2} m")
    expect(s["break_mode"] == "tension", f"the bond broke in tension ({s['break_mode']})")
    ser = series("bond-tension")
    d1, k = s["delta1_m"], fbn / -s["delta1_m"]
    intact = ser["bond_intact"] > 0
    delta = ser["overlap_m"][intact]
    law = np.where(delta >= d1, -k * delta, -k * d1 * (delta - d2) / (d1 - d2))
    err = np.abs(ser["bond_tension_n"][intact] - law) - (0.01 * np.abs(law) + 0.05)
    expect(len(delta) > 50 and np.all(err <= 0), f"{len(delta)} series rows follow the softening law")
    expect(np.all(ser["bond_tension_n"][~intact] == 0), "no force after the break")


def particle_datasets(name):
    out = os.path.join(ARGS.work, name)
    files = sorted(f for f in os.listdir(out) if f.startswith("particles-") and f.endswith(".h5"))
    return datasets(os.path.join(out, files[-1]))


def check_dem_decomposition():
    """bench-dem.cfg (3591 bonded discs, replicated DEM) for 500 steps on 1, 2 and 4 ranks: particle
    datasets (by id) equal to 1e-12 relative, the same broken bonds, no particle lost; the XDMF index
    resolves."""
    ref = None
    for ranks in (1, 2, 4):
        name = f"dem-decomp-{ranks}"
        code, s, _, _ = run(inp("bench-dem.cfg"), name, ranks=ranks, sets=["run.steps=500"])
        expect(code == 0, f"bench-dem.cfg on {ranks} ranks exits 0")
        expect(s["particles"] == 3591, f"{s['particles']} particles on {ranks} ranks")
        d = particle_datasets(name)
        with open(os.path.join(ARGS.work, name, "bond_breaks.csv")) as f:
            breaks = f.read()
        if ref is None:
            ref = (d, breaks, s)
            expect(s["broken_bonds"] > 0 and s["bonds"] > 0, f"some bonds break ({s['broken_bonds']} of "
                                                             f"{s['bonds_initial']})")
            continue
        rd, rbreaks, rs = ref
        same = rd.keys() == d.keys()
        worst = 0.0
        for key in rd:
            if not same or rd[key].shape != d[key].shape:
                same = False
                break
            a, b = rd[key].astype(float), d[key].astype(float)
            scale = max(np.max(np.abs(a)), 1e-300)
            worst = max(worst, float(np.max(np.abs(a - b))) / scale)
        expect(same and worst <= 1e-12, f"{ranks} ranks: particle and bond datasets equal to 1 rank "
                                        f"(largest relative difference {worst:.3g})")
        expect(breaks == rbreaks and s["broken_bonds"] == rs["broken_bonds"],
               f"{ranks} ranks: the same {s['broken_bonds']} broken bonds")
    p = subprocess.run([os.path.join(ARGS.tools, "check-xdmf"), os.path.join(ARGS.work, "dem-decomp-1")],
                       capture_output=True, text=True)
    print(p.stdout[-1000:])
    expect(p.returncode == 0, "tools/check-xdmf passes on particles.xmf")


def check_dem_decomposed():
    """bench-dem.cfg for 500 steps with dem.parallel = "decomposed" on 2, 3, 4 ranks and a 1 x 4 grid:
    every particle file, series.csv and bond_breaks.csv bitwise those of the replicated 1-rank run; a
    checkpoint of 2 ranks at step 250 continued on 3 ranks ends bitwise the same; dem-collision.cfg and
    bond-tension.cfg decomposed on 2 ranks give the 1-rank series and results (docs/model.md §9)."""
    sets = ["run.steps=500", "output.interval=250", "run.check_interval=250"]

    def files(name):
        d = os.path.join(ARGS.work, name)
        out = {}
        for f in sorted(os.listdir(d)):
            if f.startswith("particles-") and f.endswith(".h5"):
                with h5py.File(os.path.join(d, f), "r") as h:
                    out[f] = {k: np.array(h[k]).tobytes() for k in h.keys() if isinstance(h[k], h5py.Dataset)}
            elif f in ("series.csv", "bond_breaks.csv"):
                with open(os.path.join(d, f)) as t:
                    out[f] = t.read()
        return out

    code, s, _, _ = run(inp("bench-dem.cfg"), "dem-dec-ref", ranks=1, sets=sets)
    expect(code == 0 and s["dem_parallel"] == "replicated", "the replicated 1-rank run exits 0")
    ref = files("dem-dec-ref")
    expect(s["broken_bonds"] > 0, f"bonds break ({s['broken_bonds']} of {s['bonds_initial']})")
    for ranks, extra, label in ((2, (), "2 ranks"), (3, (), "3 ranks"), (4, (), "4 ranks"),
                                (4, ("-da_processors_x", "1", "-da_processors_y", "4"), "a 1 x 4 grid")):
        name = f"dem-dec-{label.replace(' ', '')}"
        code, s, _, _ = run(inp("bench-dem.cfg"), name, ranks=ranks, sets=sets + ["dem.parallel=decomposed"],
                            extra=extra)
        expect(code == 0 and s["dem_parallel"] == "decomposed" and s["particles"] == 3591,
               f"decomposed on {label} exits 0 with 3591 particles")
        got = files(name)
        expect(got.keys() == ref.keys() and all(got[k] == ref[k] for k in ref),
               f"{label}: {len(ref)} particle files, series.csv and bond_breaks.csv bitwise the 1-rank run's")
    cp = sets + ["dem.parallel=decomposed", "output.checkpoint_interval=250"]
    code, _, _, _ = run(inp("bench-dem.cfg"), "dem-dec-restart", ranks=2, sets=["run.steps=250"] + cp[1:])
    expect(code == 0, "2 ranks to step 250 with a checkpoint exit 0")
    code, _, _, _ = run(inp("bench-dem.cfg"), "dem-dec-restart", ranks=3, sets=cp, extra=["--restart", "latest"],
                        fresh=False)
    got = files("dem-dec-restart")
    expect(code == 0 and got.keys() == ref.keys() and all(got[k] == ref[k] for k in ref),
           "continued on 3 ranks: every particle file, series.csv and bond_breaks.csv bitwise the 1-rank run's")
    # The two-disc analyses read their discs from the owners: the same series and results as replicated.
    for cfg, keys in (("dem-collision.cfg", ("restitution", "contact_time_s", "impact_velocity_m_s")),
                      ("bond-tension.cfg", ("peak_force_n", "break_separation_m", "break_mode"))):
        name = cfg.replace(".cfg", "")
        code_r, s_r, _, _ = run(inp(cfg), f"dem-dec-{name}-r", ranks=1)
        code_d, s_d, _, _ = run(inp(cfg), f"dem-dec-{name}-d", ranks=2, sets=["dem.parallel=decomposed"])
        same = code_r == 0 and code_d == 0 and all(s_r[k] == s_d[k] for k in keys) and \
            files(f"dem-dec-{name}-r")["series.csv"] == files(f"dem-dec-{name}-d")["series.csv"]
        expect(same, f"{cfg} decomposed on 2 ranks: series.csv and {', '.join(keys)} those of 1 rank")


BAD_CASES = [
    # (name, file content (None: the good input, MISSING: no file), extra args, expected exit code, expected text).
    # Later --set values win, so a bad output.dir here replaces the harmless one run_bad() passes first.
    ("unknown key", "[domain]\nnx = 8\nny = 8\nlength_x = 1.0\nlength_y = 1.0\nnz = 3\n", [], 2, "nz"),
    ("misspelt key", None, ["--set", "domain.nxx=16"], 2, "did you mean"),
    ("duplicate key", "[domain]\nnx = 8\nnx = 9\n", [], 2, "duplicate"),
    ("wrong type", None, ["--set", "domain.nx=abc"], 2, "domain.nx"),
    ("real for integer", None, ["--set", "domain.nx=64.0"], 2, "integer"),
    ("nan", None, ["--set", "fluid.viscosity=nan"], 2, "finite"),
    ("out of range", None, ["--set", "fluid.tau=0.4"], 2, "fluid.tau"),
    ("bad choice", None, ["--set", "fluid.collision=bkg"], 2, "bgk"),
    ("balance by grains without grains", None, ["--set", "domain.balance=grains"], 2, "domain.balance"),
    ("balance cost without balance", None, ["--set", "domain.balance_edge_cost=3"], 2, "domain.balance is 'cells'"),
    ("inconsistent cells", None, ["--set", "domain.ny=50"], 2, "square"),
    ("both tau and dt", None, ["--set", "time.dt=1e-3", "--set", "fluid.tau=0.7"], 2, "alternatives"),
    ("key without effect", None, ["--set", "boundary.left.pressure=5"], 2, "no effect"),
    ("broken syntax", "[domain\nnx = 8\n", [], 2, ":1"),
    ("empty file", "", [], 2, "empty"),
    ("binary file", b"\x7fELF\x00\x01\x02\x03" * 64, [], 2, "binary"),
    ("missing file", "MISSING", [], 4, "does not exist"),
    ("malformed --set", None, ["--set", "domain.nx"], 2, "--set"),
    ("--set without value", None, ["--set"], 2, "--set"),
    ("unknown option", None, ["--frobnicate"], 2, "unknown option"),
    ("output dir cannot be created", None, ["--set", "output.dir=/proc/bplbm/out"], 4, "output.dir"),
    ("bad process grid", None, ["-da_processors_x", "3"], 2, "da_processors"),
    ("process grid not a number", None, ["-da_processors_x", "abc"], 2, "whole number of ranks"),
    ("lattice that cannot fit", None, ["--set", "domain.nx=1000000", "--set", "domain.ny=1000000"], 2,
     "GiB per rank"),
    ("force with Zou-He", None, ["--set", "boundary.left.type=pressure", "--set", "boundary.left.pressure=0",
                                 "--set", "boundary.right.type=pressure", "--set", "boundary.right.pressure=0",
                                 "--set", "fluid.acceleration_x=1"], 2, "not supported"),
    ("DEM key in a fluid scene", None, ["--set", "contact.k_n=5e7"], 2, "scene.type is 'fluid'"),
    ("DEM scene without its contact law", "[scene]\ntype = \"dem\"\n[particles]\ngenerator = \"list\"\n"
     "density = 3000.0\nx = [0.0]\ny = [0.0]\nradius = [0.01]\n[run]\nsteps = 10\n", [], 2, "contact.model"),
    ("fluid key in a DEM scene", "DEM", ["--set", "fluid.tau=0.7"], 2, "scene.type is 'dem'"),
    ("sponge wider than the domain", None, ["--set", "sponge.side=right", "--set", "sponge.length=2.0",
                                            "--set", "sponge.velocity_x=0", "--set", "sponge.velocity_y=0"],
     2, "wider than the domain"),
    ("sample file missing", "[scene]\ntype = \"dem\"\n[particles]\ngenerator = \"checkpoint\"\n"
     "file = \"/nonexistent/sample.h5\"\ndensity = 3000.0\n[contact]\nmodel = \"linear-spring-dashpot\"\n"
     "k_n = 5e7\nk_t = 5e7\ndamping_ratio = 0.5\nfriction = 0.1\n[run]\nsteps = 10\n", [], 4, "particles.file"),
    ("sample file that is not a checkpoint", "[scene]\ntype = \"dem\"\n[particles]\ngenerator = \"checkpoint\"\n"
     "file = \"/etc/hostname\"\ndensity = 3000.0\n[contact]\nmodel = \"linear-spring-dashpot\"\n"
     "k_n = 5e7\nk_t = 5e7\ndamping_ratio = 0.5\nfriction = 0.1\n[run]\nsteps = 10\n", [], 4, "particles.file"),
    ("particle inside the cavity wall", "DEM", ["--set", "walls.cavity=[0.0, 0.0, 0.005]"], 2, "inside the cavity"),
    ("cavity shrink without a cavity", "DEM", ["--set", "walls.cavity_shrink=[0.0, 1.0]"], 2, "walls.cavity"),
    ("inflow ramp without an inflow", None, ["--set", "boundary.ramp_time=1.0"], 2, "needs a velocity"),
    ("moving disc leaves the domain", None, ["--set", "obstacles.x=[0.5]", "--set", "obstacles.y=[0.5]",
                                             "--set", "obstacles.radius=[0.05]", "--set", "obstacles.velocity_x=[10.0]"],
     2, "would reach"),
    ("growing disc that moves", None, ["--set", "obstacles.x=[0.5]", "--set", "obstacles.y=[0.5]",
                                       "--set", "obstacles.radius=[0.05]", "--set", "obstacles.velocity_x=[0.01]",
                                       "--set", "obstacles.grow_time=0.1"], 2, "cannot move"),
]


def check_settling_disc():
    """settling-disc.cfg (a disc settling in a closed 2 x 6 cm channel, D/h = 25), 2 ranks: the peak Reynolds
    number re_max = rho_s |v| D / mu within 5 % of Glowinski et al.'s 17.3 (|v| D / nu is 1.25
    times smaller; inputs/settling-disc.cfg says why the reference is read this way); on the terminal plateau the
    fluid force balances the buoyant weight within 1 %; the disc stays on the centre line (|dx| < 1e-9 m,
    symmetric set-up); 1 rank gives the same re_max to 1e-9 relative (replicated DEM, summed forces)."""
    code, s, _, wall = run(inp("settling-disc.cfg"), "settling-disc")
    expect(code == 0, f"settling-disc.cfg exits 0 ({wall:.1f} s on 2 ranks)")
    ref = 17.3
    print(f"re_max (rho_s |v| D / mu) = {s['re_max']:.4f}, re_max_fluid_density = {s['re_max_fluid_density']:.4f}, "
          f"terminal_velocity_m_s = {s['terminal_velocity_m_s']:.5f} at t = {s['time_re_max_s']:.3f} s")
    expect(abs(s["re_max"] / ref - 1) <= 0.05, f"re_max {s['re_max']:.3f} within 5 % of {ref}")
    expect(abs(s["force_balance_final"] - 1) <= 0.01,
           f"fluid force / buoyant weight at the end {s['force_balance_final']:.4f} within 1 % of 1")
    expect(abs(s["final_x_m"] - 0.01) < 1e-9, f"disc stays on the centre line (x = {s['final_x_m']:.12g} m)")
    code1, s1, _, _ = run(inp("settling-disc.cfg"), "settling-disc-1", ranks=1)
    expect(code1 == 0 and abs(s1["re_max"] / s["re_max"] - 1) <= 1e-9,
           f"1 rank: re_max {s1['re_max']:.12g} vs 2 ranks {s['re_max']:.12g} (1e-9 relative)")


def check_output_dir():
    """Output directories: a fresh run into another run's results is refused (exit 2) leaving them as they
    were, --overwrite replaces them; a run that fails with exit 2 in a directory holding an 'ok' summary
    leaves status 'error', exit_code 2; a second run in a busy directory is refused (exit 2, naming the
    first run, under 20 s) without touching it; a lock left by a process that is gone is taken over;
    output.checkpoint_keep keeps the newest checkpoints, output.checkpoint_wall_interval checkpoints by the
    wall clock."""
    cfg = inp("taylor-green.cfg")
    out = os.path.join(ARGS.work, "outdir-used")
    code, s, _, _ = run(cfg, "outdir-used", sets=["run.steps=100"])
    expect(code == 0 and s["status"] == "ok", "first run exits 0")
    code, s, text, _ = run(cfg, "outdir-used", sets=["run.steps=200"], expect_code=2, fresh=False)
    expect(code == 2 and "holds another run's results" in text and s["status"] == "ok" and s["final_step"] == 100,
           f"a fresh run into its results: exit {code} (want 2), the first run's summary kept")
    code, s, text, _ = run(cfg, "outdir-used", sets=["run.steps=200"], extra=["--overwrite"], fresh=False)
    expect(code == 0 and s["final_step"] == 200 and "removed the" in text, "--overwrite replaces them")
    code, s, _, _ = run(cfg, "outdir-used", sets=["run.steps=-5"], expect_code=2, fresh=False)
    expect(code == 2 and s is not None and s["status"] == "error" and s["exit_code"] == 2,
           "an invalid input leaves summary.json status 'error', exit_code 2 over the 'ok' one")
    expect(not os.path.exists(os.path.join(out, "bplbm.lock")), "no lock left behind")

    code, _, _, _ = run(cfg, "outdir-keep", sets=["run.steps=1000", "output.checkpoint_interval=100",
                                                  "output.checkpoint_keep=2"])
    kept = sorted(f for f in os.listdir(os.path.join(ARGS.work, "outdir-keep")) if f.startswith("checkpoint-"))
    expect(code == 0 and kept == ["checkpoint-1000.h5", "checkpoint-900.h5"],
           f"output.checkpoint_keep = 2 keeps the newest two: {kept}")
    code, _, _, _ = run(cfg, "outdir-wall", sets=["run.steps=1000", "output.checkpoint_wall_interval=1e-9",
                                                  "output.checkpoint_keep=1"])
    kept = sorted(f for f in os.listdir(os.path.join(ARGS.work, "outdir-wall")) if f.startswith("checkpoint-"))
    expect(code == 0 and len(kept) == 1 and kept[0] != "checkpoint-1000.h5",
           f"output.checkpoint_wall_interval checkpoints by the wall clock without a step interval: {kept}")

    busy = os.path.join(ARGS.work, "outdir-busy")
    shutil.rmtree(busy, ignore_errors=True)
    first = subprocess.Popen(solver_command(cfg, busy, 2, ["run.steps=1000000"], []), stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL)
    deadline = time.time() + 60
    while time.time() < deadline and not os.path.exists(os.path.join(busy, "series.csv")):
        time.sleep(0.05)
    with open(os.path.join(busy, "bplbm.lock")) as f:
        lock = f.read()
    code, _, text, wall = run(cfg, "outdir-busy", sets=["run.steps=100"], extra=["--overwrite"], expect_code=2,
                              fresh=False)
    expect(code == 2 and "in use by another run" in text and within(wall, 20),
           f"a second run in a busy directory: exit {code} (want 2) in {wall:.1f} s, names the first run")
    with open(os.path.join(busy, "bplbm.lock")) as f:
        expect(f.read() == lock and not os.path.exists(os.path.join(busy, "summary.json")),
               "the busy directory's lock is untouched and no summary written into it")
    first.send_signal(signal.SIGUSR1)
    expect(first.wait(timeout=120) == 5, "the first run stops with exit 5 on SIGUSR1")
    expect(not os.path.exists(os.path.join(busy, "bplbm.lock")), "and removes its lock")

    gone = subprocess.Popen(["true"])
    gone.wait()
    with open(os.path.join(busy, "bplbm.lock"), "w") as f:
        f.write(f"host={socket.gethostname()}\npid={gone.pid}\nstarted=2026-01-01T00:00:00Z\njob=\n")
    code, s, text, _ = run(cfg, "outdir-busy", sets=["run.steps=100"], extra=["--overwrite"], fresh=False)
    expect(code == 0 and "taking over" in text, "a lock whose process is gone is taken over")


def check_io_faults():
    """I/O failures on rank 0 alone (the test fault hook BPLBM_FAULT fails its N-th write of a kind as a full
    disk would): each of the series, XDMF, particle, bond-break, summary and checkpoint writes in turn makes
    every rank exit with 4 in under 30 s (no hang), with summary.json status 'io_error' naming the fault
    where summary.json itself can be written; a restart whose series columns differ from the checkpointed
    run's (its analysis removed) is refused with exit 2 before its first step."""
    tg = inp("taylor-green.cfg")
    fluid = ["run.steps=400", "output.interval=100", "output.checkpoint_interval=200"]
    dem = inp("bond-tension.cfg")
    cases = [("series:3", tg, fluid), ("xdmf:2", tg, fluid), ("summary:1", tg, fluid), ("checkpoint:1", tg, fluid),
             ("particles:2", dem, ["output.interval=200"]), ("bond_breaks:2", dem, ["output.interval=200"]),
             ("checkpoint:1", dem, ["output.checkpoint_interval=200"])]
    for k, (fault, cfg, sets) in enumerate(cases):
        name = f"fault-{k}"
        out = os.path.join(ARGS.work, name)
        shutil.rmtree(out, ignore_errors=True)
        env = dict(os.environ, BPLBM_FAULT=fault)
        t0 = time.time()
        p = subprocess.run(solver_command(cfg, out, 2, sets, []), capture_output=True, text=True, timeout=120,
                           env=env)
        wall = time.time() - t0
        text = p.stdout + p.stderr
        path = os.path.join(out, "summary.json")
        s = json.load(open(path)) if os.path.exists(path) else None
        said = s is not None and s["status"] == "io_error" and s["exit_code"] == 4 and "BPLBM_FAULT" in s["message"]
        ok = p.returncode == 4 and within(wall, 30) and "No space left on device" in text and (said or fault == "summary:1")
        if not ok:
            print(text[-2000:])
        expect(ok, f"{os.path.basename(cfg)} with BPLBM_FAULT={fault}: exit {p.returncode} (want 4) in {wall:.1f} s"
                   f", summary.json says why: {said}")

    code, _, _, _ = run(tg, "fault-columns", sets=["run.steps=200", "output.checkpoint_interval=100",
                                                   "analysis.type=energy"])
    expect(code == 0, "run with analysis energy (three series columns) and a checkpoint exits 0")
    checkpoint = os.path.join(ARGS.work, "fault-columns", "checkpoint-100.h5")
    code, _, text, _ = run(tg, "fault-columns", sets=["run.steps=200", "analysis.type=none"],
                           extra=["--restart", checkpoint], expect_code=2, fresh=False)
    expect(code == 2 and "other columns" in text, f"a restart without the [analysis]: exit {code} (want 2)")


def check_bad_sample():
    """A prepared sample (particles.generator = "checkpoint") whose particle ids are out of range (-1, 10^12;
    written without digests, as another tool would): exit 4 naming the file and the id, under 20 s."""
    code, _, _, _ = run(inp("bond-tension.cfg"), "sample-source", sets=["output.checkpoint_interval=100",
                                                                         "run.steps=100"])
    expect(code == 0, "bond-tension run with a checkpoint exits 0")
    with open(inp("bond-tension.cfg")) as f:
        text = f.read()
    head, tail = text.index('generator = "list"'), text.index("[contact]")
    for bad in (-1, 10**12):
        sample = os.path.join(ARGS.work, f"sample-id{bad}.h5")
        shutil.copy(os.path.join(ARGS.work, "sample-source", "checkpoint-100.h5"), sample)
        with h5py.File(sample, "r+") as f:
            ids = f["dem/particle_id"]
            values = ids[...]
            values[0] = bad
            ids[...] = values
            del ids.attrs["bplbm_digest"]
        cfg = os.path.join(ARGS.work, f"sample-id{bad}.cfg")
        with open(cfg, "w") as f:
            f.write(text[:head] + f'generator = "checkpoint"\nfile = "{sample}"\ndensity = 3000.0\n\n' + text[tail:])
        code, _, out, wall = run(cfg, f"sample-id{bad}", expect_code=4)
        expect(code == 4 and sample in out and f"= {bad}" in out and within(wall, 20),
               f"particle id {bad}: exit {code} (want 4) naming the file and the id, {wall:.1f} s")


def check_coupled_unstable():
    """A DEM instability inside a coupled step (settling-disc.cfg thrown at the bottom wall with
    dem.max_overlap = 1e-7): exit 3, summary.json status 'unstable', and the last fields and particles
    written at the failing step; wellbore-small.cfg decomposed stops where replicated does."""
    sets = ["particles.y=[0.0013]", "particles.velocity_y=[-0.2]", "dem.max_overlap=1e-7", "run.end_time=0.05"]
    code, s, text, _ = run(inp("settling-disc.cfg"), "coupled-unstable", sets=sets, expect_code=3)
    out = os.path.join(ARGS.work, "coupled-unstable")
    step = s.get("final_step") if s else None
    expect(code == 3 and s is not None and s["status"] == "unstable" and "overlap" in s["message"],
           f"exit {code} (want 3), status {s and s['status']}, the overlap named")
    expect(step is not None and os.path.exists(os.path.join(out, f"fields-{step:08d}.h5")) and
           os.path.exists(os.path.join(out, f"particles-{step:08d}.h5")),
           f"fields and particles of the failing step {step} written")
    # wellbore-small.cfg (decomposed, with an outlet) past its first contacts with dem.max_overlap = 1e-4:
    # decomposed, the end-of-step checks ride on the outlet's reduction; it stops at the step, and with the
    # message, of the replicated run, where every rank finds the overlap itself.
    found = {}
    for mode in ("decomposed", "replicated"):
        code, s, _, _ = run(inp("wellbore-small.cfg"), "coupled-unstable-" + mode,
                            sets=["dem.max_overlap=1e-4", "dem.parallel=" + mode], expect_code=3)
        found[mode] = (code, s and s["status"], s and s.get("final_step"), s and s.get("message"))
    d = found["decomposed"]
    expect(d == found["replicated"] and d[0] == 3 and d[1] == "unstable" and "overlap" in (d[3] or ""),
           f"wellbore-small decomposed {d[:3]} as replicated {found['replicated'][:3]}, the overlap named")


def check_bad_input():
    """Bad input: exit 2 (4 for I/O), a message that names the problem, under 20 s, no crash text."""
    for name, content, args, want, needle in BAD_CASES:
        path = inp("taylor-green.cfg")
        if content == "MISSING":
            path = os.path.join(ARGS.work, "no-such-input.cfg")
        elif content == "DEM":
            path = inp("dem-collision.cfg")
        elif content is not None:
            path = os.path.join(ARGS.work, "bad-input.cfg")
            with open(path, "wb") as f:
                f.write(content.encode() if isinstance(content, str) else content)
        cmd = [ARGS.mpiexec, "--oversubscribe", "-np", "2", os.path.join(ARGS.build, "bplbm-mpi"), path,
               "--set", "output.dir=" + os.path.join(ARGS.work, "bad-out")] + list(args)
        t0 = time.time()
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
        wall = time.time() - t0
        text = p.stdout + p.stderr
        crash = any(w in text for w in ("Segmentation", "core dumped", "terminate called", "PETSC ERROR",
                                        "MPI_ABORT", "Abort"))
        ok = p.returncode == want and needle in text and within(wall, 20) and not crash
        if not ok:
            print(text[-1500:])
        expect(ok, f"bad input '{name}': exit {p.returncode} (want {want}), {wall:.1f} s, "
                   f"names '{needle}': {needle in text}, crash text: {crash}")


def main():
    global ARGS
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("check")
    ap.add_argument("--build", required=True)
    ap.add_argument("--inputs", required=True)
    ap.add_argument("--tools", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--mpiexec", default="mpirun")
    ARGS = ap.parse_args()
    os.makedirs(ARGS.work, exist_ok=True)
    fn = globals().get("check_" + ARGS.check)
    if fn is None:
        print("unknown check", ARGS.check)
        return 2
    print(fn.__doc__.strip())
    try:
        fn()
    except Exception as e:  # a failed run without summary.json, etc.
        expect(False, f"check raised {type(e).__name__}: {e}")
    passed = sum(RESULTS)
    print(f"{passed} passed, {len(RESULTS) - passed} failed")
    return 0 if passed == len(RESULTS) and RESULTS else 1


if __name__ == "__main__":
    sys.exit(main())
