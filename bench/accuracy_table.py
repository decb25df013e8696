#!/usr/bin/env python3
"""The Markdown table of bench/README.md from `dem-bench accuracy`'s accuracy.csv.

    bench/accuracy_table.py DIR/accuracy.csv

The first row of each swept parameter is its reference (errors 0), marked "(ref)"; a run that
stopped shows the strain it reached.
"""
import csv
import sys


def num(x, fmt):
    try:
        v = float(x)
    except ValueError:
        return "-"
    return "-" if v != v else format(v, fmt)  # NaN: not measured


def main(path):
    print("| setting | end strain (reached) | wall s | steps | crushes | peak MPa | peak err | "
          "first-crush strain | err | band centre mm | err [D] | band width mm | err [D] | "
          "front / platen | err | energy residual |")
    print("|" + "---|" * 16)
    seen = set()
    for r in csv.DictReader(open(path)):
        ref = r["parameter"] not in seen
        seen.add(r["parameter"])
        stopped = r["status"] != "completed"
        setting = f'{r["parameter"]} {r["value"]}' + (" (ref)" if ref else "") + \
            (f' ({r["status"]})' if stopped else "")
        reached = r["end_strain"] + (f' ({num(r["strain_reached"], ".4f")})' if stopped else "")
        err = (lambda k, f: "-" if ref else num(r[k], f))
        print(f'| {setting} | {reached} | {num(r["wall_s"], ".1f")} | {r["steps"]} | {r["crushes"]} | '
              f'{num(float(r["peak_Pa"]) / 1e6, ".2f")} | {err("peak_err", ".1e")} | '
              f'{num(r["crush1_strain"], ".4f")} | {err("crush1_err", ".0e")} | '
              f'{num(float(r["centre_m"]) * 1e3, ".1f")} | {err("centre_err_D", ".2f")} | '
              f'{num(float(r["width_m"]) * 1e3, ".1f")} | {err("width_err_D", ".2f")} | '
              f'{num(r["front_ratio"], ".2f")} | {err("front_err", ".2f")} | {num(r["energy_residual"], ".1e")} |')


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
