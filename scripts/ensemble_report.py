#!/usr/bin/env python3
"""The paper's headline numbers over an ensemble of samples: median and min-max beside the paper.

Reads RUNS/NAME/points/P/run.db and RUNS/NAME/points/P/analysis/summary.json (dem-analyze) for
every paper scene NAME and every point P of its sweep that `scripts/reproduce --samples` ran (the
sample seed N from the pluviated-sN.txt its scene.toml loads), and SAMPLES/pluviated-sN.stats.txt
(make-sample's output) for the samples themselves. Writes CSV (scene, sample_seed, quantity, value,
unit: one row per run and quantity) and REPORT (markdown tables). Only completed runs count; the
others are listed with their status. Nothing is estimated by hand. Standard library only.

  ensemble_report.py --runs out/paper --samples samples/paper --csv docs/reproduction/results.csv \
      --report docs/REPRODUCTION-ensemble.md
"""
import argparse, csv, datetime, json, os, re, sqlite3, statistics

# (quantity, unit, the paper's value or None, how to read it from a summary.json)
D = 0.003  # the paper's mean diameter [m], for the band's place


def drops(s):
    return s.get("stress_drops") or []


def largest(s):
    d = drops(s)
    return max(d, key=lambda x: x["drop_Pa"]) if d else None


def instability(s):
    """The first drop at least half the largest (analysis/stress_drops.h)."""
    big = largest(s)
    return next((x for x in drops(s) if x["drop_Pa"] >= 0.5 * big["drop_Pa"]), big) if big else None


def get(s, *keys):
    for k in keys:
        if not isinstance(s, dict) or k not in s:
            return None
        s = s[k]
    return s


def found(s, key, field):
    return get(s, key, field) if get(s, key, "found") else None


def band(s, field, scale=1.0):
    v = get(s, "band", field) if get(s, "band", "found") else None
    return None if v is None else v * scale


COMMON = [
    ("K0", "-", lambda s: get(s, "K0", "value") if get(s, "K0", "found") else None),
    ("first crush stress", "MPa", lambda s: (found(s, "first_crush", "stress_zz_Pa") or 0) / 1e6 if get(s, "first_crush", "found") else None),
    ("first crush strain", "-", lambda s: found(s, "first_crush", "strain")),
    ("tenth crush stress", "MPa", lambda s: found(s, "tenth_crush", "stress_zz_Pa") / 1e6 if get(s, "tenth_crush", "found") else None),
    ("tenth crush strain", "-", lambda s: found(s, "tenth_crush", "strain")),
    ("peak stress", "MPa", lambda s: get(s, "peak", "stress_zz_Pa") / 1e6 if get(s, "peak", "stress_zz_Pa") is not None else None),
    ("peak strain", "-", lambda s: get(s, "peak", "strain")),
    ("largest drop", "MPa", lambda s: largest(s)["drop_Pa"] / 1e6 if largest(s) else None),
    ("crushes in the largest drop", "-", lambda s: largest(s)["crushes"] if largest(s) else None),
    ("instability drop", "MPa", lambda s: instability(s)["drop_Pa"] / 1e6 if instability(s) else None),
    ("bond breaks before the peak", "-", lambda s: get(s, "counts", "bond_breaks_before_peak")),
    ("crushes", "-", lambda s: get(s, "counts", "crushes")),
    ("band centre above the bottom", "mm", lambda s: band(s, "centre_m", 1e3)),
    ("band width", "D", lambda s: band(s, "width_mean_diameters")),
    ("share of crushes in the band", "-", lambda s: band(s, "share_inside")),
    ("point B (band onset) strain", "-", lambda s: band(s, "onset_strain")),
    ("share of crushes after B within 2.5 D of the band centre", "-", lambda s: band(s, "share_in_5d_after_onset")),
    ("width holding 99 % of crushes after B", "D", lambda s: band(s, "width99_after_onset_mean_diameters")),
]
FRONT = [
    ("front dz/dstrain, all crushes", "m", lambda s: found(s, "front", "dz_dstrain_m")),
    ("front dz/dstrain, lower half (from the bottom)", "m", lambda s: found(s, "front_lower", "dz_dstrain_m")),
    ("front dz/dstrain, upper half (away from the top)", "m", lambda s: found(s, "front_upper", "away_from_platen_dz_dstrain_m")),
    ("Olsson Eq. 3 ratio, all crushes", "-", lambda s: found(s, "front", "olsson_eq3_ratio")),
]

