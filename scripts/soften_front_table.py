#!/usr/bin/env python3
"""The soften-front study's comparison (issue 16): one row per run, from each run's
dem-analyze summary.json, the variants of out/studies/soften-front/NAME/points/*/ beside the
baseline (scene 3's own ensemble, the points of BASELINE/points/), and per variant the median and min-max.

  soften_front_table.py --study out/studies/soften-front --baseline out/paper/3-sandstone-soften \
                        --md fronts.md --csv fronts.csv [--overlay DIR [--sample s1]]

--overlay DIR also draws, for one sample, every variant's curves on common axes (gnuplot, if
installed): DIR/overlay_stress_strain.{png,svg} (axial stress against strain) and
DIR/overlay_fronts.{png,svg} (the mean crush height of the lower and the upper front against
strain), with the curves they are drawn from in DIR/data/.
"""
import argparse
import csv
import json
import re
import shutil
import statistics
import subprocess
from pathlib import Path

# (column, unit, path in summary.json, scale)
QUANTITIES = [
    ("first crush stress", "MPa", "first_crush.stress_zz_Pa", 1e-6),
    ("peak stress", "MPa", "peak.stress_zz_Pa", 1e-6),
    ("peak strain", "-", "peak.strain", 1),
    ("crushes", "-", "counts.crushes", 1),
    ("bond breaks before peak", "-", "counts.bond_breaks_before_peak", 1),
    ("largest drop", "MPa", "largest_drop_Pa", 1e-6),
    ("one front dz/dstrain", "m", "front.dz_dstrain_m", 1),
    ("one front r2", "-", "front.r2", 1),
    ("lower front dz/dstrain", "m", "front_lower.dz_dstrain_m", 1),
    ("lower front r2", "-", "front_lower.r2", 1),
    ("upper front away from platen dz/dstrain", "m", "front_upper.away_from_platen_dz_dstrain_m", 1),
    ("upper front r2", "-", "front_upper.r2", 1),
    ("lower front / platen speed", "-", "front_lower.away_from_platen_ratio_to_platen_speed", 1),
    ("Olsson Eq. 3 / platen speed", "-", "front.olsson_eq3_ratio", 1),
    ("band width", "D", "band.width_mean_diameters", 1),
    ("share of crushes in the band", "-", "band.share_inside", 1),
]


def lookup(summary, path):
    if path == "largest_drop_Pa":
        drops = summary.get("stress_drops") or []
        return max((d.get("drop_Pa", 0) for d in drops), default=None)
    node = summary
    for key in path.split("."):
        if not isinstance(node, dict) or key not in node:
            return None
        node = node[key]
    return node if isinstance(node, (int, float)) and not isinstance(node, bool) else None


def sample_of(scene_text):
    m = re.search(r"pluviated-s(\d+)\.txt", scene_text)
    return f"s{m.group(1)}" if m else "?"


def runs(study, baseline):
    """(variant, sample, summary, analysis folder) for every analysed run."""
    for d in sorted((Path(baseline) / "points").glob("p*")):  # scripts/reproduce's sweep of scene 3
        s = d / "analysis" / "summary.json"
        if s.exists():
            yield "baseline (scene 3)", sample_of((d / "scene.toml").read_text()), json.loads(s.read_text()), s.parent
    for variant in sorted(p for p in Path(study).iterdir() if (p / "points").is_dir()):
        for point in sorted((variant / "points").iterdir()):
            s = variant / "analysis" / "points" / point.name / "summary.json"  # dem-analyze --sweep's
            if s.exists():
                scene = (point / "scene.toml").read_text() if (point / "scene.toml").exists() else ""
                yield variant.name, sample_of(scene), json.loads(s.read_text()), s.parent


