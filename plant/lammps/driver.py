#!/usr/bin/env python3
"""LAMMPS driver for a fixed window policy, coupled step by step (written by plant::lammps::export).

Each control step it reads the membrane positions from LAMMPS, finds the firing ring exactly as
the plant does (largest mean outward radial displacement sqrt(x^2+y^2) - R of a ring's particles,
above the sensor threshold, ties to the lowest ring; none above it: nothing contracts), applies the
window around it, and runs one control period with `run SUBSTEPS post no`.

Actuator convention: zero-order hold, as the plant (MODEL.md): when the word changes, only the
contraction forces change, before the period's first half-kick. The driver adds the new rings'
contraction to LAMMPS's force array (and takes the released rings' off), with the plant's
formula at the current positions, redefines the group `contract` (so fix addforce applies the
new word from the next force evaluation on), and runs with `pre no`, which keeps the force
array as it is. Tethers and contact thus keep the values of the last force evaluation, with
the contact damping seen at the half-step velocity, exactly as in the plant. Only the first run
sets up from scratch (`pre yes`, all at rest). SETUP_EVERY_STEP = True instead recomputes every
force before every period (`pre yes`), which re-evaluates the damping at v(t): a different
convention, kept as a diagnostic.

It writes one line per control step, "step z..", z each bolus's unwrapped axial position (the
mean of its beads') at %.17g-equivalent precision (Python repr), step 0 first. Run it from
anywhere: it works in its own folder. It needs Debian's python3-lammps (scripts/install-lammps.sh).
"""
import math
import os
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))

# @PARAMS@

LIBDIRS = [os.environ.get("PERISTALSIS_LAMMPS_LIBDIR", ""), "/usr/local/lib/peristalsis-lammps"]


def _ensure_library_path():
    """python3-lammps dlopens `liblammps.so`; Debian ships only `liblammps.so.0`. The library path
    is read at process start, so re-exec with a folder holding the symlink on LD_LIBRARY_PATH."""
    if os.environ.get("PERISTALSIS_LAMMPS_REEXEC") == "1":
        return
    path = [p for p in os.environ.get("LD_LIBRARY_PATH", "").split(":") if p]
    if any(os.path.exists(os.path.join(p, "liblammps.so")) for p in path):
        return
    libdir = next((d for d in LIBDIRS if d and os.path.exists(os.path.join(d, "liblammps.so"))), None)
    if libdir is None:
        real = next((p for p in ("/usr/lib/x86_64-linux-gnu/liblammps.so.0", "/usr/lib/aarch64-linux-gnu/liblammps.so.0",
                                 "/usr/lib/liblammps.so.0") if os.path.exists(p)), None)
        if real is None:
            sys.exit("driver: liblammps.so.0 not found: run scripts/install-lammps.sh")
        libdir = os.path.join(HERE, ".lib")
        os.makedirs(libdir, exist_ok=True)
        link = os.path.join(libdir, "liblammps.so")
        if not os.path.exists(link):
            os.symlink(real, link)
    env = dict(os.environ)
    env["LD_LIBRARY_PATH"] = ":".join([libdir] + path)
    env["PERISTALSIS_LAMMPS_REEXEC"] = "1"
    os.execve(sys.executable, [sys.executable, os.path.abspath(__file__)] + sys.argv[1:], env)


def firing_ring(x):
    """The plant's neuron layer (plant::firing_ring on Oesophagus::ring_displacements)."""
    best, best_d = None, None
    for k in range(RINGS):
        total = 0.0
        for j in range(PER_RING):
            i = 3 * (k * PER_RING + j)
            px, py = x[i], x[i + 1]
            total += math.sqrt(px * px + py * py) - RADIUS
        d = total / PER_RING
        # A faulty neuron's reading is pinned (plant::NeuronFaults::pin).
        d = -math.inf if k in SILENT else math.inf if k in STUCK else d
        if d > THRESHOLD and (best is None or d > best_d):
            best, best_d = k, d
    return best


def actuate(centre):
    """controller::Window::actuate: the rings the window contracts around the firing ring."""
    if centre is None:
        return ()
    return tuple(sorted({(centre + d + 2 * RINGS - 2) % RINGS for d in WINDOW_BITS}))


def add_contraction(f, x, rings, sign):
    """plant::Oesophagus::add_contraction: f_c/n towards the axis for each particle of `rings`."""
    per_particle = sign * F_C / PER_RING
    for k in rings:
        share = per_particle * MUSCLE[k] if k in MUSCLE else per_particle
        for j in range(PER_RING):
            i = 3 * (k * PER_RING + j)
            px, py = x[i], x[i + 1]
            rho = math.sqrt(px * px + py * py)
            s = share / rho if rho > 0.0 else 0.0
            f[i] -= s * px
            f[i + 1] -= s * py


def group_command(rings):
    ids = " ".join("%d:%d" % (k * PER_RING + 1, (k + 1) * PER_RING) for k in rings)
    return "group contract id " + ids if rings else None


def main():
    _ensure_library_path()
    os.chdir(HERE)
    from lammps import lammps

    start = time.perf_counter()
    lmp = lammps(cmdargs=["-log", LOG, "-screen", "none", "-nocite"])
    lmp.file(INPUT)
    natoms = lmp.get_natoms()
    first_bead = RINGS * PER_RING  # the beads follow the membrane, bolus by bolus
    assert natoms == first_bead + sum(BEADS), natoms

    def bolus_z():
        """The positions, and every bolus's centre: the mean of its beads' unwrapped z
        (one bead: its z), as the plant's bolus_z_of."""
        x = lmp.gather_atoms("x", 1, 3)
        image = lmp.gather_atoms("image", 0, 3)
        zs, b = [], first_bead
        for n in BEADS:
            z = [x[3 * i + 2] + image[3 * i + 2] * LENGTH for i in range(b, b + n)]
            zs.append(z[0] if n == 1 else sum(z) / n)
            b += n
        return x, " ".join("%r" % z for z in zs)

    x, z = bolus_z()
    lines = ["# step zu (bolus, unwrapped)", "0 %s" % z]
    held = None
    for step in range(1, STEPS + 1):
        rings = actuate(firing_ring(x))
        first = held is None
        if rings != held:
            if not first and not SETUP_EVERY_STEP and F_C > 0.0:
                f = lmp.gather_atoms("f", 1, 3)
                add_contraction(f, x, sorted(set(rings) - set(held)), 1.0)
                add_contraction(f, x, sorted(set(held) - set(rings)), -1.0)
                lmp.scatter_atoms("f", 1, 3, f)
            lmp.command("group contract clear")
            cmd = group_command(rings)
            if cmd:
                lmp.command(cmd)
        pre = "yes" if first or SETUP_EVERY_STEP else "no"
        held = rings
        lmp.command("run %d pre %s post no" % (SUBSTEPS, pre))
        x, z = bolus_z()
        lines.append("%d %s" % (step * SUBSTEPS, z))
    wall = time.perf_counter() - start
    lmp.close()
    lines.append("# driver_seconds %r" % wall)
    with open(TRAJECTORY, "w") as f:
        f.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
