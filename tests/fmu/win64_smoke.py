"""The FMU's Windows binary (binaries/win64/cranetwin_fmu.dll) run under wine
by a minimal C importer (win64_loader.c, built with mingw-w64), against the
same FMU's Linux binary run by fmpy: the same scene, the same command (main
valve 0.6 for 2 s at 1 ms steps), the same outputs within 1e-9 relative (two
platforms' maths libraries may round the last bits of sin/exp differently).

usage: win64_smoke.py FMU    (needs x86_64-w64-mingw32-gcc and wine64)
Prints `win64 ok: …` and exits 0, or names the failure.
"""
import os
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave

HERE = Path(__file__).resolve().parent
STEPS, H = 2000, 0.001
NAMES = ["main_x", "main_v", "main_p_a", "main_p_b", "boom_angle_deg", "jib_angle_deg", "rope_tension_n"]


def fail(msg):
    print(f"FAIL: {msg}")
    sys.exit(1)


def wine():
    for w in ("wine64", "/usr/lib/wine/wine64", "wine"):
        if shutil.which(w):
            return w
    fail("no wine64 (apt-get install wine64)")


def main():
    fmu = Path(sys.argv[1]).resolve()
    work = Path(tempfile.mkdtemp(prefix="cranetwin-win64-"))
    with zipfile.ZipFile(fmu) as z:
        if "binaries/win64/cranetwin_fmu.dll" not in z.namelist():
            fail(f"{fmu} has no binaries/win64/cranetwin_fmu.dll")
        z.extractall(work / "fmu")
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    names = [n for n in NAMES if n in vr]

    loader = work / "win64_loader.exe"
    subprocess.run(
        ["x86_64-w64-mingw32-gcc", "-O1", "-o", str(loader), str(HERE / "win64_loader.c")],
        check=True,
    )
    # wine 8 has no bcryptprimitives.dll (Windows 10's, where Rust's std takes its
    # random seeds): a stand-in beside the loader, found before the system's
    subprocess.run(
        ["x86_64-w64-mingw32-gcc", "-O1", "-shared", "-o", str(work / "bcryptprimitives.dll"),
         str(HERE / "wine_bcryptprimitives.c"), "-ladvapi32"],
        check=True,
    )
    # wine sees the Linux root as drive Z:
    resources = "file:///Z:" + str(work / "fmu" / "resources").replace(os.sep, "/")
    env = dict(os.environ, WINEDEBUG="-all", WINEPREFIX=str(work / "wineprefix"), WINEDLLOVERRIDES="mscoree,mshtml=")
    out = subprocess.run(
        [wine(), str(loader), "Z:" + str(work / "fmu" / "binaries" / "win64" / "cranetwin_fmu.dll"),
         resources, md.guid, str(STEPS), str(H), str(vr["main_command"])]
        + [f"{n}={vr[n]}" for n in names],
        env=env, capture_output=True, text=True, timeout=600,
    )
    lines = out.stdout.splitlines()
    if out.returncode != 0 or "done" not in lines:
        fail(f"the win64 loader: status {out.returncode}\n{out.stdout}\n{out.stderr[-2000:]}")
    got = dict(l.split("=", 1) for l in lines if "=" in l and not l.startswith("version"))
    version = next(l for l in lines if l.startswith("version"))

    # the same on Linux through fmpy
    s = FMU2Slave(guid=md.guid, unzipDirectory=str(work / "fmu"),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="linux64")
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    for k in range(STEPS):
        s.setReal([vr["main_command"]], [0.6])
        s.doStep(currentCommunicationPoint=k * H, communicationStepSize=H)
    want = dict(zip(names, s.getReal([vr[n] for n in names])))
    s.terminate()
    s.freeInstance()

    worst = 0.0
    for n in names:
        a, b = float(got[n]), want[n]
        rel = abs(a - b) / max(abs(b), 1e-12)
        worst = max(worst, rel)
        if rel > 1e-9:
            fail(f"{n}: win64 {a!r}, linux64 {b!r}")
    moved = want["main_x"]
    bits = sum(float(got[n]) == want[n] for n in names)
    print(f"win64 ok: {version}; {len(names)} outputs after {STEPS} steps equal to linux64's within "
          f"{worst:.1e} relative ({bits} bit for bit); main stroke {moved:.4f} m")
    shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
