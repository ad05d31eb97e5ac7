"""The wall time per CFD step of each part of a coupled run, from its timing file
(postProcessing/timing/0/timing.dat: cumulative wall seconds per part at each write time), between its first and
last rows: the steps up to the first write time (the set-up) are left out."""
import numpy as np


def per_step(case):
    """(first step, last step, {part: wall seconds per CFD step between them}) of the run in folder `case`."""
    path = f"{case}/postProcessing/timing/0/timing.dat"
    with open(path) as f:
        names = f.read().splitlines()[1].lstrip("# ").split()[2:]
    rows = np.loadtxt(path, ndmin=2)
    first, last = rows[0], rows[-1]
    return int(first[1]), int(last[1]), dict(zip(names, (last[2:] - first[2:]) / (last[1] - first[1])))
