# SPDX-License-Identifier: GPL-3.0-or-later
"""OpenFOAM files as numpy arrays, for the tools that read a case's fields: the internal field of a volField
(ascii or binary, as the FoamFile header's `format` and `arch` say), and the mesh's points (ascii)."""
import re

import numpy as np


def _rows(text, width):
    return np.array(text.replace("(", " ").replace(")", " ").split(), dtype=float).reshape(-1, width)


def _header(data):
    """The FoamFile header's entries (format, arch, ...) of a file's bytes."""
    m = re.search(rb"FoamFile\s*\{(.*?)\}", data, re.S)
    if not m:
        return {}
    return {k.decode(): v.decode().strip('"') for k, v in re.findall(rb'(\w+)\s+("[^"]*"|[^;]*);', m.group(1))}


def _scalar_bytes(header, path):
    arch = header.get("arch", "LSB;label=32;scalar=64")
    m = re.search(r"scalar=(\d+)", arch)
    if "LSB" not in arch or not m or m.group(1) not in ("32", "64"):
        raise ValueError(f"{path}: arch \"{arch}\": only little-endian (LSB) files of 32- or 64-bit scalars are read")
    return "<f4" if m.group(1) == "32" else "<f8"


def read_field(path):
    """The internal field of a volField: (n, 1) or (n, 3); a uniform field as one row."""
    data = open(path, "rb").read()
    header = _header(data)
    m = re.search(rb"internalField\s+uniform\s+(\([^)]*\)|[^;]+);", data)
    if m:
        return np.array([float(v) for v in m.group(1).decode().strip("()").split()])[None, :]
    if header.get("format") == "binary":
        m = re.search(rb"internalField\s+nonuniform\s+List<(\w+)>\s*(\d+)\s*\(", data)
        if not m:
            raise ValueError(f"{path}: no binary internalField")
        width, n = (3 if m.group(1) == b"vector" else 1), int(m.group(2))
        dtype = np.dtype(_scalar_bytes(header, path))
        end = m.end() + n * width * dtype.itemsize
        if len(data) < end + 1 or data[end:end + 1] != b")":
            raise ValueError(f"{path}: the binary list of {n} values is cut short or malformed")
        return np.frombuffer(data[m.end():end], dtype=dtype).astype(float).reshape(n, width)
    m = re.search(r"internalField\s+nonuniform\s+List<(\w+)>\s*(\d+)\s*\((.*?)\)\s*;", data.decode(), re.S)
    if not m:
        raise ValueError(f"{path}: no internalField of a uniform value or a list")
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
