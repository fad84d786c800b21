#!/usr/bin/env python3
"""The default hulls' motion RAOs, computed with capytaine (linear potential
flow, BEM) and written as WAMIT .4 tables: assets/rao/crane_vessel.4 and
assets/rao/supply_vessel.4, which the default scenes use.

Each hull's underwater shape is a box of its waterline length, beam and
draft (the bows' rounding is left out), free floating in deep water, its
mass that of the water it displaces, its centre of gravity on the centreline
amidships at the height below, radii of gyration 0.35·B (roll) and 0.25·L
(pitch, yaw). Hydrostatics are the box's, analytic: C33 = ρgLB,
C44 = ρgV·GM_T, C55 = ρgV·GM_L. Potential flow leaves the roll resonance
almost undamped, so a viscous roll damping of a share ζ of critical is added
before the RAO is formed: B44 = 2ζ·√((I44 + A44(ω_n))·C44) at the roll
natural frequency ω_n (the frequency where C44 = ω²·(I44 + A44(ω))).
A lid on the waterplane removes the irregular frequencies.

capytaine works in e^{-iωt}; WAMIT's .4 convention (and the twin's) is
e^{+iωt} with the phase a lead, so the RAOs are conjugated when written.
Rotations are in rad per metre of wave amplitude (ULEN = 1 m).

Run from the repository root (needs `pip install capytaine==3.0.0`; a few
minutes on two cores):

    python3 assets/rao/compute_raos.py            # both hulls
    python3 assets/rao/compute_raos.py --quick    # coarse, to try the script
"""

import argparse
import math
import pathlib
import sys

import numpy as np
import xarray as xr

import capytaine as cpt
from capytaine.post_pro import rao as capytaine_rao

RHO = 1025.0
G = 9.81
DOFS = ["Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw"]

HULLS = {
    # waterline length, beam, draft [m]; KG: centre of gravity above the keel [m];
    # zeta: the viscous roll damping's share of critical
    "crane_vessel": dict(length=90.0, beam=20.0, draft=6.0, kg=7.0, zeta=0.08),
    "supply_vessel": dict(length=80.0, beam=18.0, draft=5.0, kg=6.0, zeta=0.10),
}

PERIODS_S = [2.5, 3.0, 3.5, 4.0, 4.5, 5.0, 5.5, 6.0, 6.5, 7.0, 7.5, 8.0, 8.5, 9.0,
             9.5, 10.0, 10.5, 11.0, 11.5, 12.0, 13.0, 14.0, 16.0, 18.0, 20.0,
             25.0, 30.0, 40.0]
HEADINGS_DEG = [0.0, 30.0, 60.0, 90.0, 120.0, 150.0, 180.0]


def box_body(h, panel_m):
    L, B, T = h["length"], h["beam"], h["draft"]
    res = (max(2, round(L / panel_m)), max(2, round(B / panel_m)), max(1, round(T / panel_m)))
    mesh = cpt.mesh_parallelepiped(size=(L, B, T), center=(0.0, 0.0, -T / 2.0),
                                   resolution=res, missing_sides={"top"})
    # the lid a little below the waterline (capytaine's generator returns no
    # faces for some heights just below it: fall back to the waterline)
    lid = mesh.generate_lid(z=-0.1 * T)
    if lid.nb_faces == 0:
        lid = mesh.generate_lid(z=0.0)
    assert lid.nb_faces > 0, "no lid"
    zg = h["kg"] - T
    volume = L * B * T
    mass = RHO * volume
    body = cpt.FloatingBody(mesh=mesh, lid_mesh=lid,
                            dofs=cpt.rigid_body_dofs(rotation_center=(0.0, 0.0, 0.0)),
                            center_of_mass=(0.0, 0.0, zg), mass=mass, name="hull")
    return body, mass, zg, volume


def inertia_matrix(h, mass, zg):
    """The 6×6 rigid-body mass matrix about the waterline origin."""
    L, B = h["length"], h["beam"]
    kxx, kyy, kzz = 0.35 * B, 0.25 * L, 0.25 * L
    M = np.zeros((6, 6))
    M[0, 0] = M[1, 1] = M[2, 2] = mass
    # coupling of translations and rotations by the centre of gravity's height
    M[0, 4] = M[4, 0] = mass * zg
    M[1, 3] = M[3, 1] = -mass * zg
    M[3, 3] = mass * (kxx ** 2 + zg ** 2)
    M[4, 4] = mass * (kyy ** 2 + zg ** 2)
    M[5, 5] = mass * kzz ** 2
    return M