# The paper's values (../shared/reference/PAPER-VALUES.md), per scene and quantity.
PAPER = {
    "1-sandstone-remove": {"K0": 0.15, "first crush stress": 8.0, "first crush strain": 0.03,
                           "crushes in the largest drop": 357, "band width": 5.0,
                           "width holding 99 % of crushes after B": 5.0,
                           "share of crushes after B within 2.5 D of the band centre": 0.99,
                           "peak stress": 18.0},
    "2-sandstone-fragments": {"first crush stress": 8.0, "first crush strain": 0.03,
                              "instability drop against remove": -7.0},
    "3-sandstone-soften": {"front dz/dstrain, all crushes": 0.8, "Olsson Eq. 3 ratio, all crushes": 24.0},
    "5-sand-remove-endzones": {"first crush stress": 6.9},
}
PAPER_NOTE = {
    "band centre above the bottom": "9-23 mm",
    "peak stress": "instability ~18 MPa",
    "share of crushes after B within 2.5 D of the band centre": "> 0.99",
}

SAMPLE_LINES = [  # (quantity, unit, regex on make-sample's output, scale, paper)
    ("height H0", "mm", r"^height H0\s+(\S+)", 1e3, 72.0),
    ("porosity", "%", r"^porosity\s+(\S+)", 100, 45.7),
    ("mean coordination, overlapping", "-", r"^overlapping\s.*mean coordination (\S+),", 1, None),
    ("grains with 4-6 contacts, overlapping", "%", r"^overlapping\s.*, (\S+) % of grains with 4-6", 1, 66.7),
    ("mean coordination, touching (gap <= 1 % of mean R)", "-", r"^touching\s.*mean coordination (\S+),", 1, None),
    ("grains with 4-6 contacts, touching", "%", r"^touching\s.*, (\S+) % of grains with 4-6", 1, 66.7),
    ("normals within 30 deg of vertical, touching", "%", r"^touching\s.*with 4-6, (\S+) % of normals", 1, None),
    ("grains reaching within 0.1 D of the top", "-", r"^height H0.*the tops of (\d+) grains", 1, None),
    ("make-sample wall time", "s", r"^wall time\s+(\S+)", 1, None),
]


def sample_points(scene_dir):
    """(folder, sample seed) of every point of a scene's sweep (scripts/reproduce): the seed is
    the N of the pluviated-sN.txt its scene.toml loads."""
    points = os.path.join(scene_dir, "points")
    for p in sorted(os.listdir(points)) if os.path.isdir(points) else []:
        scene = os.path.join(points, p, "scene.toml")
        m = re.search(r"pluviated-s(\d+)\.txt", open(scene).read()) if os.path.exists(scene) else None
        if m:
            yield os.path.join(points, p), int(m.group(1))


def load_run(d):
    r = {"dir": d}
    try:
        con = sqlite3.connect("file:%s?mode=ro" % os.path.join(d, "run.db"), uri=True)
        r["run"] = dict(con.execute("select key, value from run"))
        con.close()
    except sqlite3.Error as e:
        r["run"] = {"status": "unreadable: %s" % e}
    s = os.path.join(d, "analysis", "summary.json")
    if os.path.exists(s):
        with open(s) as f:
            r["summary"] = json.load(f)
    return r


