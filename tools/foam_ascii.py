# SPDX-License-Identifier: GPL-3.0-or-later
"""Ascii OpenFOAM files as numpy arrays, for the tools that read a case's fields (writeFormat ascii): the internal
field of a volField, and the mesh's points."""
import re

import numpy as np


def _rows(text, width):
    return np.array(text.replace("(", " ").replace(")", " ").split(), dtype=float).reshape(-1, width)


def read_field(path):
    """The internal field of an ascii volField: (n, 1) or (n, 3); a uniform field as one row."""
    text = open(path).read()
    m = re.search(r"internalField\s+uniform\s+(\([^)]*\)|[^;]+);", text)
    if m:
        return np.array([float(v) for v in m.group(1).strip("()").split()])[None, :]
    m = re.search(r"internalField\s+nonuniform\s+List<(\w+)>\s*(\d+)\s*\((.*?)\)\s*;", text, re.S)
    if not m:
        raise ValueError(f"{path}: no ascii internalField (is writeFormat ascii?)")
    values = _rows(m.group(3), 3 if m.group(1) == "vector" else 1)
    if len(values) != int(m.group(2)):
        raise ValueError(f"{path}: {len(values)} values where the list says {m.group(2)}")
    return values


def read_points(path):
    """The points (n, 3) of an ascii constant/polyMesh/points."""
    text = open(path).read()
    body = text[text.index("}", text.index("FoamFile")) + 1:]
    m = re.search(r"(\d+)\s*\((.*)\)", body, re.S)
    if not m:
        raise ValueError(f"{path}: no ascii list of points")
    return _rows(m.group(2), 3)
