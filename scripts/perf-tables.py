#!/usr/bin/env python3
"""Markdown tables from the perf_step example's RESULT lines (scripts/perf-matrix.sh,
scripts/perf-features.sh). Usage: perf-tables.py matrix|features FILE.jsonl"""
import json
import statistics
import sys

PHASES = ["neighbours", "summation", "eos_aux", "evaluate", "compatible", "update"]


def load(path):
    with open(path) as f:
        return [json.loads(l) for l in f if l.strip()]


def matrix(rows):
    print("| formulation | D | scene | particles | threads | steps | s/step | core-µs (wall × thr) | CPU-µs | entries/row | arrays B/p | peak RSS B/p |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(
            f"| {r['formulation']} | {r['dim']} | {r['scene']} | {r['particles']} | {r['threads']} | {r['steps']} "
            f"| {r['wall_s'] / r['steps']:.3f} | {r['core_us']:.2f} | {r['cpu_us']:.2f} | {r['row_entries']:.0f} "
            f"| {r['arrays_b_per_particle']:.0f} | {r['peak_rss_b_per_particle']:.0f} |"
        )
    print()
    # Thread scaling: same formulation, dim, scene, particles at 1 and 2 threads.
    print("| formulation | D | particles | s/step 1 thread | s/step 2 threads | speed-up |")
    print("|---|---|---|---|---|---|")
    key = lambda r: (r["formulation"], r["dim"], r["scene"], r["particles"])
    by = {}
    for r in rows:
        by.setdefault(key(r), {})[r["threads"]] = r
    for k, v in by.items():
        if 1 in v and 2 in v:
            a, b = v[1]["wall_s"] / v[1]["steps"], v[2]["wall_s"] / v[2]["steps"]
            print(f"| {k[0]} | {k[1]} | {k[3]} | {a:.4f} | {b:.4f} | {a / b:.2f} |")
    print()
    # Phase split of the largest 2-thread fluid run per formulation and dimension.
    print("| formulation | D | particles | " + " | ".join(PHASES) + " |")
    print("|---|---|---|" + "---|" * len(PHASES))
    best = {}
    for r in rows:
        if r["scene"] == "fluid" and r["threads"] == 2:
            k = (r["formulation"], r["dim"])
            if k not in best or r["particles"] > best[k]["particles"]:
                best[k] = r
    for k, r in sorted(best.items()):
        tot = sum(r[f"phase_{p}_s"] for p in PHASES)
        cells = " | ".join(f"{100 * r[f'phase_{p}_s'] / tot:.0f} %" for p in PHASES)
        print(f"| {k[0]} | {k[1]} | {r['particles']} | {cells} |")
    print()
    # Memory by part.
    parts = ["particles", "integrator", "thermo", "neighbour_table", "search", "formulation"]
    print("| formulation | D | scene | particles | " + " | ".join(parts) + " | total | peak RSS |")
    print("|---|---|---|---|" + "---|" * (len(parts) + 2))
    seen = set()
    for r in rows:
        k = (r["formulation"], r["dim"], r["scene"])
        if r["particles"] < 50000 or r["particles"] > 200000 or k in seen:
            continue
        seen.add(k)
        cells = " | ".join(f"{r.get('mem_' + p, 0):.0f}" for p in parts)
        print(f"| {k[0]} | {k[1]} | {k[2]} | {r['particles']} | {cells} | {r['arrays_b_per_particle']:.0f} | {r['peak_rss_b_per_particle']:.0f} |")


def full_build(r):
    return r["strength_code"] and r["interface_code"] and r["body_forces"]


def features(rows):
    fluid = [r for r in rows if r["scene"] == "fluid"]
    print("| formulation | compiled in | runs | CPU-µs per particle-step: median | min | max | instructions (median) |")
    print("|---|---|---|---|---|---|---|")
    groups = {}
    for r in fluid:
        groups.setdefault((r["formulation"], full_build(r)), []).append(r)
    med = {}
    for (f, full), v in groups.items():
        cpu = [r["cpu_us"] for r in v]
        ins = [r["instructions"] for r in v if r.get("instructions")]
        med[(f, full)] = (statistics.median(cpu), statistics.median(ins) if ins else None)
        what = "strength + interface + body forces" if full else "none of them"
        ins_s = f"{statistics.median(ins):.4e}" if ins else "n/a"
        print(f"| {f} | {what} | {len(v)} | {statistics.median(cpu):.3f} | {min(cpu):.3f} | {max(cpu):.3f} | {ins_s} |")
    print()
    # Paired ratios: the runs alternate in/out, so each compiled-in run is paired with the
    # compiled-out run right after it (same machine state as nearly as a shared host allows).
    for f in ["sph", "psph", "fsisph"]:
        seq = [r for r in fluid if r["formulation"] == f]
        pairs = [a["cpu_us"] / b["cpu_us"] for a, b in zip(seq, seq[1:]) if full_build(a) and not full_build(b)]
        if (f, True) in med and (f, False) in med and pairs:
            d = med[(f, True)][0] / med[(f, False)][0] - 1
            line = (
                f"- {f}: compiled-in / compiled-out: CPU time, ratio of medians {1 + d:.3f} ({100 * d:+.1f} %), "
                f"paired ratios median {statistics.median(pairs):.3f}, range {min(pairs):.3f}–{max(pairs):.3f} ({len(pairs)} pairs)"
            )
            lo_in = min(r["cpu_us"] for r in groups[(f, True)])
            lo_out = min(r["cpu_us"] for r in groups[(f, False)])
            line += f"; ratio of minima {lo_in / lo_out:.3f} ({100 * (lo_in / lo_out - 1):+.1f} %)"
            if med[(f, True)][1] and med[(f, False)][1]:
                q = med[(f, True)][1] / med[(f, False)][1] - 1
                line += f"; instructions {100 * q:+.2f} %"
            print(line)
    two = [r for r in rows if r["scene"] == "two" and r["formulation"] == "fsisph"]
    one = [r for r in fluid if r["formulation"] == "fsisph" and full_build(r)]
    if two and one:
        print()
        print("| FSISPH scene | runs | CPU-µs median | min | max | instructions (median) |")
        print("|---|---|---|---|---|---|")
        for name, v in [("one material", one), ("two materials (band)", two)]:
            cpu = [r["cpu_us"] for r in v]
            ins = [r["instructions"] for r in v if r.get("instructions")]
            ins_s = f"{statistics.median(ins):.4e}" if ins else "n/a"
            print(f"| {name} | {len(v)} | {statistics.median(cpu):.3f} | {min(cpu):.3f} | {max(cpu):.3f} | {ins_s} |")


if __name__ == "__main__":
    mode, path = sys.argv[1], sys.argv[2]
    {"matrix": matrix, "features": features}[mode](load(path))
