# SPDX-License-Identifier: GPL-3.0-or-later
"""OpenFOAM files as numpy arrays, for the tools that read a case's fields: the internal field of a volField and
the mesh's points, ascii or binary as the FoamFile header's `format` and `arch` say, and a mesh's cell count."""
import re

import numpy as np

# the components of each of OpenFOAM's field types
WIDTH = {"scalar": 1, "vector": 3, "sphericalTensor": 1, "symmTensor": 6, "tensor": 9}


def _header(data):
    """The FoamFile header's entries (format, arch, note, ...) of a file's bytes."""
    m = re.search(rb"FoamFile\s*\{(.*?)\}", data, re.S)
    if not m:
        return {}
    return {k.decode(): v.decode().strip('"') for k, v in re.findall(rb'(\w+)\s+("[^"]*"|[^;]*);', m.group(1))}


def _scalar_type(header, path):
    arch = header.get("arch", "LSB;label=32;scalar=64")
    m = re.search(r"scalar=(\d+)", arch)
    if "LSB" not in arch or not m or m.group(1) not in ("32", "64"):
        raise ValueError(f"{path}: arch \"{arch}\": expected a little-endian (LSB) file of 32- or 64-bit scalars")
    return np.dtype("<f4" if m.group(1) == "32" else "<f8")


def _list(data, start, n, width, header, path, what):
    """The list of n rows of `width` scalars whose opening parenthesis ends at `start`, ascii or binary."""
    if header.get("format") == "binary":
        dtype = _scalar_type(header, path)
        end = start + n * width * dtype.itemsize
        if data[end:end + 1] != b")":
            raise ValueError(f"{path}: {what}: expected {n} binary rows of {width} scalars and a ')' after them")
        return np.frombuffer(data[start:end], dtype=dtype).astype(float).reshape(n, width)
    # ascii: the numbers up to the list's own closing parenthesis (the rows' parentheses aside)
    numbers, depth = [], 0
    for token in re.finditer(r"\(|\)|[^\s()]+", data[start:].decode(errors="replace")):
        if token.group() == "(":
            depth += 1
        elif token.group() == ")":
            if depth == 0:
                break
            depth -= 1
        else:
            numbers.append(token.group())
    try:
        values = np.array(numbers, dtype=float)
    except ValueError:
        raise ValueError(f"{path}: {what}: expected {n} ascii rows of {width} numbers, found other words") from None
    if len(values) != n * width:
        raise ValueError(f"{path}: {what}: {len(values)} ascii numbers where {n} rows of {width} were expected")
    return values.reshape(n, width)


def read_field(path):
    """The internal field of a volField: (n, width); a uniform field as one row."""
    data = open(path, "rb").read()
    header = _header(data)
    m = re.search(rb"internalField\s+uniform\s+(\([^)]*\)|[^;]+);", data)
    if m:
        return np.array([float(v) for v in m.group(1).decode().strip("()").split()])[None, :]
    m = re.search(rb"internalField\s+nonuniform\s+List<(\w+)>\s*(\d+)\s*\(", data)
    if not m or m.group(1).decode() not in WIDTH:
        raise ValueError(f"{path}: internalField: expected 'uniform VALUE' or 'nonuniform List<TYPE> N (...)' of "
                         f"one of {', '.join(WIDTH)}")
    return _list(data, m.end(), int(m.group(2)), WIDTH[m.group(1).decode()], header, path, "internalField")


def read_points(path):
    """The points (n, 3) of a constant/polyMesh/points."""
    data = open(path, "rb").read()
    header = _header(data)
    body = data.index(b"}", data.index(b"FoamFile")) + 1 if b"FoamFile" in data else 0
    m = re.compile(rb"\s*(?://[^\n]*\s*|/\*.*?\*/\s*)*(\d+)\s*\(", re.S).match(data, body)
    if not m:
        raise ValueError(f"{path}: expected a list of points 'N (...)' after the header")
    return _list(data, m.end(), int(m.group(1)), 3, header, path, "points")


def cell_count(owner):
    """The number of cells of a mesh from its constant/polyMesh/owner's header note (nCells:N)."""
    m = re.search(r"nCells:\s*(\d+)", _header(open(owner, "rb").read()).get("note", ""))
    if not m:
        raise ValueError(f"{owner}: FoamFile note: expected 'nCells:N' (OpenFOAM writes it in every owner file)")
    return int(m.group(1))
