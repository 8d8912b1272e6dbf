#!/usr/bin/env python3
"""The hostile-input corpus of issue #11: malformed and extreme inputs thrown at the `sphygmo` binary as a hostile new
user would, each outcome classified.

    python3 tests/hostile/corpus.py --bin target/release/sphygmo [--data ../shared/benchmarks] [--work DIR]
        [--family NAME]... [--json FILE] [--verbose]

Families: network (field mutations of a description: every numeric field at 0, -1, 1e30, 1e-30, nan, inf; each one
`network check`ed and, if accepted, simulated), structure (truncations, junk, topology nonsense), grid (node
counts), openbf (mutated openBF YAML and inlet files), waveform (CSV files for `analyze` and `estimate`), set
(`--set` extremes), output (where and how outputs are written), library (resume, corruption, locks).

Each case is classified:
- clear error: exit code 1-3 with a message starting `error:` and no panic;
- warned: a result given (exit 0, or 2 for `--strict`) with a `warning:` on standard error that names the reason;
- accepted: exit 0 where the input is valid, and the output passes a plausibility check;
- panic: exit code 101 or "panicked" in stderr;  abort: killed by a signal or an allocation failure;
- silent nonsense: exit 0 on an input that must be refused, or an implausible result presented as one;
- data lost: a check on the files around the run failed (an old output overwritten by a failed run, a half-written
  file, runs of two networks mixed);
- mismatch: `network check` accepted a description that `simulate` then refused (counted apart: the run may
  legitimately diverge, but validation should have said so);
- wrongly refused: a valid input refused.

It prints a table per family and exits 1 if any case panicked, aborted, produced silent nonsense or lost data.
Needs only Python 3.9+ (no packages). A few minutes on two cores.
"""

import argparse
import json
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
Y = ROOT / "tests" / "networks" / "y-bifurcation.toml"
OUTCOMES = ["clear error", "warned", "accepted", "mismatch", "panic", "abort", "silent nonsense", "data lost", "wrongly refused", "timeout"]
BAD = {"panic", "abort", "silent nonsense", "data lost", "timeout"}


class Runner:
    def __init__(self, binary, work, verbose):
        self.binary = str(binary)
        self.work = Path(work)
        self.verbose = verbose
        self.results = []  # (family, name, outcome, detail)
        self.counter = 0
        # Older binaries (before issue #11) have no --allow-unconverged and keep an unconverged beat anyway.
        help_text = subprocess.run([self.binary, "simulate", "--help"], capture_output=True).stdout.decode(errors="replace")
        self.keep_unconverged = ["--allow-unconverged"] if "--allow-unconverged" in help_text else []

    def tmp(self, tag):
        self.counter += 1
        d = self.work / f"{self.counter:04d}-{re.sub('[^A-Za-z0-9_.-]', '_', tag)[:60]}"
        shutil.rmtree(d, ignore_errors=True)
        d.mkdir(parents=True)
        return d

    def run(self, args, timeout=120, cwd=None):
        started = time.time()
        try:
            p = subprocess.run([self.binary] + [str(a) for a in args], capture_output=True, timeout=timeout, cwd=cwd)
        except subprocess.TimeoutExpired:
            return None, "", f"timeout after {timeout} s", time.time() - started
        return p.returncode, p.stdout.decode(errors="replace"), p.stderr.decode(errors="replace"), time.time() - started

    @staticmethod
    def crash(code, err):
        if code is None:
            return "timeout"
        if code == 101 or "panicked" in err:
            return "panic"
        if code < 0 or "memory allocation" in err or code in (134, 137, 139):
            return "abort"
        return None

    def record(self, family, name, outcome, detail=""):
        self.results.append((family, name, outcome, detail))
        if self.verbose or outcome in BAD or outcome in ("wrongly refused", "mismatch"):
            print(f"  [{family}] {name}: {outcome} {detail[:300]}", file=sys.stderr)

    def expect_error(self, family, name, args, must_mention=None, **kw):
        code, out, err, _ = self.run(args, **kw)
        c = self.crash(code, err)
        if c:
            return self.record(family, name, c, err[-400:])
        if code in (0, 2) and "warning:" in err:
            first = next(l for l in err.splitlines() if "warning:" in l)
            return self.record(family, name, "warned", first[:200])
        if code == 0:
            return self.record(family, name, "silent nonsense", "exit 0: " + out[-300:])
        if not err.strip().startswith("error:") and "error:" not in err:
            return self.record(family, name, "silent nonsense", f"exit {code} without an error message")
        if must_mention and not any(m in err for m in must_mention):
            return self.record(family, name, "clear error", f"(message does not name {must_mention}) {err.strip()[:200]}")
        self.record(family, name, "clear error", err.strip().splitlines()[0][:200] if err.strip() else "")

    def expect_ok(self, family, name, args, check=None, **kw):
        code, out, err, _ = self.run(args, **kw)
        c = self.crash(code, err)
        if c:
            return self.record(family, name, c, err[-400:])
        if code != 0:
            return self.record(family, name, "wrongly refused", err.strip()[:300])
        problem = check(out, err) if check else None
        if problem:
            return self.record(family, name, "silent nonsense", problem)
        self.record(family, name, "accepted")


