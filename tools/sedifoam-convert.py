#!/usr/bin/python3
"""Turn a SediFoam case folder into a sediFoamRs case, and say what it changed and what it could not.

    tools/sedifoam-convert.py SEDIFOAM_CASE NEW_CASE

SediFoam (lammpsFoam, on a patched OpenFOAM 2.x and a patched LAMMPS) keeps the fluid velocity in 0/Ub, the
particles' in 0/Ua and their volume fraction in 0/alpha; the densities, viscosities and the diameter in
constant/transportProperties (rhoa, rhob, nua, nub, da, Cvm, Cl); gravity in constant/g; the coupling's switches
in constant/cloudProperties; the mesh's blockMeshDict perhaps in constant/polyMesh; and its LAMMPS script beside
them. sediFoamRs (README.md, "Setting up a case") reads the fluid velocity from 0/U, a kinematic p without its
hydrostatic part, rhob and nu from transportProperties, its coupling dictionary (the same keywords where they
mean the same) and a LAMMPS script with `fix ID group fluid/drag` and no `run`. The dictionaries are read and
written with OpenFOAM's own foamDictionary, so any layout OpenFOAM reads is read. NEW_CASE/CONVERSION.md (printed
too) lists each change and each thing left for the user. The new case runs as is with `sediFoamRs` from its
folder (after blockMesh).
"""
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

TOP = Path(__file__).resolve().parents[1]
# sediFoamRs's numerics for a new case: the settling case's (second order, tight tolerances, PISO)
TEMPLATE = TOP / "cases" / "settling"

# SediFoam's cloudProperties keywords that mean the same in sediFoamRs
SAME = ["g", "diffusionSteps", "diffusionBandWidth", "maxPossibleAlpha", "particleDrag", "particlePressureGrad",
        "particleBuoyancy", "particleLift", "smoothDirection"]
# SediFoam's drag model names, as sediFoamRs's dragModel
DRAG_MODELS = {"SyamlalOBrien": "SyamlalOBrien", "GidaspowErgunWenYu": "Gidaspow", "Gidaspow": "Gidaspow",
               "DiFelice": "DiFelice", "SchillerNaumann": "SchillerNaumann", "Stokes": "Stokes",
               "Beetstra": "Beetstra"}
# keywords left out, with the reason (README.md, "Setting up a case")
DROPPED = {
    "UfSmooth": "the drag takes the fluid velocity of the grain's cell; sediFoamRs does not smooth it",
    "UpSmooth": "the particle phase is always smoothed by the averaging",
    "dragSmooth": "the particle phase is always smoothed by the averaging",
    "alphaSmooth": "the particle phase is always smoothed by the averaging",
}
NOT_AVAILABLE = {
    "particleHistoryForce": "sediFoamRs has no history (Basset) force",
    "lubricationForce": "sediFoamRs has no lubrication force",
}


class Case:
    """A case folder read and written through foamDictionary."""

    def __init__(self, folder):
        self.folder = Path(folder)

    def run(self, *args):
        # PWD as the folder: OpenFOAM warns on stdout when it is not the working directory
        p = subprocess.run(["foamDictionary", *args], cwd=self.folder, stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE, text=True, env={**os.environ, "PWD": str(self.folder)})
        return p.returncode, p.stdout.strip(), p.stderr.strip()

    def foam(self, *args):
        code, out, err = self.run(*args)
        if code != 0:
            raise SystemExit(f"sedifoam-convert: foamDictionary {' '.join(args)} in {self.folder}:\n{out}\n{err}")
        return out

    def keywords(self, path, entry=None):
        if not (self.folder / path).exists():
            return []
        args = ["-keywords", path] if entry is None else ["-entry", entry, "-keywords", path]
        code, out, _ = self.run(*args)
        return [k for k in out.split() if k != "FoamFile"] if code == 0 else []

    def value(self, path, entry):
        """The entry's value, with OpenFOAM's spacing of lists taken out: (0 -9.81 0)."""
        text = self.foam("-entry", entry, "-value", path)
        return re.sub(r"\(\s+", "(", re.sub(r"\s+\)", ")", re.sub(r"\s+", " ", text)))

    def has(self, path, entry):
        return (self.folder / path).exists() and self.run("-entry", entry, "-value", path)[0] == 0

    def set(self, path, entry, value):
        self.foam("-entry", entry, "-set", value, path)

    def remove(self, path, entry):
        self.foam("-entry", entry, "-remove", path)


def dictionary(path, obj, body, location="constant"):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("FoamFile\n{\n    version     2.0;\n    format      ascii;\n    class       dictionary;\n"
                    f'    location    "{location}";\n    object      {obj};\n}}\n\n{body}')


