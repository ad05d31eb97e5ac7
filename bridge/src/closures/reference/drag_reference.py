#!/usr/bin/python3
"""Independent reference values of the drag laws, written straight from the formulas of ../shared/design.md (force
form, with the Reynolds number divided out as printed), not from the Rust code. Prints, for each law and point, the
implicit coefficient K = |f| / |U_r| in kg/s. Regenerate with:
    /usr/bin/python3 bridge/src/closures/reference/drag_reference.py > bridge/src/closures/reference/drag_reference.txt
"""
import math

RHO, NU = 1000.0, 1e-6
MU = RHO * NU


def vol(d):
    return math.pi * d ** 3 / 6


def syamlal_obrien(d, ef, u):
    re = d * u / NU
    a = ef ** 4.14
    b = 0.8 * ef ** 1.28 if ef <= 0.85 else ef ** 2.65
    vr = 0.5 * (a - 0.06 * re + math.sqrt((0.06 * re) ** 2 + 0.12 * re * (2 * b - a) + a ** 2))
    cd = (0.63 + 4.8 * math.sqrt(vr / re)) ** 2
    c = 0.75 * cd * RHO * u * ef / (d * vr ** 2)
    return c * vol(d) * u


def di_felice(d, ef, u):
    re = ef * d * u / NU
    cd = (0.63 + 4.8 / math.sqrt(re)) ** 2
    chi = 3.7 - 0.65 * math.exp(-(1.5 - math.log10(re)) ** 2 / 2)
    return math.pi * d ** 2 / 8 * cd * RHO * ef ** (2 - chi) * u * u


def gidaspow(d, ef, u):
    es = 1 - ef
    re = d * u / NU
    if ef <= 0.8:
        beta = 150 * es ** 2 * MU / (ef * d ** 2) + 1.75 * es * RHO * u / d
    else:
        re_e = ef * re
        cd = 24 * (1 + 0.15 * re_e ** 0.687) / re_e if re_e < 1000 else 0.44
        beta = 0.75 * cd * es * ef * RHO * u * ef ** -2.65 / d
    return beta * vol(d) * u / es


def schiller_naumann(d, ef, u):
    re = d * u / NU
    cd = 24 * (1 + 0.15 * re ** 0.687) / re if re < 1000 else 0.44
    return math.pi * d ** 2 / 8 * cd * RHO * u * u


def beetstra(d, ef, u):
    es = 1 - ef
    re = ef * d * u / NU
    f = (10 * es / ef ** 2 + ef ** 2 * (1 + 1.5 * math.sqrt(es))
         + 0.413 * re / (24 * ef ** 2) * (1 / ef + 3 * ef * es + 8.4 * re ** -0.343)
         / (1 + 10 ** (3 * es) * re ** (-(1 + 4 * es) / 2)))
    return 3 * math.pi * MU * d * ef * f * u


LAWS = {"SyamlalOBrien": syamlal_obrien, "DiFelice": di_felice, "Gidaspow": gidaspow,
        "SchillerNaumann": schiller_naumann, "Beetstra": beetstra}
# Both sides of every switch: eps_f = 0.8 (Gidaspow), 0.85 (Syamlal-O'Brien's B), Re = 1000 (Schiller-Naumann,
# and Re_e = eps_f Re = 1000 for Wen-Yu).
EPS = [0.4, 0.6, 0.8, 0.80001, 0.85, 0.85001, 0.95, 1.0]
RE = [0.05, 1.0, 20.0, 300.0, 999.0, 1001.0, 1300.0, 5000.0]
D = 0.27e-3

if __name__ == "__main__":
    print("# law eps_f d(m) slip(m/s) K(kg/s)")
    for name, law in LAWS.items():
        for ef in EPS:
            if name == "Gidaspow" and ef == 1.0:
                continue  # beta / eps_s is 0 / 0 as printed; the Rust code divides it out (tested at eps_f -> 1)
            for re in RE:
                u = re * NU / D
                print(f"{name} {ef!r} {D!r} {u!r} {law(D, ef, u) / u!r}")