def plausible_summary(path):
    """Problems of a simulate summary.json, or None."""
    try:
        s = json.loads(Path(path).read_text())
    except Exception as e:  # noqa: BLE001
        return f"summary.json unreadable: {e}"

    def num(v):
        return isinstance(v, (int, float)) and math.isfinite(v)

    ventricle = s.get("driven_by", "ventricle") == "ventricle"
    keys = ["heart_rate_bpm", "cardiac_output_l_min", "stroke_volume_ml", "volume_drift_ml"]
    if ventricle:
        keys.append("ejection_fraction")
    elif any(s.get(k) is not None for k in ["ejection_fraction", "lv_edv_ml", "lv_esv_ml"]):
        return "a ventricle's values reported for a network without one"
    for k in keys:
        if k in s and not num(s[k]):
            return f"{k} = {s[k]}"
    if ventricle and num(s.get("ejection_fraction")) and not (0 < s["ejection_fraction"] <= 1):
        return f"ejection fraction {s['ejection_fraction']}"
    for k in ["lv_edv_ml", "lv_esv_ml"]:
        if num(s.get(k)) and s[k] < 0:
            return f"{k} = {s[k]}"
    for name, site in s.get("sites", {}).items():
        for k, v in site.items():
            if not num(v):
                return f"site {name} {k} = {v}"
        if not (-50 <= site["diastolic_mmhg"] <= site["systolic_mmhg"] <= 400):
            return f"site {name} pressures {site['systolic_mmhg']}/{site['diastolic_mmhg']}"
    if num(s.get("volume_drift_ml")) and num(s.get("blood_volume_ml")):
        if abs(s["volume_drift_ml"]) > 0.5 + 1e-4 * abs(s["blood_volume_ml"]):
            return f"volume drift {s['volume_drift_ml']} ml"
    return None


# ---------------------------------------------------------------------------------------------------------------
# Network descriptions


def numeric_fields(text):
    """(line index, table, occurrence, key) of every `key = number` line of a description."""
    out, table, counts = [], "", {}
    for i, line in enumerate(text.splitlines()):
        h = re.match(r"^\s*(\[\[?[A-Za-z_.]+\]\]?)", line)
        if h:
            table = h.group(1)
            counts[table] = counts.get(table, 0) + 1
            continue
        m = re.match(r"^\s*([A-Za-z_0-9]+)\s*=\s*([-+]?[0-9][0-9_.eE+-]*)\s*(#.*)?$", line)
        if m:
            out.append((i, table, counts.get(table, 0), m.group(1)))
    return out


def replace_line(text, index, new):
    lines = text.splitlines()
    lines[index] = new
    return "\n".join(lines) + "\n"


def network_family(r, values=("0", "-1", "1e30", "1e-30", "nan", "inf")):
    base = Y.read_text()
    fields = numeric_fields(base)
    for i, table, occ, key in fields:
        if occ > 1:
            continue  # one of each table kind
        for v in values:
            name = f"{table}#{occ} {key} = {v}"
            d = r.tmp("net")
            f = d / "net.toml"
            f.write_text(replace_line(base, i, f"{key} = {v}"))
            consistency_case(r, "network", name, f, d)


def consistency_case(r, family, name, f, d, beats=4, slow_ok=False):
    """`network check`, then, if accepted, `simulate` must run and give a plausible summary. `slow_ok`: a valid
    description whose run is legitimately long (a very fine grid): a time-out after validation counts as accepted."""
    code, out, err, _ = r.run(["network", "check", f])
    c = r.crash(code, err)
    if c:
        return r.record(family, name, c, err[-400:])
    if code != 0:
        # `network check` lists its problems on standard output.
        if not (out + err).strip():
            return r.record(family, name, "silent nonsense", f"exit {code} without a message")
        return r.record(family, name, "clear error", (err or out).strip().splitlines()[0][:200])
    o = d / "out"
    code, out, err, _ = r.run(["simulate", "--network", f, "--beats", beats, *r.keep_unconverged, "--out", o], timeout=60 if slow_ok else 300)
    if code is None and slow_ok:
        return r.record(family, name, "accepted", "valid, and its run is long (stopped after 60 s)")
    c = r.crash(code, err)
    if c:
        return r.record(family, name, c, err[-400:])
    if code != 0:
        return r.record(family, name, "mismatch", err.strip()[:300])
    problem = plausible_summary(o / "summary.json")
    if problem:
        return r.record(family, name, "silent nonsense", problem)
    r.record(family, name, "accepted")


