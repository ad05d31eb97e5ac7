#!/usr/bin/env python3
"""The scaling model of the coupled step (scripts/bench-model; issue 15, goal 4).

    scaling_model.py counts --work W --case NAME --base DIR --warm N --steps N --out counts.json
    scaling_model.py times  --work W --case NAME --steps N --pingpong JSON --out times.json
    scaling_model.py model  --dir DIR [--command TEXT]

`counts` reads the MPI call counts (tools/mpi-counts.c) of the runs of WARM and WARM + STEPS CFD steps on 2, 4 and
8 ranks and keeps, per rank count, their difference per CFD step, each count the largest over the ranks, with the
bridge's own share from its traffic file; `times` keeps the parts' wall seconds per CFD step of the 1- and 2-rank
runs (the bridge's timing file, after the warm-up; medians over rounds of the two in turn) and the ping-pong's latency and bandwidth; `model` writes
scaling-model.md and scaling-model.json from both.

The model, per CFD step on P ranks:

    T(P) = imbalance(P) x C(1) / P + sum over kinds of call of calls(P) x cost(kind, P)

C(1) is the 1-rank run's time of each part (compute only: nothing to exchange on one rank). The fluid's time and
the averaging's go with the cells, LAMMPS's and the rest of the bridge's with the grains; both are spread over
the bed's columns alike (the cases' grains are laterally uniform), so imbalance(P) is the most loaded rank's
columns over the mean. A point-to-point message costs alpha + bytes / beta; an allreduce, reduce, broadcast,
scan or barrier ceil(log2 P) alpha + bytes / beta (recursive doubling); an all-to-all (P - 1) alpha + bytes /
beta (pairwise). On this machine alpha, beta and the 2-rank allreduce are the ping-pong's.
"""
import argparse
import glob
import json
import math
import os
import re
import statistics
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import timing_split  # noqa: E402

RANKS = (2, 4, 8)
# The collectives whose cost grows as log2 P (recursive doubling or a tree) and those that talk to every rank.
TREE = ("allreduce", "reduce", "bcast", "barrier", "scan", "exscan", "iallreduce", "ibcast", "ibarrier",
        "reduce_scatter", "allgather", "allgatherv", "gather", "gatherv", "scatter", "scatterv")
ALL_TO_ALL = ("alltoall", "alltoallv", "ialltoall", "ialltoallv")
BRIDGE_STEP_PARTS = ("routing", "location", "averaging", "closures", "fix_exchange")
# The cluster the prediction assumes (stated in the report): per-message latency between nodes, the bandwidth a
# rank gets when all ranks of a node exchange at once (a 100 Gb/s link shared by 12 ranks), and cores as fast as
# this machine's.
CLUSTER = {"latency_s": 2e-6, "bandwidth_B_s": 1.0e9}
PREDICT_RANKS = (64, 128, 512)
PERIOD_S = 5.0
# Bytes the snapshot gathers to rank 0 per grain at a write time (the grains, their contacts and the cells;
# README's scaling table: 51.7 MB from the rank holding half of Case 1's 256,000 grains), and write times per
# period (writeInterval 0.05 s).
SNAPSHOT_B_PER_GRAIN = 404.0
WRITES_PER_PERIOD = 100


def read_counts(path):
    with open(path) as f:
        return {k: float(v) for k, v in (line.split() for line in f if line.strip())}


def traffic_cumulative(path):
    """{rank: {column: count since the start}} at the traffic file's last write time (its rows average per step)."""
    lines = open(path).read().splitlines()
    names = [line for line in lines if line.startswith("# time ")][0][2:].split()
    rows = {}
    for line in lines:
        if line.startswith("#") or not line.strip():
            continue
        cols = line.split()
        if cols[2] != "max":
            rows[int(cols[2])] = (int(cols[1]), dict(zip(names[3:], map(float, cols[3:]))))
    return {rank: {k: v * steps for k, v in row.items() if k != "heap_peak"} for rank, (steps, row) in rows.items()}