def fmt(v):
    if v is None:
        return "—"
    if isinstance(v, int) or (isinstance(v, float) and v.is_integer() and abs(v) >= 10):
        return "%d" % v
    return "%.3g" % v


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", required=True)
    ap.add_argument("--samples", required=True)
    ap.add_argument("--csv", required=True)
    ap.add_argument("--report", required=True)
    a = ap.parse_args()
    rows = []  # (scene, seed, quantity, value, unit)
    out = []
    w = out.append
    w("# The reproduction as an ensemble of samples\n")
    w("Written by `scripts/reproduce --samples N` (`scripts/ensemble_report.py`) on %s from the logs in "
      "`%s`. Each number is the median and the min-max over the samples (pluviation seeds) whose run "
      "completed; 'paper in range' says whether the paper's value lies inside our min-max. Every value "
      "per run is in `docs/reproduction/results.csv`. Definitions: docs/ANALYSIS.md.\n" % (
          datetime.date.today().isoformat(), os.path.relpath(a.runs)))

    # The samples.
    seeds = sorted(int(m.group(1)) for f in os.listdir(a.samples)
                   for m in [re.match(r"pluviated-s(\d+)\.stats\.txt$", f)] if m)
    table = {}
    for seed in seeds:
        text = open(os.path.join(a.samples, "pluviated-s%d.stats.txt" % seed)).read()
        for q, unit, rx, scale, _ in SAMPLE_LINES:
            m = re.search(rx, text, re.M)
            if m:
                v = float(m.group(1)) * scale
                table.setdefault(q, []).append(v)
                rows.append(("sample", seed, q, v, unit))
    w("## The samples (%d: seeds %s)\n" % (len(seeds), ", ".join(map(str, seeds))))
    w("| quantity | paper | median | min-max |")
    w("|---|---|---|---|")
    for q, unit, _, _, paper in SAMPLE_LINES:
        v = table.get(q)
        if not v:
            continue
        w("| %s [%s] | %s | %s | %s-%s |" % (q, unit, fmt(paper), fmt(statistics.median(v)), fmt(min(v)), fmt(max(v))))
    w("")

    scenes = sorted(d for d in os.listdir(a.runs) if os.path.isdir(os.path.join(a.runs, d)) and re.match(r"[1-9]-", d))
    runs = {}
    for name in scenes:
        for d, seed in sample_points(os.path.join(a.runs, name)):
            if os.path.exists(os.path.join(d, "run.db")):
                runs[(name, seed)] = load_run(d)
    for name in scenes:
        mine = {seed: r for (n, seed), r in runs.items() if n == name}
        if not mine:
            continue
        done = {seed: r for seed, r in mine.items() if r["run"].get("status") == "completed" and "summary" in r}
        w("## %s\n" % name)
        w("Samples: %s.\n" % ", ".join("s%d %s" % (seed, r["run"].get("status", "?")) for seed, r in sorted(mine.items())))
        quantities = COMMON + (FRONT if "soften" in name else [])
        values = {}
        for q, unit, read in quantities:
            for seed, r in sorted(done.items()):
                v = read(r["summary"])
                if v is not None:
                    values.setdefault(q, []).append(v)
                    rows.append((name, seed, q, v, unit))
        if "fragments" in name and "bond" not in name:  # against remove, sample by sample
            q = "instability drop against remove"
            for seed, r in sorted(done.items()):
                ref = runs.get(("1-sandstone-remove", seed))
                if not ref or ref["run"].get("status") != "completed" or "summary" not in ref:
                    continue
                d1, d2 = instability(ref["summary"]), instability(r["summary"])
                if d1 and d2:
                    v = 100 * (d2["drop_Pa"] / d1["drop_Pa"] - 1)
                    values.setdefault(q, []).append(v)
                    rows.append((name, seed, q, v, "%"))
            quantities = quantities + [(q, "%", None)]
        w("| quantity | paper | median | min-max | runs | paper in range |")
        w("|---|---|---|---|---|---|")
        for q, unit, _ in quantities:
            v = values.get(q)
            if not v:
                continue
            paper = PAPER.get(name, {}).get(q)
            inside = "—" if paper is None else ("yes" if min(v) <= paper <= max(v) else "no")
            note = PAPER_NOTE.get(q) if name == "1-sandstone-remove" else None
            w("| %s [%s] | %s | %s | %s-%s | %d | %s |" % (
                q, unit, note or (fmt(paper) if paper is not None else "—"),
                fmt(statistics.median(v)), fmt(min(v)), fmt(max(v)), len(v), inside))
        w("")
    os.makedirs(os.path.dirname(os.path.abspath(a.csv)), exist_ok=True)
    with open(a.csv, "w", newline="") as f:
        cw = csv.writer(f)
        cw.writerow(["scene", "sample_seed", "quantity", "value", "unit"])
        for r in rows:
            cw.writerow([r[0], r[1], r[2], "%.6g" % r[3], r[4]])
    with open(a.report, "w") as f:
        f.write("\n".join(out) + "\n")


if __name__ == "__main__":
    main()