def read_columns(path, x, y, scale=1.0, every=1):
    """(x, y * scale) pairs of a dem-analyze CSV, every `every`-th row."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return [(r[x], float(r[y]) * scale) for r in rows[::every]]


def draw_overlay(out, sample, runs_of_sample):
    """The variants' stress-strain curves and front heights for one sample, on common axes."""
    data = Path(out) / "data"
    data.mkdir(parents=True, exist_ok=True)
    stress, fronts = [], []
    for variant, folder in runs_of_sample:
        name = re.sub(r"[^A-Za-z0-9]+", "-", variant).strip("-")
        # Macro rows come every 200 steps; every 4th is finer than a line width.
        pairs = read_columns(folder / "stress_strain.csv", "strain", "stress_zz_Pa", 1e-6, every=4)
        (data / f"{name}_stress.csv").write_text("".join(f"{a},{b:.6g}\n" for a, b in pairs))
        stress.append((variant, f"data/{name}_stress.csv"))
        for side in ("lower", "upper"):
            src = folder / f"crush_mean_height_{side}.csv"
            if src.exists():
                pairs = read_columns(src, "strain_mid", "mean_z_m", 1e3)
                (data / f"{name}_{side}.csv").write_text("".join(f"{a},{b:.6g}\n" for a, b in pairs))
                fronts.append((f"{variant}, {side}", f"data/{name}_{side}.csv", side, len(stress)))
    lower = [p for p in (Path(out) / f for _, f, side, _ in fronts if side == "lower")]
    z0 = float(lower[0].read_text().split("\n")[0].split(",")[1]) if lower else 10.0
    title = f"scene 3 with one thing changed, sample {sample}"
    gp = ["set datafile separator ','", "set key outside right", "set grid",
          f"set title '{title}' noenhanced"]
    for term, ext in (("pngcairo size 1100,600", "png"), ("svg size 1100,600", "svg")):
        gp += [f"set terminal {term}", f"set output 'overlay_stress_strain.{ext}'",
               "set xlabel 'axial strain'", "set ylabel 'axial stress [MPa]'",
               "plot " + ", ".join(f"'{f}' using 1:2 with lines lw 1.5 lc {i + 1} title '{v}' noenhanced"
                                   for i, (v, f) in enumerate(stress)),
               f"set output 'overlay_fronts.{ext}'",
               "set ylabel 'mean height of the crushes in the front [mm]'",
               # One colour a variant (as in the stress figure); the upper front dashed.
               "plot " + ", ".join(f"'{f}' using 1:2 with linespoints pt {6 if side == 'lower' else 4} ps 0.5 "
                                   f"lc {i} {'dt 1' if side == 'lower' else 'dt 2'} title '{t}' noenhanced"
                                   for t, f, side, i in fronts)
               # The paper's front (Fig. 7: dz/dstrain about 0.8 m), from where ours start.
               + f", [0.05:0.15] {z0:.3g} + 800 * (x - 0.05) lc rgb 'black' lw 2 "
                 "title 'the paper: 0.8 m per unit strain'"]
    (Path(out) / "overlay.gp").write_text("\n".join(gp) + "\n")
    if shutil.which("gnuplot"):
        subprocess.run(["gnuplot", "overlay.gp"], cwd=out, check=True)


def fmt(v):
    if v is None:
        return "—"
    if abs(v) >= 100:
        return f"{v:.0f}"
    return f"{v:.3g}"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--study", required=True)
    ap.add_argument("--baseline", required=True)
    ap.add_argument("--md", required=True)
    ap.add_argument("--csv", required=True)
    ap.add_argument("--overlay", help="folder for the overlay figures of one sample")
    ap.add_argument("--sample", default="s1", help="the sample the overlay draws (default s1)")
    a = ap.parse_args()

    rows, overlay = [], []
    for variant, sample, summary, folder in runs(a.study, a.baseline):
        status = summary.get("run", {}).get("status", "?")
        values = [lookup(summary, path) for _, _, path, _ in QUANTITIES]
        values = [None if v is None else v * scale for v, (_, _, _, scale) in zip(values, QUANTITIES)]
        rows.append((variant, sample, status, values))
        if sample == a.sample and status == "completed":
            overlay.append((variant, folder))
    if a.overlay:
        draw_overlay(a.overlay, a.sample, overlay)

    with open(a.csv, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["variant", "sample", "status", "quantity", "unit", "value"])
        for variant, sample, status, values in rows:
            for (name, unit, _, _), v in zip(QUANTITIES, values):
                w.writerow([variant, sample, status, name, unit, "" if v is None else repr(v)])

    variants = list(dict.fromkeys(r[0] for r in rows))
    out = ["# The soften front: scene 3 with one thing changed (issue 16)", "",
           "Written by `scripts/soften-front-study` from each run's `dem-analyze` summary. Per variant: the median and, "
           "in brackets, the min-max over its samples (completed runs only; a run still going or stopped early is "
           "listed in the run table below but not counted). Every value per run: `fronts.csv`.", ""]
    out.append("| quantity | unit | " + " | ".join(variants) + " |")
    out.append("|---|---|" + "---|" * len(variants))
    for q, (name, unit, _, _) in enumerate(QUANTITIES):
        cells = []
        for v in variants:
            xs = [r[3][q] for r in rows if r[0] == v and r[2] == "completed" and r[3][q] is not None]
            if not xs:
                cells.append("—")
            elif len(xs) == 1:
                cells.append(fmt(xs[0]) + " (1 run)")
            else:
                cells.append(f"{fmt(statistics.median(xs))} ({fmt(min(xs))}-{fmt(max(xs))})")
        out.append(f"| {name} | {unit} | " + " | ".join(cells) + " |")
    out += ["", "| variant | sample | status |", "|---|---|---|"]
    out += [f"| {v} | {s} | {st} |" for v, s, st, _ in rows]
    Path(a.md).write_text("\n".join(out) + "\n")


if __name__ == "__main__":
    main()