def case_geometry(base):
    """Cells (nx, ny, nz), grains, CFD step and DEM sub-steps of the case in folder `base`."""
    mesh = open(f"{base}/system/blockMeshDict").read()
    nx, ny, nz = (int(x) for x in re.search(r"hex\s*\([^)]*\)\s*\((\d+)\s+(\d+)\s+(\d+)\)", mesh).groups())
    grains = int(re.search(r"^\s*(\d+)\s+atoms", open(f"{base}/bed.data").read(), re.M).group(1))
    dt = float(re.search(r"^\s*deltaT\s+([^;\s]+)", open(f"{base}/system/controlDict").read(), re.M).group(1))
    dem = float(re.search(r"^\s*timestep\s+(\S+)", open(f"{base}/in.lammps").read(), re.M).group(1))
    return {"cells": [nx, ny, nz], "grains": grains, "cfd_step_s": dt, "dem_substeps": round(dt / dem)}


def update_json(path, case, value):
    data = json.load(open(path)) if os.path.exists(path) else {}
    data[case] = value
    with open(path, "w") as f:
        json.dump(data, f, indent=1)


def counts_stage(a):
    per_ranks = {}
    for n in RANKS:
        short, long_ = (f"{a.work}/counts-{a.case}-{n}-{k}" for k in (a.warm, a.warm + a.steps))
        done = [int(open(f"{d}/steps").read()) for d in (short, long_)]
        if done != [a.warm, a.warm + a.steps]:
            raise SystemExit(f"scaling_model: the runs on {n} ranks did {done} CFD steps, not "
                             f"{[a.warm, a.warm + a.steps]}")
        ranks = sorted(int(p.rsplit(".", 1)[1]) for p in glob.glob(f"{long_}/counts.*"))
        if ranks != list(range(n)):
            raise SystemExit(f"scaling_model: {long_} has the counts of ranks {ranks}, not 0..{n - 1}")
        diff = []
        for r in ranks:
            s, lg = read_counts(f"{short}/counts.{r}"), read_counts(f"{long_}/counts.{r}")
            diff.append({k: (lg.get(k, 0.0) - s.get(k, 0.0)) / a.steps for k in set(s) | set(lg)})
        bridge_s, bridge_l = traffic_cumulative(f"{short}/traffic.dat"), traffic_cumulative(f"{long_}/traffic.dat")
        bridge = [{k: (bridge_l[r][k] - bridge_s[r][k]) / a.steps for k in bridge_l[r]} for r in ranks]
        keys = sorted(set().union(*diff))
        per_ranks[str(n)] = {
            "all": {k: max(d.get(k, 0.0) for d in diff) for k in keys},
            "bridge_step": {f"{part}_{what}": max(b.get(f"{part}_{what}", 0.0) for b in bridge)
                            for part in BRIDGE_STEP_PARTS for what in ("messages", "bytes_sent", "collectives")},
        }
    update_json(a.out, a.case, {"geometry": case_geometry(a.base), "warm": a.warm, "steps": a.steps,
                                "per_ranks": per_ranks})


def times_stage(a):
    value = {"pingpong": json.loads(a.pingpong), "steps": a.steps, "rounds": a.rounds}
    for n in (1, 2):
        rounds = []
        for k in range(1, a.rounds + 1):
            first, last, seconds = timing_split.per_step(f"{a.work}/{a.case}-time-{n}-{k}")
            if last - first != a.steps:
                raise SystemExit(f"scaling_model: the {n}-rank run's timing rows span {last - first} steps, "
                                 f"not {a.steps}")
            rounds.append(seconds)
        # each part's median over the rounds, and the rounds' totals
        value[str(n)] = {part: statistics.median(r[part] for r in rounds) for part in rounds[0]}
        value[f"{n}_round_totals"] = [sum(r.values()) for r in rounds]
    update_json(a.out, a.case, value)


def collective_cost(kind, calls, nbytes, ranks, net, allreduce_s=None):
    """Seconds per step of `calls` collectives of one kind carrying `nbytes` per step from a rank."""
    if calls == 0:
        return 0.0
    if kind in ALL_TO_ALL:
        return calls * (ranks - 1) * net["latency_s"] + nbytes / net["bandwidth_B_s"]
    if kind in ("allgather", "allgatherv"):  # every rank receives every other rank's share
        return calls * math.ceil(math.log2(ranks)) * net["latency_s"] + (ranks - 1) * nbytes / net["bandwidth_B_s"]
    if allreduce_s is not None and kind in ("allreduce", "iallreduce"):
        return calls * allreduce_s + nbytes / net["bandwidth_B_s"]
    return calls * math.ceil(math.log2(ranks)) * net["latency_s"] + nbytes / net["bandwidth_B_s"]


