"""Shared helpers of the integration tests: they run the real sediFoamRs, hosting the real LAMMPS, on copies of
the shipped cases. The build comes from scripts/install (scripts/test runs it first)."""
import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

TOP = Path(__file__).resolve().parents[1]
BIN = TOP / "build" / "bin"


def case_env():
    env = dict(os.environ)
    env["WM_PROJECT_DIR"] = "/usr/share/openfoam"
    env["PATH"] = f"{BIN}:{env['PATH']}"
    env["SEDIFOAM_TOP"] = str(TOP)
    env["SEDIFOAM_MPIRUN"] = " ".join(mpirun(1)[:-2])
    env["OMP_NUM_THREADS"] = "1"
    env["OMPI_MCA_rmaps_base_oversubscribe"] = "1"
    return env


def mpirun(np_):
    root = ["--allow-run-as-root"] if os.getuid() == 0 else []
    return ["mpirun", *root, "--oversubscribe", "-np", str(np_)]


def run(cmd, cwd, check=True, timeout=600):
    """Run a command in a case folder; returns (exit code, combined output)."""
    p = subprocess.run(cmd, cwd=cwd, env=case_env(), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                       text=True, timeout=timeout)
    if check and p.returncode != 0:
        raise AssertionError(f"{' '.join(map(str, cmd))} failed ({p.returncode}) in {cwd}:\n{p.stdout[-4000:]}")
    return p.returncode, p.stdout


def copy_case(name, dest):
    """A fresh copy of cases/<name> at dest, with its mesh made."""
    shutil.copytree(TOP / "cases" / name, dest)
    run(["blockMesh"], dest)
    return dest


def set_entry(path, key, value):
    """Replace (or add) a top-level `key value;` entry in an OpenFOAM dictionary."""
    text = path.read_text()
    new, n = re.subn(rf"^(\s*){re.escape(key)}\s+[^;]*;", rf"\g<1>{key} {value};", text, flags=re.M)
    path.write_text(new if n else text + f"\n{key} {value};\n")


def cell_values(path, components=1):
    """The internal field of an ascii OpenFOAM field file: one value per cell, or `components` per cell as rows."""
    body = path.read_text().split("internalField")[1].split(";")[0]
    if "nonuniform" not in body:
        raise AssertionError(f"{path}: uniform")
    inner = body.split("(", 1)[1].rsplit(")", 1)[0]
    values = np.array(inner.replace("(", " ").replace(")", " ").split(), dtype=float)
    return values.reshape(-1, components) if components > 1 else values


def particle_table(case, start="0"):
    """The particle table a run started at time `start` wrote, as a dict of column name -> array."""
    path = case / "postProcessing" / "particles" / start / "particles.dat"
    names = path.read_text().splitlines()[1].lstrip("# ").split()
    data = np.loadtxt(path, ndmin=2)
    # Each rank writes its own particles: order the rows by time, then tag.
    data = data[np.lexsort((data[:, names.index("tag")], data[:, names.index("time")]))]
    return {n: data[:, i] for i, n in enumerate(names)}


@pytest.fixture(scope="session")
def settling_serial(tmp_path_factory):
    case = copy_case("settling", tmp_path_factory.mktemp("serial") / "settling")
    _, out = run(["sediFoamRs"], case)
    (case / "log.sediFoamRs").write_text(out)
    return case


@pytest.fixture(scope="session")
def settling_parallel(tmp_path_factory):
    case = copy_case("settling", tmp_path_factory.mktemp("parallel") / "settling")
    run(["decomposePar"], case)
    _, out = run([*mpirun(2), "sediFoamRs", "-parallel"], case)
    return case, out


def reference_drag(law="syamlal_obrien"):
    """A drag law of the independent reference script (bridge/src/closures/reference/drag_reference.py): the
    force magnitude (N) on a sphere of diameter d at fluid fraction ef and slip speed u, water."""
    return getattr(drag_reference(), law)


def drag_reference():
    """The independent reference script of the drag laws, bridge/src/closures/reference/drag_reference.py."""
    return module_from(TOP / "bridge" / "src" / "closures" / "reference" / "drag_reference.py")


def tool_module(filename):
    """A script of tools/ as a module (tools/ on the path for the modules it imports), e.g. "sheetflow-case.py"."""
    import sys
    if str(TOP / "tools") not in sys.path:
        sys.path.insert(0, str(TOP / "tools"))
    return module_from(TOP / "tools" / filename)


def module_from(path):
    """The Python file at `path` as a module (its name, hyphens as underscores, for a script's)."""
    import importlib.util
    spec = importlib.util.spec_from_file_location(path.stem.replace("-", "_"), path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
