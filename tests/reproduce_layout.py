#!/usr/bin/env python3
"""scripts/reproduce's layout as the report scripts read it: a planted ensemble of a paper scene
as the points of its sweep (out/paper/NAME/points/pNNN/, sample seed N from the pluviated-sN.txt
its scene.toml loads). ensemble_report.py must give every run's numbers under its own seed, and
soften_front_table.py must find the baseline's samples by the same rule; a point whose scene
loads no numbered sample is left out. Standard library only; exits 1 naming the first mismatch.

  reproduce_layout.py SOURCE_DIR SCRATCH_DIR
"""
import csv, importlib.util, json, os, shutil, sqlite3, subprocess, sys

src, scratch = sys.argv[1], sys.argv[2]
shutil.rmtree(scratch, ignore_errors=True)
runs, samples = os.path.join(scratch, "paper"), os.path.join(scratch, "samples")
os.makedirs(samples)


def fail(msg):
    print("reproduce_layout: " + msg)
    sys.exit(1)


def plant(scene, point, sample, k0, status="completed"):
    d = os.path.join(runs, scene, "points", point)
    os.makedirs(os.path.join(d, "analysis"))
    with open(os.path.join(d, "scene.toml"), "w") as f:
        f.write('[sample]\ngenerator = "file"\nfile = "%s"\n' % sample)
    con = sqlite3.connect(os.path.join(d, "run.db"))
    con.execute("create table run (key text primary key, value text)")
    con.execute("insert into run values ('status', ?)", (status,))
    con.commit()
    con.close()
    with open(os.path.join(d, "analysis", "summary.json"), "w") as f:
        json.dump({"K0": {"found": True, "value": k0}, "front": {"found": True, "dz_dstrain_m": 10 * k0}}, f)


# Points in an order other than the seeds', so that a rule by point number would fail.
plant("1-sandstone-remove", "p000", "/x/samples/paper/pluviated-s3.txt", 0.3)
plant("1-sandstone-remove", "p001", "/x/samples/paper/pluviated-s1.txt", 0.1)
plant("1-sandstone-remove", "p002", "/x/samples/paper/pluviated-small.txt", 0.9)  # no seed: left out
plant("3-sandstone-soften", "p000", "/x/samples/paper/pluviated-s2.txt", 0.2)
plant("3-sandstone-soften", "p001", "/x/samples/paper/pluviated-s4.txt", 0.4, status="running")
for seed in (1, 2, 3, 4):
    with open(os.path.join(samples, "pluviated-s%d.stats.txt" % seed), "w") as f:
        f.write("porosity         0.44%d (voids ratio 0.8)\n" % seed)

out_csv, report = os.path.join(scratch, "results.csv"), os.path.join(scratch, "ensemble.md")
subprocess.run([sys.executable, os.path.join(src, "scripts", "ensemble_report.py"), "--runs", runs,
                "--samples", samples, "--csv", out_csv, "--report", report], check=True)
k0 = {(r["scene"], r["sample_seed"]): float(r["value"]) for r in csv.DictReader(open(out_csv)) if r["quantity"] == "K0"}
want = {("1-sandstone-remove", "3"): 0.3, ("1-sandstone-remove", "1"): 0.1, ("3-sandstone-soften", "2"): 0.2}
if k0 != want:
    fail("ensemble_report.py K0 by (scene, seed) %s, expected %s" % (sorted(k0.items()), sorted(want.items())))
text = open(report).read()
if "Samples: s2 completed, s4 running." not in text:
    fail("ensemble_report.py does not list scene 3's samples with their status:\n" + text)

spec = importlib.util.spec_from_file_location("soften_front_table", os.path.join(src, "scripts", "soften_front_table.py"))
table = importlib.util.module_from_spec(spec)
spec.loader.exec_module(table)
study = os.path.join(scratch, "study")
os.makedirs(study)
base = sorted((sample, s["K0"]["value"]) for _, sample, s, _ in table.runs(study, os.path.join(runs, "3-sandstone-soften")))
if base != [("s2", 0.2), ("s4", 0.4)]:
    fail("soften_front_table.py baseline samples %s, expected [('s2', 0.2), ('s4', 0.4)]" % base)
print("reproduce_layout: ensemble_report.py and soften_front_table.py read the sweep's points by sample seed")