def switch_on(text):
    return text.strip().lower() in ("on", "true", "yes", "y", "t")


def convert(src: Path, dest: Path):
    if dest.exists():
        raise SystemExit(f"sedifoam-convert: {dest} exists: give a new folder")
    if not (src / "constant" / "cloudProperties").exists():
        raise SystemExit(f"sedifoam-convert: {src} has no constant/cloudProperties: not a SediFoam case")
    shutil.copytree(src, dest, ignore=shutil.ignore_patterns("processor*", "log.*", "postProcessing"))
    case = Case(dest)
    changed, left = [], []

    # --- the mesh: blockMeshDict where OpenFOAM v1912 looks first
    old_mesh = dest / "constant" / "polyMesh" / "blockMeshDict"
    if old_mesh.exists() and not (dest / "system" / "blockMeshDict").exists():
        shutil.move(old_mesh, dest / "system" / "blockMeshDict")
        changed.append("constant/polyMesh/blockMeshDict moved to system/blockMeshDict")

    # --- transportProperties: rhoa, rhob, nua, nub, da (flat, or in phasea/phaseb)
    tp = "constant/transportProperties"

    def transport(flat, phase, key):
        if case.has(tp, flat):
            return case.value(tp, flat)
        if case.has(tp, f"{phase}/{key}"):
            return case.value(tp, f"{phase}/{key}")
        return None

    rhob, nub = transport("rhob", "phaseb", "rho"), transport("nub", "phaseb", "nu")
    rhoa, da = transport("rhoa", "phasea", "rho"), transport("da", "phasea", "d")
    cvm, cl = transport("Cvm", "", "Cvm"), transport("Cl", "", "Cl")
    if rhob is None or nub is None:
        raise SystemExit(f"sedifoam-convert: {src / tp} gives no fluid density rhob and viscosity nub")
    dictionary(dest / tp, "transportProperties", f"transportModel  Newtonian;\nnu              {nub};\nrhob            {rhob};\n")
    changed.append(f"{tp}: transportModel Newtonian, nu {nub} (SediFoam's nub), rhob {rhob}")
    if rhoa or da:
        left.append(f"{tp}: the grains' density rhoa {rhoa} and diameter da {da} are the LAMMPS script's in "
                    "sediFoamRs (its set ... density / diameter, or its data file): check that they agree")

    # --- turbulence: v1912's turbulenceProperties
    turb = "constant/turbulenceProperties"
    if not case.has(turb, "simulationType"):
        ras = "constant/RASProperties"
        model = case.value(ras, "RASModel") if case.has(ras, "RASModel") else "laminar"
        on = switch_on(case.value(ras, "turbulence")) if case.has(ras, "turbulence") else False
        for f in ("RASProperties", "LESProperties"):
            (dest / "constant" / f).unlink(missing_ok=True)
        if on and model != "laminar":
            dictionary(dest / turb, "turbulenceProperties",
                       f"simulationType  RAS;\nRAS\n{{\n    RASModel        {model};\n    turbulence      on;\n"
                       "    printCoeffs     on;\n}\n")
            changed.append(f"{turb}: RAS {model}, from RASProperties (give its 0/ fields, k, epsilon, nut ..., "
                           "their v1912 boundary conditions)")
            left.append(f"0/: the {model} model's fields in v1912's form")
        else:
            dictionary(dest / turb, "turbulenceProperties", "simulationType  laminar;\n")
            changed.append(f"{turb}: simulationType laminar (SediFoam's RASModel {model}, turbulence "
                           f"{'on' if on else 'off'})")

    # --- the coupling dictionary
    cp = "constant/cloudProperties"
    given = case.keywords(cp)
    values = {k: case.value(cp, k) for k in given if k != "interpolationSchemes"}
    out = {}
    for k in SAME:
        if k in values:
            out[k] = values[k]
    if "g" not in out and (dest / "constant" / "g").exists():
        g = Case(dest).value("constant/g", "value")
        out["g"] = g
        changed.append(f"constant/g's value {g} is cloudProperties' g")
    if (dest / "constant" / "g").exists():
        (dest / "constant" / "g").unlink()
        changed.append("constant/g removed (sediFoamRs reads g from cloudProperties)")
    if "dragModel" in values:
        name = values["dragModel"]
        if name in DRAG_MODELS:
            out["dragModel"] = DRAG_MODELS[name]
            if DRAG_MODELS[name] != name:
                changed.append(f"{cp}: dragModel {name} is sediFoamRs's {DRAG_MODELS[name]} (Ergun below eps_f 0.8, "
                               "Wen-Yu above)")
        else:
            left.append(f"{cp}: dragModel {name} has no counterpart (sediFoamRs has {', '.join(sorted(set(DRAG_MODELS.values())))})")
    if "diffusionSteps" in out:
        out["diffusionScheme"] = "Euler"
        changed.append(f"{cp}: diffusionScheme Euler, SediFoam's {out['diffusionSteps']} implicit steps (sediFoamRs's "
                       "default, Chebyshev, is the exact diffusion kernel on the mesh: 18% closer to a Gaussian)")
    if "interpolationSchemes" in given:
        out["interpolation"] = "cell"
        changed.append(f"{cp}: interpolationSchemes is interpolation cell (the fluid velocity of the grain's cell)")
    if switch_on(values.get("particleLift", "off")) and cl is not None:
        out["Cl"] = cl
        changed.append(f"{cp}: Cl {cl} from {tp}")
    out["lammpsInput"] = None  # set below, with the script's name
    for k, why in DROPPED.items():
        if k in values:
            same = switch_on(values[k]) == (k != "UfSmooth")  # as sediFoamRs does: it smooths all but U_f
            (changed if same else left).append(f"{cp}: {k} {values[k]} dropped: {why}"
                                               + ("" if same else " (not as the SediFoam case had it)"))
    for k, why in NOT_AVAILABLE.items():
        if k in values:
            (left if switch_on(values[k]) else changed).append(
                f"{cp}: {k} {values[k]} {'is on but ' if switch_on(values[k]) else 'dropped: '}{why}")
    fix_keywords = []
    if switch_on(values.get("particleAddedMass", "off")):
        fix_keywords += ["rhof", rhob, "cvm", cvm or "0.5"]
        changed.append(f"{cp}: particleAddedMass on is fix fluid/drag's rhof {rhob} cvm {cvm or '0.5'}")
    elif "particleAddedMass" in values:
        changed.append(f"{cp}: particleAddedMass off dropped (no added mass is the default)")
    cycles = int(float(values["subCycles"])) if "subCycles" in values else 1
    if cycles > 1:
        fix_keywords += ["substep", "yes"]
        changed.append(f"{cp}: subCycles {cycles} is fix fluid/drag's substep yes (the drag recomputed at every DEM "
                       "step from the grain's velocity: the limit of many cycles)")
    elif "subCycles" in values:
        changed.append(f"{cp}: subCycles 1 dropped (the drag held over the CFD step is the default)")
    known = set(SAME) | set(DROPPED) | set(NOT_AVAILABLE) | {"dragModel", "interpolationSchemes", "subCycles",
                                                             "particleAddedMass"}
    for k in given:
        if k not in known:
            left.append(f"{cp}: {k} is not a SediFoam keyword this converter knows: left out")
    if "maxPossibleAlpha" not in out:
        left.append(f"{cp}: no maxPossibleAlpha: sediFoamRs's default, 0.64 (random close packing), applies; "
                    "give SediFoam's value if the case relied on its own default")

    # --- the LAMMPS script
    # in.lammps, or else the first in.* or *.lammps file that reads as a LAMMPS script (not a data file)
    candidates = sorted(p for p in dest.iterdir() if p.is_file() and (p.name.startswith("in.") or p.suffix == ".lammps"))
    scripts = [p for p in candidates if p.name == "in.lammps"] + \
        [p for p in candidates if re.search(r"^\s*(units|atom_style|read_data|read_restart)\s", p.read_text(errors="replace"), re.M)]
    if not scripts:
        raise SystemExit(f"sedifoam-convert: {src} has no LAMMPS script (in.* or *.lammps with units or atom_style)")
    script = scripts[0]
    out["lammpsInput"] = f'"{script.name}"'
    lines = script.read_text().splitlines()
    new_lines, has_fix = [], False
    for line in lines:
        words = line.split("#")[0].split()
        if words[:1] == ["run"]:
            new_lines.append(f"# {line}    # sediFoamRs runs LAMMPS itself, deltaT / timestep steps per CFD step")
            changed.append(f"{script.name}: '{' '.join(words)}' commented out (the solver runs LAMMPS)")
            continue
        if len(words) >= 4 and words[0] == "fix" and words[3] == "fluid/drag":
            has_fix = True
            mine = " ".join(["fix", words[1], words[2], "fluid/drag", *fix_keywords])
            if mine != " ".join(words):
                changed.append(f"{script.name}: '{line.strip()}' is '{mine}'")
            new_lines.append(mine)
            continue
        if words[:1] == ["units"] and words[1:2] != ["si"]:
            left.append(f"{script.name}: 'units {words[1]}': sediFoamRs works in SI units (units si)")
        new_lines.append(line)
    if not has_fix:
        mine = " ".join(["fix", "fluid", "all", "fluid/drag", *fix_keywords])
        new_lines.append(mine)
        changed.append(f"{script.name}: '{mine}' added at the end (after every fix that adds forces)")
    script.write_text("\n".join(new_lines) + "\n")
    if not any(line.split()[:1] == ["atom_style"] and line.split()[1:2] == ["sphere"] for line in lines if line.split()):
        left.append(f"{script.name}: sediFoamRs needs atom_style sphere")

    body = "".join(f"{k:<20} {v};\n" for k, v in out.items())
    dictionary(dest / cp, "cloudProperties", body)

    # --- the fields: 0/Ub is U; Ua and alpha are the bridge's (Us, epss); p kinematic, no hydrostatic part
    zero = dest / "0"
    if (zero / "Ub").exists():
        shutil.move(zero / "Ub", zero / "U")
        case.set("0/U", "FoamFile/object", "U")
        changed.append("0/Ub is 0/U (the fluid velocity)")
    for f, what in (("Ua", "the grains' velocity, averaged, is the bridge's Us"),
                    ("alpha", "the solid fraction is the bridge's epss, from the grains"),
                    ("Theta", "no granular temperature: the grains are LAMMPS's")):
        if (zero / f).exists():
            (zero / f).unlink()
            changed.append(f"0/{f} removed ({what})")
    if (zero / "p").exists():
        dims = case.value("0/p", "dimensions")
        if re.sub(r"\s+", " ", dims).strip("[] ").startswith("1 -1 -2"):
            case.set("0/p", "dimensions", "[0 2 -2 0 0 0 0]")
            case.set("0/p", "internalField", "uniform 0")
            for patch in case.keywords("0/p", "boundaryField"):
                entry = f"boundaryField/{patch}/value"
                kind = case.value("0/p", f"boundaryField/{patch}/type")
                if kind == "fixedValue" and case.has("0/p", entry):
                    v = case.value("0/p", entry)
                    m = re.fullmatch(r"uniform\s+(\S+)", v)
                    if m and float(m.group(1)) != 0.0:
                        case.set("0/p", entry, f"uniform {float(m.group(1)) / float(rhob)!r}")
                        left.append(f"0/p: {patch}'s fixedValue {m.group(1)} Pa is {float(m.group(1)) / float(rhob)!r} "
                                    "m^2/s^2 (over rhob); if it held the hydrostatic pressure there, give the dynamic "
                                    "part only")
                    elif not m:
                        left.append(f"0/p: {patch}'s fixedValue is not uniform: give it in m^2/s^2, without the "
                                    "hydrostatic part")
                elif kind not in ("zeroGradient", "fixedFluxPressure", "cyclic", "empty", "symmetry",
                                  "symmetryPlane", "processor", "calculated"):
                    left.append(f"0/p: {patch}'s {kind}: any pressure it holds (p0, ...) is in Pa and with the "
                                "hydrostatic part; sediFoamRs's p is kinematic (over rhob) and has none")
            changed.append("0/p: kinematic (Pa over rhob), without its hydrostatic part (gravity acts on the grains; "
                           "the fluid's weight is in no term): internalField uniform 0")

    # --- the numerics: sediFoamRs's term names
    for f in ("fvSchemes", "fvSolution"):
        shutil.copy(TEMPLATE / "system" / f, dest / "system" / f)
        changed.append(f"system/{f}: sediFoamRs's (its terms are named after U and epsfPhi; SediFoam's after Ua, Ub)")
    control = "system/controlDict"
    if case.has(control, "application"):
        case.set(control, "application", "sediFoamRs")
        changed.append(f"{control}: application sediFoamRs")

    report = ["# Converted from a SediFoam case", "", f"From `{src}` by `tools/sedifoam-convert.py`.", "",
              "## Changed", ""] + [f"- {c}" for c in changed] + ["", "## Left for you", ""] + \
             ([f"- {x}" for x in left] or ["- nothing"]) + [""]
    (dest / "CONVERSION.md").write_text("\n".join(report))
    print("\n".join(report))


if __name__ == "__main__":
    if len(sys.argv) != 3 or sys.argv[1] in ("-h", "--help"):
        print(__doc__.strip())
        sys.exit(0 if len(sys.argv) > 1 and sys.argv[1] in ("-h", "--help") else 2)
    convert(Path(sys.argv[1]).resolve(), Path(sys.argv[2]).resolve())