def structure_family(r):
    base = Y.read_text()
    std = r.run(["network", "export"])[1]
    cases = []
    # Truncations at several points, and junk.
    for frac in (0.1, 0.33, 0.5, 0.77, 0.95):
        cases.append((f"truncated at {frac:.0%}", base[: int(len(base) * frac)]))
    cases += [
        ("empty file", ""),
        ("binary junk", "\x00\x01\xff\xfe" * 200),
        ("utf-16 text", base.encode("utf-16").decode("latin-1")),
        ("only a comment", "# nothing\n"),
        ("unknown table", base + "\n[mystery]\nx = 1\n"),
        ("unknown field", base.replace("[blood]\n", "[blood]\ncolour = \"red\"\n")),
        ("string for a number", base.replace("density_g_cm3 = 1.04", 'density_g_cm3 = "1.04"')),
        ("array for a number", base.replace("density_g_cm3 = 1.04", "density_g_cm3 = [1.04]")),
        ("negative id", base.replace("id = 1\n", "id = -1\n", 1)),
        ("huge id", base.replace("id = 1\n", "id = 99999999999999999999\n", 1)),
        ("mirrored root", base.replace("id = 1\n", "id = 1\nmirrored = true\n", 1)),
        ("root is a daughter", base.replace("segment = 2\n", "segment = 1\n", 1)),
        ("heart on a leaf", base.replace("[heart]\nsegment = 1", "[heart]\nsegment = 2")),
        ("heart on a missing segment", base.replace("[heart]\nsegment = 1", "[heart]\nsegment = 77")),
        ("no heart, no inlet", re.sub(r"\[heart\][^\[]*", "", base, count=1)),
        ("duplicate heart", base + "\n[heart]\nsegment = 1\n"),
        ("site on a missing segment", base.replace("[[site]]\nname = \"root\"\nsegment = 1", "[[site]]\nname = \"root\"\nsegment = 55")),
        ("site fraction 2", re.sub(r"fraction = 0\.0", "fraction = 2.0", base, count=1)),
        ("site fraction -0.5", re.sub(r"fraction = 0\.0", "fraction = -0.5", base, count=1)),
        ("duplicate site", base + '\n[[site]]\nname = "root"\nsegment = 1\nfraction = 0.5\n'),
        ("empty site name", base.replace('name = "root"', 'name = ""')),
        ("no segments", re.sub(r"\[\[segment\]\][^\[]*", "", base)),
        ("terminal on the root", base + "\n[[terminal]]\nsegment = 1\ntime_constant_s = 0.35\n"),
        ("two terminals on a leaf", base + "\n[[terminal]]\nsegment = 2\ntime_constant_s = 0.35\n"),
        ("both inlet and heart", base + '\n[inlet]\nkind = "flow"\nsegment = 1\nperiod_s = 0.8\ntime_s = [0.0, 0.4]\nflow_ml_s = [0.0, 100.0]\n'),
    ]
    # The standard case: a mirrored aortic root, a daughter mirrored twice, entry lengths longer than segments.
    cases += [
        ("standard case, mirrored root", std.replace("[[segment]]\nid = 1\n", "[[segment]]\nid = 1\nmirrored = true\n", 1)),
        ("standard case, huge entry length", re.sub(r"parent_entry_length_cm = [0-9.]+", "parent_entry_length_cm = 500.0", std, count=1)),
        ("standard case, huge daughter entry", re.sub(r"entry_length_cm = [0-9.]+", "entry_length_cm = 300.0", std, count=1)),
        ("standard case, zero-length segment", re.sub(r"length_cm = [0-9.]+", "length_cm = 0.0", std, count=1)),
        ("standard case, length 1e30", re.sub(r"length_cm = [0-9.]+", "length_cm = 1e30", std, count=1)),
        ("standard case, area 1e-12", re.sub(r"proximal_area_cm2 = [0-9.]+", "proximal_area_cm2 = 1e-12", std, count=1)),
        ("standard case, sinus compliance 1e9", re.sub(r"sinus_compliance_ml_mmhg = [0-9.]+", "sinus_compliance_ml_mmhg = 1e9", std)),
        ("standard case, heart rate 1000", re.sub(r"heart_rate_bpm = [0-9.]+", "heart_rate_bpm = 1000.0", std)),
        ("standard case, systolic fraction 1", re.sub(r"systolic_fraction = [0-9.]+", "systolic_fraction = 1.0", std)),
        ("standard case, venous pressure 300", re.sub(r"initial_venous_pressure_mmhg = [0-9.]+", "initial_venous_pressure_mmhg = 300.0", std)),
        ("standard case, venous reference above the reference pressure", re.sub(r"venous_pressure_mmhg = 8.0", "venous_pressure_mmhg = 150.0", std, count=1)),
        ("standard case, steep pressure slope", re.sub(r"wave_speed_pressure_slope_per_mmhg = [0-9.]+", "wave_speed_pressure_slope_per_mmhg = -0.05", std)),
        ("standard case, contraction 1e-9", re.sub(r"contraction = [0-9.]+", "contraction = 1e-9", std, count=1)),
    ]
    for name, text in cases:
        d = r.tmp("structure")
        f = d / "net.toml"
        f.write_text(text, errors="surrogateescape") if isinstance(text, str) else f.write_bytes(text)
        consistency_case(r, "structure", name, f, d)


