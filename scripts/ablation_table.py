#!/usr/bin/env python3
"""One table row per ablation variant (scripts/run_ablations.sh): generated-grasp metrics from
OUT/<variant>/eval/metrics.json and GSR / DR from OUT/<variant>/declutter/summary.csv.
Writes OUT/ablations.md and OUT/ablations.csv and prints the markdown."""
import csv
import json
import os
import sys

COLUMNS = [
    ("success", "generated success %"),
    ("top10", "top-10 success %"),
    ("acc05", "accuracy @ 0.5 %"),
    ("ece", "ECE"),
    ("packed_gsr", "packed GSR"),
    ("packed_dr", "packed DR"),
    ("pile_gsr", "pile GSR"),
    ("pile_dr", "pile DR"),
]


def row_for(out, variant):
    row = {"variant": variant}
    metrics = os.path.join(out, variant, "eval", "metrics.json")
    if os.path.exists(metrics):
        with open(metrics) as f:
            ldm = json.load(f)["samplers"]["ldm"]
        row["success"] = "%.1f" % (100 * ldm["success_rate"])
        row["top10"] = "%.1f" % (100 * ldm["top_10_success_rate"])
        row["acc05"] = "%.1f" % (100 * ldm["accuracy_at_0.5"])
        row["ece"] = "%.3f" % ldm["ece"]
    summary = os.path.join(out, variant, "declutter", "summary.csv")
    if os.path.exists(summary):
        with open(summary) as f:
            for r in csv.DictReader(f):
                if r["noise"] != "dex":
                    continue
                for scene in ("packed", "pile"):
                    for m in ("GSR", "DR"):
                        key = "%s_%s" % (scene, m.lower())
                        row[key] = "%.1f ± %.1f" % (float(r["%s_%s" % (scene, m)]),
                                                    float(r["%s_%s_std" % (scene, m)]))
    return row


def main():
    if len(sys.argv) < 3:
        sys.exit("usage: ablation_table.py OUT_DIR VARIANT...")
    out, variants = sys.argv[1], sys.argv[2:]
    rows = [row_for(out, v) for v in variants]
    header = ["variant"] + [title for _, title in COLUMNS]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for r in rows:
        lines.append("| " + " | ".join([r["variant"]] + [r.get(k, "–") for k, _ in COLUMNS]) + " |")
    md = "\n".join(lines) + "\n"
    with open(os.path.join(out, "ablations.md"), "w") as f:
        f.write(md)
    with open(os.path.join(out, "ablations.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["variant"] + [k for k, _ in COLUMNS])
        for r in rows:
            w.writerow([r["variant"]] + [r.get(k, "") for k, _ in COLUMNS])
    print(md, end="")


if __name__ == "__main__":
    main()