def communication(counts, ranks, net, allreduce_s=None):
    """{kind: seconds per step} of the counted calls of one rank on `ranks` ranks."""
    cost = {"point-to-point": counts.get("p2p_messages", 0.0) * net["latency_s"]
            + counts.get("p2p_bytes", 0.0) / net["bandwidth_B_s"]}
    for key, calls in counts.items():
        if key.endswith("_calls"):
            kind = key[:-len("_calls")]
            cost[kind] = collective_cost(kind, calls, counts.get(f"{kind}_bytes", 0.0), ranks, net, allreduce_s)
    return cost


def best_decomposition(nx, nz, ranks):
    """(Px, Pz, imbalance): the split of the nx x nz columns over Px x Pz ranks (each a block of whole columns, as
    OpenFOAM's simple method and LAMMPS's brick make) whose most loaded rank has the fewest columns; of those, the
    one with the shortest lateral boundary, then the most ranks along x."""
    best = None
    for px in range(1, ranks + 1):
        if ranks % px:
            continue
        pz = ranks // px
        if px > nx or pz > nz:
            continue
        most = math.ceil(nx / px) * math.ceil(nz / pz)
        key = (most, lateral_boundary(nx, nz, px, pz), -px)
        if best is None or key < best[0]:
            best = (key, px, pz, most * ranks / (nx * nz))
    if best is None:
        raise ValueError(f"{ranks} ranks cannot each hold a column of a {nx} x {nz} bed")
    return best[1], best[2], best[3]


def lateral_boundary(nx, nz, px, pz):
    """A block's processor faces across x and z per cell of height, over two: nz / Pz where x is split, nx / Px
    where z is."""
    return (nz / pz if px > 1 else 0.0) + (nx / px if pz > 1 else 0.0)


def scaled_counts(counts8, nx, ny, nz, px, pz):
    """The counts of a rank of a Px x Pz split, from those of the slabs (8 1 1): point-to-point messages double
    (four side neighbours instead of two, for OpenFOAM's processor faces and LAMMPS's swaps alike); the bytes go
    with the rank's lateral boundary (its halo faces and ghost grains), 2 ny nz faces for a slab and
    2 ny (nz / Pz + nx / Px) for a block; the collectives are as many per step."""
    c = dict(counts8)
    sides = 2 if px > 1 and pz > 1 else 1
    c["p2p_messages"] = counts8.get("p2p_messages", 0.0) * sides
    c["p2p_bytes"] = counts8.get("p2p_bytes", 0.0) * lateral_boundary(nx, nz, px, pz) / nz
    return c