def grid_family(r):
    base = Y.read_text()
    std = r.run(["network", "export"])[1]
    for v in ["1e-5", "1e-3", "0.01", "1e-300", "0", "-1", "1e30", "nan"]:
        d = r.tmp("grid")
        f = d / "net.toml"
        f.write_text(re.sub(r"target_dx_cm = [0-9.]+", f"target_dx_cm = {v}", std))
        consistency_case(r, "grid", f"standard case target_dx_cm = {v}", f, d, beats=1, slow_ok=v in ("1e-3", "0.01"))
    for v in ["100000000", "1000000", "2", "1", "0", "-3", "18446744073709551616"]:
        d = r.tmp("grid")
        f = d / "net.toml"
        f.write_text(re.sub(r"min_nodes = [0-9]+", f"min_nodes = {v}", base))
        consistency_case(r, "grid", f"y min_nodes = {v}", f, d)
    for v in ["1000000000000", "100000000", "0", "1", "-5"]:
        d = r.tmp("grid")
        f = d / "net.toml"
        f.write_text(base.replace("[[segment]]\nid = 1\n", f"[[segment]]\nid = 1\ngrid_intervals = {v}\n", 1))
        consistency_case(r, "grid", f"y grid_intervals = {v}", f, d)


# ---------------------------------------------------------------------------------------------------------------
# openBF


