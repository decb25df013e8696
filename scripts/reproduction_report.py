#!/usr/bin/env python3
"""Writes the reproduction report: the paper's results (reference/PAPER-VALUES.md) beside ours.

Reads, for each paper scene NAME, RUNS/NAME/SUB/run.db (the run table: status, steps, wall time)
and RUNS/NAME/SUB/analysis/summary.json (dem-analyze), SUB the run of one sample (scripts/reproduce:
points/p000, the first point of the scene's sweep), the sample statistics next to the sample
file (SAMPLE minus .txt plus .stats.txt), copies the plots beside the report (DOCDIR/reproduction/
NAME/*.png) and writes REPORT. Runs that are missing or unfinished are said to be so; no number
is made up. Standard library only.

  reproduction_report.py --runs out/paper --sub points/p000 --sample samples/paper/pluviated-s1.txt --report docs/REPRODUCTION.md
"""
import argparse, json, os, shutil, sqlite3, subprocess, datetime

SCENES = [
    ("0-sample-fabric", "the sample at rest (fabric, coordination)", "Fig. 1, 2"),
    ("1-sandstone-remove", "sandstone, 400 MPa bonds, remove", "Fig. 4, 12-15"),
    ("2-sandstone-fragments", "sandstone, 400 MPa bonds, 8 fragments", "Fig. 5, 6, 8 (400 MPa), 12-15"),
    ("3-sandstone-soften", "sandstone, 400 MPa bonds, stiffness halving", "Fig. 5, 7"),
    ("4-sandstone-fragments-bond100", "sandstone, 100 MPa bonds, fragments", "Fig. 8"),
    ("4-sandstone-fragments-bond25", "sandstone, 25 MPa bonds, fragments", "Fig. 8"),
    ("5-sand-remove-endzones", "sand, remove, 9 mm no-crush zones", "Fig. 10, 11"),
    ("6-sand-remove-everywhere", "sand, remove, crushing everywhere", "§5"),
]
PLOTS = ["stress_strain.png", "crush_heights.png", "band_histogram.png", "band_growth_xy.png",
         "porosity.png", "k0.png", "fabric.png", "force_pdf.png", "force_by_radius.png", "crushed_radius.png"]


def load(runs, name, sub=""):
    d = os.path.join(runs, name, sub)
    r = {"name": name, "dir": d, "exists": os.path.exists(os.path.join(d, "run.db"))}
    if not r["exists"]:
        return r
    try:
        con = sqlite3.connect("file:%s?mode=ro" % os.path.join(d, "run.db"), uri=True)
        r["run"] = dict(con.execute("select key, value from run"))
        rows = con.execute("select step, particles from macro order by step").fetchall()
        ps = sum((rows[k][0] - rows[k - 1][0]) * rows[k][1] for k in range(1, len(rows)))
        r["particle_steps"] = ps
        r["last_strain"] = con.execute("select max(strain) from macro").fetchone()[0]
        con.close()
    except sqlite3.Error as e:
        r["error"] = str(e)
    s = os.path.join(d, "analysis", "summary.json")
    if os.path.exists(s):
        with open(s) as f:
            r["summary"] = json.load(f)
    return r


def g(d, *keys, default=None):
    for k in keys:
        if not isinstance(d, dict) or k not in d:
            return default
        d = d[k]
    return d


def mpa(v):
    return "—" if v is None else "%.2f MPa" % (v / 1e6)


def num(v, fmt="%.3g"):
    return "—" if v is None else fmt % v


def status(r):
    if not r["exists"]:
        return "not run"
    st = g(r, "run", "status", default="unknown")
    return st if st == "completed" else "%s (reached strain %s)" % (st, num(r.get("last_strain"), "%.4f"))


def largest_drop(s):
    drops = g(s, "stress_drops", default=[]) or []
    return max(drops, key=lambda d: d["drop_Pa"]) if drops else None


