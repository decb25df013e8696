#!/usr/bin/env python3
"""The soften-front study's comparison (issue 16): one row per run, from each run's
dem-analyze summary.json, the variants of out/studies/soften-front/NAME/points/*/ beside the
baseline (scene 3's own ensemble, BASELINE/sN/), and per variant the median and min-max.

  soften_front_table.py --study out/studies/soften-front --baseline out/paper/3-sandstone-soften \
                        --md fronts.md --csv fronts.csv
"""
import argparse
import csv
import json
import re
import statistics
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
    """(variant, sample, summary) for every analysed run."""
    for d in sorted(Path(baseline).glob("s*")):
        s = d / "analysis" / "summary.json"
        if s.exists():
            yield "baseline (scene 3)", d.name, json.loads(s.read_text())
    for variant in sorted(p for p in Path(study).iterdir() if (p / "points").is_dir()):
        for point in sorted((variant / "points").iterdir()):
            s = variant / "analysis" / "points" / point.name / "summary.json"  # dem-analyze --sweep's
            if s.exists():
                scene = (point / "scene.toml").read_text() if (point / "scene.toml").exists() else ""
                yield variant.name, sample_of(scene), json.loads(s.read_text())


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
    a = ap.parse_args()

    rows = []
    for variant, sample, summary in runs(a.study, a.baseline):
        status = summary.get("run", {}).get("status", "?")
        values = [lookup(summary, path) for _, _, path, _ in QUANTITIES]
        values = [None if v is None else v * scale for v, (_, _, _, scale) in zip(values, QUANTITIES)]
        rows.append((variant, sample, status, values))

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