def openbf_family(r, data):
    cca = data / "boileau2015_common_carotid" / "openbf_cca.yaml"
    if not cca.exists():
        print(f"(openbf family skipped: {cca} missing)", file=sys.stderr)
        return
    base = cca.read_text()
    inlet = (cca.parent / "cca_inlet.dat").read_text()
    mutations = [
        ("M huge", base.replace("  L: 126.0e-3", "  L: 126.0e-3\n    M: 1000000000000")),
        ("M zero", base.replace("  L: 126.0e-3", "  L: 126.0e-3\n    M: 0")),
        ("M negative", base.replace("  L: 126.0e-3", "  L: 126.0e-3\n    M: -4")),
        ("M 1e8", base.replace("  L: 126.0e-3", "  L: 126.0e-3\n    M: 100000000")),
    ]
    for key in ["L", "E", "R0", "h0", "R1", "R2", "Cc", "rho", "mu", "Ccfl", "cycles", "gamma_profile"]:
        for v in ["0", "-1.0", "1.0e30", "1.0e-30", ".nan", ".inf"]:
            text, n = re.subn(rf"(\b{key}:\s*)[-0-9.eE+]+", rf"\g<1>{v}", base, count=1)
            if n:
                mutations.append((f"{key} = {v}", text))
    mutations += [
        ("truncated", base[: len(base) // 2]),
        ("tabs", base.replace("  ", "\t")),
        ("no network", base.split("network:")[0]),
        ("unknown key", base.replace("  L: 126.0e-3", "  L: 126.0e-3\n    colour: red")),
        ("string E", base.replace("E: 700.0e3", "E: soft")),
        ("binary", "\x00\xff" * 100),
    ]
    for name, text in mutations:
        d = r.tmp("openbf")
        (d / "cca_inlet.dat").write_text(inlet)
        f = d / "openbf_cca.yaml"
        f.write_text(text)
        out = d / "net.toml"
        code, o, err, _ = r.run(["import", "openbf", f, "--out", out], timeout=60)
        c = r.crash(code, err)
        if c:
            r.record("openbf", name, c, err[-300:])
        elif code != 0:
            r.record("openbf", name, "clear error", err.strip()[:200])
        else:
            consistency_case(r, "openbf", name + " (imported)", out, d, beats=3)
    for name, text in [
        ("inlet empty", ""),
        ("inlet one row", inlet.splitlines()[0] + "\n"),
        ("inlet NaN", inlet.replace(inlet.split()[1], "nan", 1)),
        ("inlet junk", "hello world\n"),
        ("inlet decreasing time", "\n".join(reversed(inlet.splitlines())) + "\n"),
        ("inlet huge flow", "\n".join(f"{l.split()[0]} 1e10" for l in inlet.splitlines() if l.strip()) + "\n"),
    ]:
        d = r.tmp("openbf-inlet")
        (d / "cca_inlet.dat").write_text(text)
        f = d / "openbf_cca.yaml"
        f.write_text(base)
        out = d / "net.toml"
        code, o, err, _ = r.run(["import", "openbf", f, "--out", out], timeout=60)
        c = r.crash(code, err)
        if c:
            r.record("openbf", name, c, err[-300:])
        elif code != 0:
            r.record("openbf", name, "clear error", err.strip()[:200])
        else:
            consistency_case(r, "openbf", name + " (imported)", out, d, beats=3)


# ---------------------------------------------------------------------------------------------------------------
# Waveforms


def pulse(t, hr=72.0, map_=93.0, pp=40.0):
    """A plausible pressure pulse (mmHg) at times t (s): fast upstroke, a notch, diastolic decay."""
    period = 60.0 / hr
    out = []
    for x in t:
        ph = (x % period) / period
        if ph < 0.15:
            v = math.sin(ph / 0.15 * math.pi / 2)
        elif ph < 0.35:
            v = 1.0 - 0.6 * (ph - 0.15) / 0.2
        elif ph < 0.4:
            v = 0.4 + 0.1 * math.sin((ph - 0.35) / 0.05 * math.pi)
        else:
            v = 0.4 * math.exp(-(ph - 0.4) * 4)
        out.append(map_ - pp / 3 + pp * (v - 0.33))
    return out


def csv_text(t, p, header="time_s,pressure_mmhg"):
    return header + "\n" + "".join(f"{a:.6f},{b:.5f}\n" for a, b in zip(t, p))


def waveform_family(r, library):
    import random

    rng = random.Random(11)
    n = 5000
    t = [i * 0.001 for i in range(n)]
    p = pulse(t)
    cases = [
        ("valid pulse", csv_text(t, p), "ok"),
        ("time in ms", csv_text([x * 1000 for x in t], p), "error"),
        ("pressure in kPa", csv_text(t, [x * 0.133322 for x in p]), "error"),
        ("pressure in Pa", csv_text(t, [x * 133.322 for x in p]), "error"),
        ("negative pulse -200 mmHg", csv_text(t, [x - 300 for x in p]), "error"),
        ("pure noise", csv_text(t, [rng.gauss(90, 20) for _ in t]), "error"),
        ("constant", csv_text(t, [90.0] * n), "error"),
        ("empty", "", "error"),
        ("header only", "time_s,pressure_mmhg\n", "error"),
        ("one row", "time_s,pressure_mmhg\n0,90\n", "error"),
        ("two beats short", csv_text(t[:200], p[:200]), "error"),
        ("text cells", "time_s,pressure_mmhg\n" + "a,b\n" * 100, "error"),
        ("NaN cells", csv_text(t, [float("nan") if i % 7 == 0 else x for i, x in enumerate(p)]), "error"),
        ("inf cells", csv_text(t, [float("inf") if i == 100 else x for i, x in enumerate(p)]), "error"),
        ("time decreasing", csv_text(list(reversed(t)), p), "error"),
        ("time duplicated", csv_text([x if i % 2 else t[max(i - 1, 0)] for i, x in enumerate(t)], p), "error"),
        ("time jumps", csv_text([x + (5.0 if i > 2500 else 0) for i, x in enumerate(t)], p), "error"),
        ("ragged rows", "time_s,pressure_mmhg\n" + "".join(f"{a},{b}{',1' if i % 3 == 0 else ''}\n" for i, (a, b) in enumerate(zip(t, p))), "any"),
        ("BOM", "\ufeff" + csv_text(t, p), "any"),
        ("binary junk", "\x00\xff\xfe" * 500, "error"),
        ("huge values", csv_text(t, [1e300] * n), "error"),
        ("semicolons", csv_text(t, p).replace(",", ";"), "error"),
        ("hr 250 bpm", csv_text(t, pulse(t, hr=250)), "any"),
        ("hr 20 bpm", csv_text(t, pulse(t, hr=20)), "any"),
        ("unstable beats", csv_text(t, [x if (i // 700) % 2 else pulse([i * 0.0004])[0] for i, x in enumerate(p)]), "error"),
        ("sampled at 10 Hz", csv_text(t[::100], p[::100]), "error"),
        ("1 MHz, 0.05 s", csv_text([i * 1e-6 for i in range(50000)], [90.0 + math.sin(i * 1e-4) for i in range(50000)]), "error"),
        ("no time column", "pressure_mmhg\n" + "".join(f"{x}\n" for x in p), "error"),
    ]
    for name, text, expect in cases:
        d = r.tmp("wave")
        f = d / "wave.csv"
        f.write_text(text, errors="surrogateescape")
        argsets = [
            ("features", ["analyze", "features", f, "--column", "pressure_mmhg"]),
            ("impedance", ["analyze", "impedance", f, "--pressure", "pressure_mmhg", "--flow", "pressure_mmhg", "--out", d / "imp"]),
        ]
        if library:
            argsets.append(("estimate", ["estimate", "--library", library, "--waveform", f, "--column", "pressure_mmhg"]))
        for what, args in argsets:
            label = f"{name} ({what})"
            if expect == "error" or (what == "estimate" and expect != "ok"):
                r.expect_error("waveform", label, args)
            elif expect == "ok" and what != "impedance":
                r.expect_ok("waveform", label, args)
            else:
                code, out, err, _ = r.run(args)
                c = r.crash(code, err)
                if c:
                    r.record("waveform", label, c, err[-300:])
                else:
                    r.record("waveform", label, "clear error" if code else "accepted", err.strip()[:200])


# ---------------------------------------------------------------------------------------------------------------
# --set extremes


def set_family(r):
    code, out, err, _ = r.run(["simulate", "--list-params"])
    names = [l.split()[0] for l in out.splitlines()[1:] if l.strip() and not l.startswith(" ")]
    names = [n for n in names if re.match(r"^[a-z_0-9]+$", n)]
    for n in names:
        for v in ["nan", "inf", "-inf", "1e308", "-1e308", "abc", ""]:
            r.expect_error("set", f"{n}={v}", ["simulate", "--network", Y, "--set", f"{n}={v}", "--beats", "1", *r.keep_unconverged])
        # A denormal: numerically zero, which some parameters (a pressure, a dead volume) may legitimately be.
        d = r.tmp("set")
        args = ["simulate", "--network", Y, "--set", f"{n}=1e-320", "--beats", "2", *r.keep_unconverged, "--out", d / "o"]
        code, out, err, _ = r.run(args)
        c = r.crash(code, err)
        if c:
            r.record("set", f"{n}=1e-320", c, err[-300:])
        elif code != 0:
            r.record("set", f"{n}=1e-320", "clear error", err.strip()[:200])
        else:
            problem = plausible_summary(d / "o" / "summary.json")
            r.record("set", f"{n}=1e-320", "silent nonsense" if problem else "accepted", problem or "")
    for arg in ["=1", "hr", "hr==3", "hr=72=3", "HR=72"]:
        r.expect_error("set", f"'{arg}'", ["simulate", "--network", Y, "--set", arg, "--beats", "1"])
    for flag, v in [("--cfl", "0"), ("--cfl", "2"), ("--cfl", "nan"), ("--tolerance", "0"), ("--tolerance", "-1"), ("--beats", "0"),
                    ("--window", "0"), ("--stride", "0"), ("--set-point", "1000")]:
        extra = ["--baroreflex"] if flag == "--set-point" else []
        r.expect_error("set", f"{flag} {v}", ["simulate", "--network", Y, flag, v] + extra)
    for args in [["lumped", "--step-ms", "0"], ["lumped", "--duration", "-1", "--baroreflex"], ["lumped", "--reduced-edv", "1"],
                 ["lumped", "--reduced-edv", "1e9"], ["lumped", "--set", "hr=1e9"], ["space", "--grid", "0"], ["space", "--grid", "1000"],
                 ["space", "--map-range", "90,50"], ["space", "--axis", "hr_bpm=-5,10"], ["benchmark", "run", Y],
                 ["analyze", "pwv", Y, "--from", "a", "--to", "b", "--distance-cm", "-3"]]:
        r.expect_error("set", " ".join(str(a) for a in args), args, timeout=120)


# ---------------------------------------------------------------------------------------------------------------
# Outputs


def output_family(r):
    # --out into a file: refused before the run, the file kept.
    d = r.tmp("out-file")
    f = d / "file"
    f.write_text("keep")
    code, out, err, wall = r.run(["simulate", "--out", f])
    if r.crash(code, err):
        r.record("output", "simulate --out FILE", r.crash(code, err))
    elif code == 0 or f.read_text() != "keep":
        r.record("output", "simulate --out FILE", "data lost", "the file was replaced")
    elif "steady state" in out:
        r.record("output", "simulate --out FILE", "clear error", f"(only after the run) {err.strip()[:100]}")
    else:
        r.record("output", "simulate --out FILE", "clear error", err.strip()[:120])
    # A failed run keeps the previous outputs.
    for cmd in (["simulate", "--network", ROOT / "tests/networks/diverging.toml", "--plot"], ["simulate", "--network", Y, "--beats", "2", "--plot"]):
        d = r.tmp("keep")
        (d / "summary.json").write_text("old")
        (d / "waveforms.csv").write_text("old")
        code, out, err, _ = r.run(cmd + ["--out", d])
        c = r.crash(code, err)
        name = "failed run keeps old outputs: " + " ".join(str(x) for x in cmd[1:])
        if c:
            r.record("output", name, c)
        elif code == 0:
            r.record("output", name, "silent nonsense", "exit 0")
        elif (d / "summary.json").read_text() != "old" or (d / "waveforms.csv").read_text() != "old" or any(p.name.startswith(".") for p in d.iterdir()):
            r.record("output", name, "data lost", "old outputs replaced or partial files left")
        else:
            r.record("output", name, "clear error", err.strip()[:120])
    # A comma (and quotes) in a site name must not break the CSV header.
    d = r.tmp("comma")
    f = d / "net.toml"
    f.write_text(Y.read_text().replace('name = "root"', 'name = "root, \\"x\\""', 1))
    code, out, err, _ = r.run(["simulate", "--network", f, "--out", d / "o"])
    if r.crash(code, err):
        r.record("output", "site name with a comma", r.crash(code, err))
    elif code == 0:
        lines = [l for l in (d / "o" / "waveforms.csv").read_text().splitlines() if not l.startswith("#")]
        ok = len(lines[0].split(",")) == len(lines[1].split(","))
        r.record("output", "site name with a comma", "accepted" if ok else "data lost", "" if ok else lines[0][:120])
    else:
        r.record("output", "site name with a comma", "clear error", err.strip()[:120])
    # Two sites whose names differ only by punctuation.
    d = r.tmp("collide")
    f = d / "net.toml"
    f.write_text(Y.read_text() + '\n[[site]]\nname = "ro ot"\nsegment = 2\nfraction = 0.5\n[[site]]\nname = "ro,ot"\nsegment = 3\nfraction = 0.5\n')
    r.expect_error("output", "site names colliding as columns", ["simulate", "--network", f, "--out", d / "o"])
    # analyze outputs never overwrite without --force.
    d = r.tmp("analyze")
    code, out, err, _ = r.run(["simulate", "--network", Y, "--out", d])
    wf = d / "waveforms.csv"
    if code == 0:
        first = r.run(["analyze", "impedance", wf, "--site", "root"], cwd=d)
        produced = sorted(p.name for p in d.iterdir() if "impedance" in p.name)
        if not produced:
            r.record("output", "analyze impedance writes beside its input", "data lost", f"nothing beside the input: {first[2][:100]}")
        else:
            target = d / produced[0]
            target.write_text("precious")
            code, out, err, _ = r.run(["analyze", "impedance", wf, "--site", "root"], cwd=d)
            if r.crash(code, err):
                r.record("output", "analyze impedance twice", r.crash(code, err))
            elif target.read_text() != "precious":
                r.record("output", "analyze impedance twice", "data lost", "an existing output was overwritten without --force")
            else:
                r.record("output", "analyze impedance twice", "clear error" if code else "accepted", err.strip()[:120])
            code, out, err, _ = r.run(["analyze", "impedance", wf, "--site", "root", "--force"], cwd=d)
            r.record("output", "analyze impedance --force", "accepted" if code == 0 and target.read_text() != "precious" else "wrongly refused", err.strip()[:120])
    # A manifest in every output folder.
    d = r.tmp("manifest")
    code, out, err, _ = r.run(["simulate", "--network", Y, "--out", d])
    try:
        m = json.loads((d / "manifest.json").read_text())
        ok = "waveforms.csv" in m["files"] and len(m["files"]["waveforms.csv"]["sha256"]) == 64
    except Exception:  # noqa: BLE001
        ok = False
    r.record("output", "simulate writes a manifest", "accepted" if ok else "data lost", "" if ok else "no usable manifest.json")
    # import --out into a folder that does not exist / onto a directory.
    d = r.tmp("import-out")
    r.expect_error("output", "import --out onto a folder", ["import", "openbf", ROOT / "tests/openbf/missing.yaml", "--out", d])


# ---------------------------------------------------------------------------------------------------------------
# Libraries


FAST = ["--friction", "poiseuille", "--wall", "elastic"]


def build_small_library(r, d):
    args = ["library", "build", "--out", d, "--grid", "3", "--tolerance", "0.02", "--threads", "2"] + FAST
    code, out, err, _ = r.run(args, timeout=900)
    return code == 0, args


def library_family(r, lib):
    # Resume with an edited network of the same name: refused.
    d = r.tmp("lib-edit")
    base = ["library", "build", "--out", d / "lib", "--grid", "3", "--tolerance", "0.02", "--limit", "1"] + FAST
    code, out, err, _ = r.run(base, timeout=300)
    std = r.run(["network", "export"])[1]
    edited = d / "edited.toml"
    edited.write_text(re.sub(r"heart_rate_bpm = [0-9.]+", "heart_rate_bpm = 73.0", re.sub(r"e_min_mmhg_ml = 0.1", "e_min_mmhg_ml = 0.11", std, count=1)))
    r.expect_error("library", "resume with an edited network of the same name", base + ["--network", edited], timeout=300)
    comment_only = d / "comment.toml"
    comment_only.write_text("# a comment added\n" + std)
    code, out, err, _ = r.run(base + ["--network", comment_only], timeout=300)
    r.record("library", "resume with a comment-only edit", "accepted" if code == 0 else ("clear error" if code in (1, 2, 3) and not r.crash(code, err) else (r.crash(code, err) or "clear error")), err.strip()[:150])
    # A truncated run file is re-run.
    runs = sorted((d / "lib" / "runs").glob("point-*.json"))
    if runs:
        text = runs[0].read_text()
        runs[0].write_text(text[: len(text) // 2])
        code, out, err, _ = r.run(base, timeout=300)
        c = r.crash(code, err)
        if c:
            r.record("library", "truncated run file on resume", c, err[-200:])
        elif code != 0:
            r.record("library", "truncated run file on resume", "clear error", "(hard stop) " + err.strip()[:150])
        else:
            try:
                json.loads(runs[0].read_text())
                r.record("library", "truncated run file on resume", "accepted", "re-run")
            except Exception:  # noqa: BLE001
                r.record("library", "truncated run file on resume", "data lost", "left truncated")
    # A corrupt header.
    d2 = r.tmp("lib-header")
    (d2 / "runs").mkdir()
    (d2 / "library.json").write_text("{ not json")
    r.expect_error("library", "corrupt header: show", ["library", "show", d2])
    r.expect_error("library", "corrupt header: build", ["library", "build", "--out", d2, "--grid", "3", "--limit", "1"] + FAST)
    if (d2 / "library.json").read_text() != "{ not json":
        r.record("library", "corrupt header kept for the user", "data lost", "overwritten")
    # Two builds into one folder.
    d3 = r.tmp("lib-lock")
    args = ["library", "build", "--out", d3, "--grid", "3", "--tolerance", "0.02", "--limit", "4", "--threads", "1"] + FAST
    p1 = subprocess.Popen([r.binary] + [str(a) for a in args], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    time.sleep(1.5)
    code, out, err, _ = r.run(args, timeout=300)
    p1.wait(timeout=600)
    if r.crash(code, err):
        r.record("library", "two builds into one folder", r.crash(code, err))
    elif code == 0:
        r.record("library", "two builds into one folder", "data lost", "the second build ran alongside the first")
    else:
        r.record("library", "two builds into one folder", "clear error", err.strip()[:150])
    # Estimation guards.
    if lib:
        r.expect_error("library", "estimate on an empty folder", ["estimate", "--library", d2.parent / "nothing", "--waveform", Y])
        half = r.tmp("lib-half")
        shutil.copytree(lib, half / "lib")
        for k, f in enumerate(sorted((half / "lib" / "runs").glob("point-*.json"))):
            if k % 2 == 0:
                f.unlink()
        sim = r.tmp("lib-sim")
        code, out, err, _ = r.run(["simulate", "--reduced", "--set", "edv=100", "--set", "cvp=5", "--out", sim] + FAST)
        if code == 0:
            r.expect_error("library", "estimate --strict on a half-built library", ["estimate", "--library", half / "lib", "--waveform", sim / "waveforms.csv", "--strict"])
            code, out, err, _ = r.run(["estimate", "--library", half / "lib", "--waveform", sim / "waveforms.csv"])
            warned = "incomplete" in err.lower() or "missing" in err.lower()
            r.record("library", "estimate on a half-built library warns", "clear error" if warned or code else "silent nonsense", err.strip()[:150])
            code, out, err, _ = r.run(["estimate", "--library", lib, "--waveform", sim / "waveforms.csv", "--network", ROOT / "tests/networks/y-bifurcation.toml"])
            if "unexpected argument" not in err:
                r.record("library", "estimate with another network", "clear error" if code else "silent nonsense", err.strip()[:150])


# ---------------------------------------------------------------------------------------------------------------


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", default=str(ROOT / "target" / "release" / "sphygmo"))
    ap.add_argument("--data", default=str(ROOT.parent / "shared" / "benchmarks"))
    ap.add_argument("--work", default=None)
    ap.add_argument("--family", action="append")
    ap.add_argument("--json")
    ap.add_argument("--verbose", action="store_true")
    a = ap.parse_args()
    work = Path(a.work) if a.work else Path(tempfile.mkdtemp(prefix="sphygmo-hostile-"))
    r = Runner(a.bin, work, a.verbose)
    fams = a.family or ["network", "structure", "grid", "openbf", "waveform", "set", "output", "library"]
    started = time.time()
    lib = None
    if "waveform" in fams or "library" in fams:
        d = work / "library"
        ok, _ = build_small_library(r, d)
        lib = d if ok else None
        if not ok:
            print("(could not build the small library: estimate cases skipped)", file=sys.stderr)
    for fam in fams:
        t0 = time.time()
        {
            "network": lambda: network_family(r),
            "structure": lambda: structure_family(r),
            "grid": lambda: grid_family(r),
            "openbf": lambda: openbf_family(r, Path(a.data)),
            "waveform": lambda: waveform_family(r, lib),
            "set": lambda: set_family(r),
            "output": lambda: output_family(r),
            "library": lambda: library_family(r, lib),
        }[fam]()
        print(f"({fam}: {time.time() - t0:.0f} s)", file=sys.stderr)
    # The table.
    print(f"| family | inputs | {' | '.join(OUTCOMES)} |")
    print("|---|---:|" + "---:|" * len(OUTCOMES))
    total = {o: 0 for o in OUTCOMES}
    for fam in fams:
        rows = [x for x in r.results if x[0] == fam]
        counts = {o: sum(1 for x in rows if x[2] == o) for o in OUTCOMES}
        for o in OUTCOMES:
            total[o] += counts[o]
        print(f"| {fam} | {len(rows)} | " + " | ".join(str(counts[o]) for o in OUTCOMES) + " |")
    print(f"| all | {len(r.results)} | " + " | ".join(str(total[o]) for o in OUTCOMES) + " |")
    print(f"({time.time() - started:.0f} s; work folder {work})")
    if a.json:
        Path(a.json).write_text(json.dumps([dict(family=f, name=n, outcome=o, detail=d) for f, n, o, d in r.results], indent=1))
    return 1 if any(total[o] for o in BAD) else 0


if __name__ == "__main__":
    sys.exit(main())