def instability_drop(s):
    """The first drop at least half the largest (dem-analyze's instability, analysis/stress_drops.h)."""
    drops = g(s, "stress_drops", default=[]) or []
    big = largest_drop(s)
    return next((d for d in drops if d["drop_Pa"] >= 0.5 * big["drop_Pa"]), big) if big else None


def fabric_anisotropy(r):
    """Share of contact normals within 30 degrees of vertical, against the isotropic 13.4 %."""
    d = os.path.join(r["dir"], "analysis")
    if not os.path.isdir(d):
        return None
    files = sorted(f for f in os.listdir(d) if f.startswith("fabric_phi_step"))
    if not files:
        return None
    tot = near = 0.0
    with open(os.path.join(d, files[0])) as f:
        next(f)
        for line in f:
            lo, hi, mid, pdf, iso = map(float, line.split(","))
            w = pdf * (hi - lo)
            tot += w
            if hi <= 30.0 + 1e-9:
                near += w
    return near / tot if tot else None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", required=True)
    ap.add_argument("--sample", required=True)
    ap.add_argument("--report", required=True)
    ap.add_argument("--fast", action="store_true")
    ap.add_argument("--sub", default="", help="each scene's run in RUNS/NAME/SUB (a point of its sweep, e.g. points/p000)")
    a = ap.parse_args()
    R = {n: load(a.runs, n, a.sub) for n, _, _ in SCENES}
    docdir = os.path.dirname(os.path.abspath(a.report))
    plotroot = os.path.join(docdir, "reproduction")
    for n, r in R.items():
        src = os.path.join(r["dir"], "analysis")
        if not os.path.isdir(src):
            continue
        os.makedirs(os.path.join(plotroot, n), exist_ok=True)
        for p in PLOTS:
            if os.path.exists(os.path.join(src, p)):
                shutil.copy(os.path.join(src, p), os.path.join(plotroot, n, p))
        frames = os.path.join(r["dir"], "replay", "band_growth.gif")
        if os.path.exists(frames):
            shutil.copy(frames, os.path.join(plotroot, n, "band_growth.gif"))

    def overlay(name, title, curves):
        """Stress-strain curves of several scenes on one figure (the paper's Fig. 5 and 8), from
        each run's analysis/stress_strain.csv; returns the report link, or None without data or
        gnuplot."""
        have = [(n, label) for n, label in curves
                if os.path.exists(os.path.join(R[n]["dir"], "analysis", "stress_strain.csv"))]
        if not have or shutil.which("gnuplot") is None:
            return None
        png = os.path.join(plotroot, name + ".png")
        plots = ", ".join("'%s' u 3:($4/1e6) every ::1 w l lw 2 t '%s'" % (
            os.path.join(R[n]["dir"], "analysis", "stress_strain.csv"), label) for n, label in have)
        script = ("set terminal pngcairo size 900,600; set output '%s'; set datafile separator ',';"
                  "set title '%s'; set xlabel 'axial strain [-]'; set ylabel 'axial stress [MPa]';"
                  "set key top left; set grid; plot %s\n") % (png, title, plots)
        if subprocess.run(["gnuplot"], input=script, text=True).returncode != 0:
            return None
        return "[%s](reproduction/%s.png)" % (name, name)

    def plot(n, p):
        f = os.path.join(plotroot, n, p)
        return "[%s](reproduction/%s/%s)" % (p.replace(".png", "").replace(".gif", " (gif)"), n, p) if os.path.exists(f) else None

    stats_path = a.sample[:-4] + ".stats.txt" if a.sample.endswith(".txt") else a.sample + ".stats.txt"
    stats = open(stats_path).read() if os.path.exists(stats_path) else None
    st = {}
    if stats:
        for line in stats.splitlines():
            parts = line.split()
            if line.startswith("porosity"):
                st["porosity"] = float(parts[1])
            elif line.startswith("height H0"):
                st["H0"] = float(parts[2])
            elif line.startswith("touching"):  # within 1 % of the mean radius (make-sample)
                st["share456"] = float(line.split("% of grains with 4-6")[0].split(",")[-1]) / 100
                st["coordination"] = float(parts[parts.index("coordination") + 1].rstrip(","))
            elif line.startswith("wall time"):
                st["wall"] = float(parts[2])

    out = []
    w = out.append
    w("# Reproduction of Marketos & Bolton, side by side%s\n" % (" (FAST CHECK: small sample, not paper results)" if a.fast else ""))
    w("Written by `scripts/reproduce%s` (`scripts/reproduction_report.py`) on %s from the logs in `%s`. "
      "Paper values: `reference/PAPER-VALUES.md`. A dash means the run or the quantity is not available; "
      "nothing here is estimated by hand.\n" % (" --fast" if a.fast else "", datetime.date.today().isoformat(), os.path.relpath(a.runs, os.path.dirname(docdir))))

    w("## The runs\n")
    w("| scene | what | paper figures | status | steps | wall time | particle-steps/s | dt (initial) | bonds |")
    w("|---|---|---|---|---|---|---|---|---|")
    for n, what, figs in SCENES:
        r = R[n]
        run = r.get("run", {})
        wall = float(run["wall_seconds"]) if "wall_seconds" in run else None
        steps = int(run["steps"]) if "steps" in run else None
        pss = r["particle_steps"] / wall if wall and r.get("particle_steps") else None
        w("| `%s` | %s | %s | %s | %s | %s | %s | %s | %s |" % (
            n, what, figs, status(r), steps if steps is not None else "—",
            "%.0f s" % wall if wall is not None else "—", num(pss, "%.2e"),
            num(float(run["dt"]) if "dt" in run else None, "%.2e s"), run.get("bonds_installed", "—")))
    w("\nParticle-steps/s = sum over macro intervals of (live particles x steps) / wall time, on the "
      "threads each run had (its log's `threads`), on a machine shared with other jobs: not a benchmark "
      "(bench/README.md has those).\n")

    w("## The sample (§3.1, Fig. 1, 2)\n")
    w("| quantity | paper | ours |")
    w("|---|---|---|")
    w("| grains | 8943, radius uniform 1-2 mm | %s |" % (stats and stats.split("grains")[1].split()[0] or "—"))
    w("| height H0 (unstressed) | 72 mm | %s |" % (num(st.get("H0", None) and st["H0"] * 1e3, "%.2f mm")))
    w("| porosity (unstressed) | 45.7 %% | %s |" % (num(st.get("porosity", None) and 100 * st["porosity"], "%.1f %%")))
    w("| mean coordination (grain-grain, touching within 1 %% of the mean radius) | — (2.9 bonds per bonded grain imply ~5.9 bonded contacts) | %s |" % num(st.get("coordination")))
    w("| grains with 4, 5 or 6 contacts (touching) | about two thirds | %s |" % num(st.get("share456", None) and 100 * st["share456"], "%.0f %%"))
    fa = fabric_anisotropy(R["0-sample-fabric"]) if R["0-sample-fabric"]["exists"] else None
    w("| contact normals within 30° of vertical | anisotropic, transversely isotropic (Fig. 2) | %s (isotropic: 13.4 %%) |" % num(fa and 100 * fa, "%.1f %%"))
    w("| pluviation wall time | — | %s |" % num(st.get("wall"), "%.0f s"))
    if stats:
        w("\n`dem-sim make-sample` output:\n\n```\n%s```\n" % stats)
    p = plot("0-sample-fabric", "fabric.png")
    if p:
        w("Fabric (Fig. 2): %s\n" % p)

    w("## Results, row by row (PAPER-VALUES.md, 'Results to reproduce')\n")
    w("| case | paper | ours | plots |")
    w("|---|---|---|---|")

    def row(case, paper, ours, plots):
        w("| %s | %s | %s | %s |" % (case, paper, ours, ", ".join(p for p in plots if p) or "—"))

    def sm(n):
        return R[n].get("summary") if R[n]["exists"] else None

    def basic(n):
        s = sm(n)
        if not s:
            return status(R[n])
        d = largest_drop(s)
        parts = ["K0 %s" % num(g(s, "K0", "value")) if g(s, "K0", "found") else "K0 —",
                 "first crush %s at strain %s" % (mpa(g(s, "first_crush", "stress_zz_Pa")), num(g(s, "first_crush", "strain"), "%.4f")) if g(s, "first_crush", "found") else "no crush",
                 "peak %s at strain %s" % (mpa(g(s, "peak", "stress_zz_Pa")), num(g(s, "peak", "strain"), "%.4f")),
                 "bond breaks before peak %s of %s bonds" % (g(s, "counts", "bond_breaks_before_peak"), g(s, "counts", "bonds_initial")),
                 "crushes %s" % g(s, "counts", "crushes")]
        if d:
            parts.append("largest drop %s (%.0f %% of its start) over strain %.4f-%.4f with %d crushes" % (
                mpa(d["drop_Pa"]), 100 * d["drop_Pa"] / d["stress_start_Pa"], d["strain_start"], d["strain_end"], d["crushes"]))
        else:
            parts.append("no stress drop above the threshold")
        parts.append("status: %s" % status(R[n]))
        return "; ".join(parts)

    def band(n):
        s = sm(n)
        if not s or not g(s, "band", "found"):
            return "no band found" if s else status(R[n])
        b = s["band"]
        t = "band %.1f-%.1f mm above the bottom (centre %.1f mm), %.1f mean diameters wide, %.0f %% of crushes in it" % (
            1e3 * b["lo_m"], 1e3 * b["hi_m"], 1e3 * b["centre_m"], b["width_mean_diameters"], 100 * b["share_inside"])
        if b.get("onset_found"):
            t += "; onset at strain %.4f, %.0f %% inside after it; nucleus (%.3f, %.3f) m" % (
                b["onset_strain"], 100 * b["share_inside_after_onset"], b["nucleus"]["x_m"], b["nucleus"]["y_m"])
        return t

    P = lambda n, *ps: [plot(n, p) for p in ps]
    row("sandstone, 400 MPa bonds, remove (Fig. 4, 12)",
        "K0 = 0.15; first crush 8.0 MPa at strain 0.03; negligible bond breakage before the peak; large stress drop; 357 crushes during falling stress form a band normal to z",
        basic("1-sandstone-remove"), P("1-sandstone-remove", "stress_strain.png", "k0.png", "band_growth_xy.png", "band_growth.gif"))
    row("same, band geometry (Fig. 13, §6.1)",
        "> 99 % of crushes after point B in a band ~5 mean diameters wide, centres 9-23 mm above the bottom platen; nucleation at a point, growth from part of its rim",
        band("1-sandstone-remove") + " <br> fragments run: " + band("2-sandstone-fragments"),
        P("1-sandstone-remove", "band_histogram.png", "crush_heights.png") + P("2-sandstone-fragments", "band_histogram.png"))
    s1 = sm("1-sandstone-remove")
    snaps = g(s1, "snapshots", default=[]) or []
    fm = ""
    if snaps:
        last = max(snaps, key=lambda x: x["stress_zz_Pa"])
        if last["stress_zz_Pa"] > 0:
            fm = "; at %s the mean fmax of grains outside the end zones is %.0f N, i.e. %.2e x sigma (paper's estimate of F_mean: 9e-6 sigma)" % (
                mpa(last["stress_zz_Pa"]), last["mean_fmax_N"], last["mean_fmax_N"] / last["stress_zz_Pa"])
    row("same, instability stress (§7)", "observed ~18 MPa; estimate 22-30 MPa (F_mean = 9e-6 sigma, weakest grains 160-200 N)",
        ("peak %s" % mpa(g(s1, "peak", "stress_zz_Pa")) + fm) if s1 else status(R["1-sandstone-remove"]), P("1-sandstone-remove", "force_pdf.png"))
    s2 = sm("2-sandstone-fragments")
    cmp = ""
    if s1 and s2:
        d1, d2 = instability_drop(s1), instability_drop(s2)
        if d1 and d2:
            cmp = "; instability (first drop at least half the largest) %s vs %s with remove (%+.0f %%); it starts at strain %.4f vs %.4f" % (
                mpa(d2["drop_Pa"]), mpa(d1["drop_Pa"]), 100 * (d2["drop_Pa"] / d1["drop_Pa"] - 1), d2["strain_start"], d1["strain_start"])
    fig5 = overlay("fig5_stress_strain", "Fig. 5: post-breakage modes, 400 MPa bonds",
                   [("1-sandstone-remove", "remove"), ("2-sandstone-fragments", "8 fragments"), ("3-sandstone-soften", "stiffness / 2")])
    fig8 = overlay("fig8_stress_strain", "Fig. 8: bond strength, 8 fragments",
                   [("2-sandstone-fragments", "400 MPa"), ("4-sandstone-fragments-bond100", "100 MPa"), ("4-sandstone-fragments-bond25", "25 MPa")])
    row("fragments instead of remove (Fig. 5, 6)", "instability at the same point and place; stress drop 7 % smaller; later crushing stays in the band (fragments crush)",
        (basic("2-sandstone-fragments") + cmp) if s2 else status(R["2-sandstone-fragments"]), [fig5] + P("2-sandstone-fragments", "stress_strain.png", "crush_heights.png", "band_growth.gif"))
    def radii(n):
        c = g(sm(n), "crushed_radius")
        if not c:
            return status(R[n])
        if not c.get("split_at_drop"):
            return "no stress drop to split at"
        part = lambda k: "%s %d crushes, mean radius %.2f mm, %.0f %% fragments" % (
            k, c[k]["crushes"], 1e3 * (c[k]["mean_radius_m"] or 0), 100 * (c[k]["fragment_share"] or 0))
        return "split at drop %d (strain %.4f-%.4f): %s" % (
            c["split_at_drop"], c["drop_strain_start"], c["drop_strain_end"], "; ".join(part(k) for k in ("before", "during", "after")))
    row("crushed-radius distribution, fragments (Fig. 6)", "during and after the drop fragments crush, down to the 0.25 mm comminution limit",
        radii("2-sandstone-fragments") if sm("2-sandstone-fragments") else status(R["2-sandstone-fragments"]), P("2-sandstone-fragments", "crushed_radius.png"))
    s3 = sm("3-sandstone-soften")
    fr = ""
    if s3 and g(s3, "front", "found"):
        f = s3["front"]
        fr = "; one front fitted to all crushes over strain %.3f-%.3f (%d crushes): dz/d(strain) %.2f m (r2 %.2f), %.2f m/s, %.1f x platen; Olsson Eq. 3 with porosity %.3f -> %.3f gives %.1f" % (
            f["strain_from"], f["strain_to"], f["crushes_fitted"], f["dz_dstrain_m"], f["r2"], f["velocity_m_per_s"], f["ratio_to_platen_speed"],
            f["porosity_before"], f["porosity_after"], f["olsson_eq3_ratio"])

    def half_front(half):
        """One half's front (dem-analyze front_lower / front_upper), its speed away from its own platen beside the lab-frame one."""
        f = g(s3, "front_" + half)
        if not f:
            return "%s half: — (summary.json from a dem-analyze without the half fronts)" % half
        if not f["found"]:
            return "%s half: no front (crushes in %d strain intervals)" % (half, f["bins"])
        t = "%s half (from the %s platen) over strain %.3f-%.3f (%d crushes): dz/d(strain) %.3f m (r2 %.2f), %.3f m/s, %.2f x platen" % (
            half, f["from_platen"], f["strain_from"], f["strain_to"], f["crushes_fitted"], f["dz_dstrain_m"], f["r2"],
            f["velocity_m_per_s"], f["ratio_to_platen_speed"])
        if f["from_platen"] == "top":  # the lower front's lab-frame numbers already are its speed from the bottom
            t += "; away from the top platen %.3f m, %.3f m/s, %.2f x platen" % (
                f["away_from_platen_dz_dstrain_m"], f["away_from_platen_velocity_m_per_s"], f["away_from_platen_ratio_to_platen_speed"])
        return t

    if s3:
        fr += " <br> two fronts, split at half the current height: " + " <br> ".join(half_front(h) for h in ("lower", "upper"))
    row("soften instead of remove (Fig. 5, 7)", "no large drop, small drops only; crushing front: dz/d(strain) ~0.8 m for strain > 0.05, 1.2 m/s, 12 x platen; Olsson's Eq. 3 gives 24",
        (basic("3-sandstone-soften") + fr) if s3 else status(R["3-sandstone-soften"]), P("3-sandstone-soften", "stress_strain.png", "crush_heights.png", "porosity.png"))
    sweep = []
    for n, mp in (("2-sandstone-fragments", 400), ("4-sandstone-fragments-bond100", 100), ("4-sandstone-fragments-bond25", 25)):
        s = sm(n)
        if s:
            d = largest_drop(s)
            sweep.append("%d MPa: peak %s, bond breaks before peak %s, largest drop %s" % (
                mp, mpa(g(s, "peak", "stress_zz_Pa")), g(s, "counts", "bond_breaks_before_peak"), mpa(d["drop_Pa"]) if d else "none"))
        else:
            sweep.append("%d MPa: %s" % (mp, status(R[n])))
    row("bond strength sweep, fragments (Fig. 8)", "lower bond strength: more ductile, smaller and less abrupt drop, lower peak; more bonds broken before crushing",
        " <br> ".join(sweep), [fig8] + P("4-sandstone-fragments-bond100", "stress_strain.png") + P("4-sandstone-fragments-bond25", "stress_strain.png"))
    row("force network (Fig. 9)", "pdf of fmax/mean nearly the same for sand and sandstone; mean fmax per size class grows linearly with radius, independent of stress",
        "see the plots (dem-analyze force_pdf and force_by_radius at the snapshots nearest 1/3, 2/3, 3/3 of the peak)" if (s1 or sm("5-sand-remove-endzones")) else "—",
        P("1-sandstone-remove", "force_pdf.png", "force_by_radius.png") + P("5-sand-remove-endzones", "force_pdf.png", "force_by_radius.png"))
    row("sand, unbonded, remove, end zones kept (Fig. 10, 11)", "first crush at 6.9 MPa; crushing from strain ~0.06, ~10 crushes per 0.0008 strain, crushing dominates after 0.09; instabilities match bursts of crushing, mildly localised",
        basic("5-sand-remove-endzones"), P("5-sand-remove-endzones", "stress_strain.png", "crush_heights.png", "band_histogram.png"))
    row("sand, crushing allowed everywhere (§5)", "bands localise exactly at the top and bottom platens",
        band("6-sand-remove-everywhere") + ("; " + basic("6-sand-remove-everywhere") if sm("6-sand-remove-everywhere") else ""),
        P("6-sand-remove-everywhere", "band_histogram.png", "crush_heights.png"))
    row("fabric (§3.1, §3.2.1)", "contact normals anisotropic (Fig. 2); about two thirds of grains have 4, 5 or 6 contacts",
        "%s of normals within 30° of vertical (isotropic 13.4 %%); %s of grains with 4-6 contacts" % (
            num(fa and 100 * fa, "%.1f %%"), num(st.get("share456", None) and 100 * st["share456"], "%.0f %%")),
        P("0-sample-fabric", "fabric.png"))
    w("")
    with open(a.report, "w") as f:
        f.write("\n".join(out) + "\n")
        notes = os.path.join(docdir, "REPRODUCTION-notes.md")
        if not a.fast and os.path.exists(notes):
            f.write("\n" + open(notes).read())


if __name__ == "__main__":
    main()