def model_stage(a):
    counts, times = (json.load(open(f"{a.dir}/{f}.json")) for f in ("counts", "times"))
    report = {"cluster": CLUSTER, "cases": {}}
    lines = []
    for case in sorted(set(counts) & set(times)):
        geo, t = counts[case]["geometry"], times[case]
        nx, ny, nz = geo["cells"]
        one, two = t["1"], t["2"]
        here = {"latency_s": t["pingpong"]["latency_s"], "bandwidth_B_s": t["pingpong"]["bandwidth_B_s"]}
        c2 = counts[case]["per_ranks"]["2"]["all"]
        comm2 = communication(c2, 2, here, t["pingpong"]["allreduce_s"])
        _, _, imbalance2 = best_decomposition(nx, nz, 2)
        compute1 = sum(one.values())
        predicted2 = imbalance2 * compute1 / 2 + sum(comm2.values())
        measured2 = sum(two.values())
        entry = {
            "measured_1_s": compute1, "model_1_s": compute1,
            "measured_2_s": measured2, "model_2_s": predicted2, "model_2_over_measured": predicted2 / measured2,
            "parts_1_s": one, "parts_2_s": two, "communication_2_s": comm2,
        }
        if case == "case1":
            per_period = []
            for p in PREDICT_RANKS:
                px, pz, imbalance = best_decomposition(nx, nz, p)
                cp = scaled_counts(counts[case]["per_ranks"]["8"]["all"], nx, ny, nz, px, pz)
                comm = communication(cp, p, CLUSTER)
                compute = imbalance * compute1 / p
                step = compute + sum(comm.values())
                # the compute as slow as this machine's 2 ranks were against the model (their shared memory
                # bandwidth, the waits): the same loss on every rank
                slow_step = compute / min(1.0, entry["model_2_over_measured"]) + sum(comm.values())
                steps = PERIOD_S / geo["cfd_step_s"]
                writes = WRITES_PER_PERIOD * SNAPSHOT_B_PER_GRAIN * geo["grains"] / CLUSTER["bandwidth_B_s"]
                per_period.append({
                    "ranks": p, "split": [px, 1, pz], "imbalance": imbalance,
                    "compute_s_per_step": compute, "communication_s_per_step": comm,
                    "step_s": step, "step_with_2_rank_loss_s": slow_step, "snapshot_gathers_s_per_period": writes,
                    "period_h": (step * steps + writes) / 3600,
                    "period_with_2_rank_loss_h": (slow_step * steps + writes) / 3600,
                })
            entry["prediction"] = per_period
        report["cases"][case] = entry
    with open(f"{a.dir}/scaling-model.json", "w") as f:
        json.dump(report, f, indent=1)
    lines.append(markdown(report, counts, times, a.command))
    with open(f"{a.dir}/scaling-model.md", "w") as f:
        f.write("\n".join(lines))
    print("\n".join(lines))