def stiffness_matrix(h, volume, zg):
    L, B, T = h["length"], h["beam"], h["draft"]
    zb = -T / 2.0
    gm_t = B ** 2 / (12.0 * T) + zb - zg
    gm_l = L ** 2 / (12.0 * T) + zb - zg
    C = np.zeros((6, 6))
    C[2, 2] = RHO * G * L * B
    C[3, 3] = RHO * G * volume * gm_t
    C[4, 4] = RHO * G * volume * gm_l
    return C, gm_t


def as_matrix(values, name):
    return xr.DataArray(values, dims=["influenced_dof", "radiating_dof"],
                        coords={"influenced_dof": DOFS, "radiating_dof": DOFS}, name=name)


def compute(name, h, periods, headings, panel_m):
    body, mass, zg, volume = box_body(h, panel_m)
    M = inertia_matrix(h, mass, zg)
    C, gm_t = stiffness_matrix(h, volume, zg)
    omegas = [2.0 * math.pi / p for p in periods]
    grid = xr.Dataset(coords={"omega": omegas, "wave_direction": np.radians(headings),
                              "radiating_dof": DOFS, "water_depth": [np.inf], "rho": [RHO], "g": [G]})
    solver = cpt.BEMSolver()
    print(f"{name}: {body.mesh.nb_faces} panels, GM_T {gm_t:.2f} m, solving "
          f"{len(periods)} periods × {len(headings)} headings", file=sys.stderr)
    ds = solver.fill_dataset(grid, body)
    ds["inertia_matrix"] = as_matrix(M, "inertia_matrix")
    ds["hydrostatic_stiffness"] = as_matrix(C, "hydrostatic_stiffness")
    # the roll natural frequency with the added inertia, then the viscous damping there
    a44 = ds["added_mass"].sel(radiating_dof="Roll", influenced_dof="Roll").squeeze()
    w = np.asarray(ds.omega)
    order = np.argsort(w)
    wn = math.sqrt(C[3, 3] / M[3, 3])
    for _ in range(50):
        a = float(np.interp(wn, w[order], np.asarray(a44)[order]))
        wn = math.sqrt(C[3, 3] / (M[3, 3] + a))
    b44 = 2.0 * h["zeta"] * math.sqrt((M[3, 3] + a) * C[3, 3])
    print(f"{name}: roll natural period {2 * math.pi / wn:.2f} s, viscous B44 {b44:.4g} N·m·s "
          f"(ζ = {h['zeta']})", file=sys.stderr)
    dissipation = np.zeros((6, 6))
    dissipation[3, 3] = b44
    X = capytaine_rao(ds, dissipation=as_matrix(dissipation, "dissipation"))
    X = X.squeeze()
    return X, dict(gm_t=gm_t, roll_period_s=2 * math.pi / wn, b44=b44, panels=body.mesh.nb_faces)


def write_wamit_4(path, X, h, info):
    lines = []
    for omega in sorted(np.asarray(X.omega), reverse=True):
        per = 2.0 * math.pi / omega
        for beta in np.asarray(X.wave_direction):
            for i, dof in enumerate(DOFS):
                z = complex(X.sel(omega=omega, wave_direction=beta, radiating_dof=dof))
                z = z.conjugate()  # capytaine's e^{-iωt} → WAMIT's e^{+iωt}
                lines.append(f"{per:14.6E} {math.degrees(beta):10.4f} {i + 1:5d} {abs(z):14.6E} "
                             f"{math.degrees(math.atan2(z.imag, z.real)):12.5f} "
                             f"{z.real:14.6E} {z.imag:14.6E}")
    path.write_text("\n".join(lines) + "\n")
    print(f"wrote {path} ({len(lines)} lines; {info['panels']} panels, GM_T {info['gm_t']:.2f} m, "
          f"roll {info['roll_period_s']:.2f} s)", file=sys.stderr)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="coarse mesh and grid, to try the script")
    ap.add_argument("--out", default=str(pathlib.Path(__file__).resolve().parent))
    ap.add_argument("--panel-m", type=float, default=1.25, help="panel size [m] (default 1.25)")
    args = ap.parse_args()
    periods, headings, panel = PERIODS_S, HEADINGS_DEG, args.panel_m
    if args.quick:
        periods, headings, panel = [4.0, 8.0, 12.0, 30.0], [0.0, 45.0, 90.0, 135.0, 180.0], 5.0
    for name, h in HULLS.items():
        X, info = compute(name, h, periods, headings, panel)
        write_wamit_4(pathlib.Path(args.out) / f"{name}.4", X, h, info)


if __name__ == "__main__":
    main()