def markdown(report, counts, times, command):
    out = [f"# The coupled step's scaling model\n\nWritten by `tools/scaling_model.py`; rerun: `{command}` "
           "(the counts stage may share the cores; the times stage must not).\n",
           "## The model against this machine's runs (wall seconds per CFD step)\n",
           "| case | 1 rank measured | 2 ranks measured | 2 ranks model | model / measured | its communication "
           "at 2 ranks |", "| --- | --- | --- | --- | --- | --- |"]
    for case, e in report["cases"].items():
        out.append(f"| {case} | {e['measured_1_s']:.3f} | {e['measured_2_s']:.3f} | {e['model_2_s']:.3f} | "
                   f"{e['model_2_over_measured']:.2f} | {sum(e['communication_2_s'].values()) * 1e3:.1f} ms |")
    rounds = {case: t.get("rounds", 1) for case, t in times.items()}
    out.append("\nThe 1-rank figure is the model's by construction (its compute is the 1-rank run's). Measured in "
               + ", ".join(f"{r} round(s) of 1 and 2 ranks in turn ({case})" for case, r in rounds.items())
               + ", medians. Parts (s per CFD step, 1 rank / 2 ranks):\n")
    for case, e in report["cases"].items():
        out.append(f"- {case}: " + ", ".join(f"{k} {e['parts_1_s'][k]:.4f} / {e['parts_2_s'][k]:.4f}"
                                              for k in e["parts_1_s"]))
    pp = next(iter(times.values()))["pingpong"]
    out.append(f"\nThis machine's MPI between its 2 ranks (`build/bin/sedi-mpi-pingpong`): latency "
               f"{pp['latency_s'] * 1e6:.2f} us, bandwidth {pp['bandwidth_B_s'] / 1e9:.2f} GB/s, an 8-byte allreduce "
               f"{pp['allreduce_s'] * 1e6:.2f} us.\n")
    out.append("## What a rank sends per CFD step (each count the largest over the ranks; all of OpenFOAM's, LAMMPS's "
               "and the bridge's MPI calls, counted by tools/mpi-counts.c)\n")
    out.append("| case | ranks | point-to-point messages / MB | allreduces | other collectives (calls) | the bridge's "
               "own messages / MB / collectives |")
    out.append("| --- | --- | --- | --- | --- | --- |")
    for case in report["cases"]:
        for n, c in counts[case]["per_ranks"].items():
            a = c["all"]
            others = ", ".join(f"{k[:-6]} {v:.1f}" for k, v in sorted(a.items())
                               if k.endswith("_calls") and k not in ("allreduce_calls",) and v > 0)
            b = c["bridge_step"]
            bm = sum(b[f"{p}_messages"] for p in BRIDGE_STEP_PARTS)
            bb = sum(b[f"{p}_bytes_sent"] for p in BRIDGE_STEP_PARTS)
            bc = sum(b[f"{p}_collectives"] for p in BRIDGE_STEP_PARTS)
            out.append(f"| {case} | {n} | {a.get('p2p_messages', 0):.0f} / {a.get('p2p_bytes', 0) / 1e6:.2f} | "
                       f"{a.get('allreduce_calls', 0):.0f} | {others or '-'} | {bm:.0f} / {bb / 1e6:.2f} / {bc:.0f} |")
    if "case1" in report["cases"] and "prediction" in report["cases"]["case1"]:
        out.append("\n## The full Case 1 on a cluster (predicted)\n")
        out.append("| cores | split (x y z) | imbalance | compute per step | communication per step | step | "
                   "wall time per period | with the 2-rank runs' loss |")
        out.append("| --- | --- | --- | --- | --- | --- | --- | --- |")
        for p in report["cases"]["case1"]["prediction"]:
            comm = sum(p["communication_s_per_step"].values())
            out.append(f"| {p['ranks']} | {' '.join(map(str, p['split']))} | {p['imbalance']:.2f} | "
                       f"{p['compute_s_per_step'] * 1e3:.0f} ms | {comm * 1e3:.1f} ms | {p['step_s'] * 1e3:.0f} ms | "
                       f"{p['period_h']:.2f} h | {p['period_with_2_rank_loss_h']:.2f} h |")
        biggest = max(report["cases"]["case1"]["prediction"][-1]["communication_s_per_step"].items(),
                      key=lambda kv: kv[1])
        out.append(f"\nAt {PREDICT_RANKS[-1]} cores the largest communication term is {biggest[0]} "
                   f"({biggest[1] * 1e3:.1f} ms per step). The last column divides the compute by the model's "
                   "ratio on this machine's 2 ranks (what they lost beyond the model: shared memory bandwidth, waits "
                   "at the collectives).")
        out.append(f"""
Assumptions: cores as fast as this machine's (the 1-rank run's compute, divided over the ranks); the bed's
columns split in blocks of whole columns in x and z, never in y (the grains lie in the bottom 7% of the height:
a split in y would leave most ranks without grains), OpenFOAM and LAMMPS alike; a latency of
{CLUSTER['latency_s'] * 1e6:g} us a message and {CLUSTER['bandwidth_B_s'] / 1e9:g} GB/s a rank (a 100 Gb/s link
shared by 12 ranks exchanging at once); the counts of the 8-rank slabs, with twice the messages (four side
neighbours) and the bytes of the block's lateral boundary; allreduces and the like in ceil(log2 P) latencies,
all-to-alls in P - 1; the solvers' iterations as many as on 8 ranks (a block-local preconditioner takes more on
more ranks); no time lost waiting for the slowest rank beyond the columns' imbalance; {WRITES_PER_PERIOD} snapshot gathers a period of {SNAPSHOT_B_PER_GRAIN:g} B a grain into rank 0.
""")
    return "\n".join(out)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="stage", required=True)
    c = sub.add_parser("counts")
    for name in ("--work", "--case", "--base", "--out"):
        c.add_argument(name, required=True)
    c.add_argument("--warm", type=int, required=True)
    c.add_argument("--steps", type=int, required=True)
    t = sub.add_parser("times")
    for name in ("--work", "--case", "--pingpong", "--out"):
        t.add_argument(name, required=True)
    t.add_argument("--steps", type=int, required=True)
    t.add_argument("--rounds", type=int, default=1)
    m = sub.add_parser("model")
    m.add_argument("--dir", required=True)
    m.add_argument("--command", default="scripts/bench-model")
    a = p.parse_args()
    {"counts": counts_stage, "times": times_stage, "model": model_stage}[a.stage](a)


if __name__ == "__main__":
    main()
