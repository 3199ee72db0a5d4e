"""The peer of `tld bench --peer`: SPlisHSPlasH DFSPH (PyPI `pysplishsplash`) on the T3 tank.

Runs the tank of the project's benchmark in SPlisHSPlasH's 2-D mode (`sim2D`): a closed box
L x H with the liquid at rest to depth h on a regular lattice of spacing dp (particle radius
dp / 2), DFSPH, Akinci 2012 boundary particles, cubic spline kernel, standard viscosity nu. The
resonant sway X0 sin(w1 t) enters as it does in the project's solver: in the tank frame, as the
body force -a_x(t) added to gravity before every step (the same non-inertial formulation, so
no moving boundary is needed).

It warms up for `--warmup` simulated seconds, then times `--duration` simulated seconds and
prints one line of JSON: wall seconds per simulated second, particle-steps per wall second, the
particle counts, the steps and their mean size (with `--cfl` the step is SPlisHSPlasH's own
CFL-adaptive one, bounded by `--dt`). The thread count is OpenMP's (`OMP_NUM_THREADS`).

The wheel bundles its own libGLdispatch/libGLX; on a system that also has libGL installed the
system libGLX binds the bundled dispatcher and crashes at import, so the script first re-runs
itself with the bundled libraries preloaded (harmless where there is no conflict).

Usage: python splishsplash_tank.py --length 0.966 --depth 0.119 --height 0.42 --dp 0.007
       --dt 5e-4 --nu 1e-6 --omega 5.54 --x0 0.00483 --duration 3 [--cfl]
"""

import argparse
import glob
import importlib.util
import json
import math
import os
import sys
import tempfile
import time

GUARD = "TLD_PEER_PRELOADED"


def preload_bundled_gl():
    """Re-exec with the wheel's own GL libraries preloaded (once)."""
    if os.environ.get(GUARD):
        return
    spec = importlib.util.find_spec("pysplishsplash")
    if spec is None or spec.origin is None:
        sys.exit("pysplishsplash is not installed in this Python (pip install pysplishsplash==2.19)")
    libs = os.path.join(os.path.dirname(spec.origin), "pysplishsplash.libs")
    pre = sorted(glob.glob(os.path.join(libs, "libGLdispatch-*.so*")))
    pre += sorted(glob.glob(os.path.join(libs, "libGLX-*.so*")))
    env = dict(os.environ)
    env[GUARD] = "1"
    if pre:
        env["LD_PRELOAD"] = " ".join(pre + [env.get("LD_PRELOAD", "")]).strip()
    os.execve(sys.executable, [sys.executable] + sys.argv, env)


def write_box(path, length, height, half_breadth):
    """A closed box [0, L] x [0, H] x [-b/2, b/2] as a triangle mesh (OBJ), normals outwards."""
    v = [
        (x, y, z)
        for z in (-half_breadth, half_breadth)
        for y in (0.0, height)
        for x in (0.0, length)
    ]
    # vertex k = x + 2 y + 4 z (0/1 each), 1-based in OBJ
    quads = [
        (0, 2, 3, 1),  # back  z-
        (4, 5, 7, 6),  # front z+
        (0, 1, 5, 4),  # floor y-
        (2, 6, 7, 3),  # lid   y+
        (0, 4, 6, 2),  # left  x-
        (1, 3, 7, 5),  # right x+
    ]
    with open(path, "w") as f:
        for x, y, z in v:
            f.write(f"v {x} {y} {z}\n")
        for a, b, c, d in quads:
            f.write(f"f {a + 1} {b + 1} {c + 1}\nf {a + 1} {c + 1} {d + 1}\n")


def scene(a, box):
    r = 0.5 * a.dp
    cfg = {
        "pause": False,
        "sim2D": True,
        "particleRadius": r,
        "timeStepSize": a.dt,
        "simulationMethod": 4,  # DFSPH
        "gravitation": [0.0, -a.g, 0.0],
        "cflMethod": 1 if a.cfl else 0,
        "cflFactor": 1,
        "cflMaxTimeStepSize": a.dt,
        "boundaryHandlingMethod": 0,  # Akinci 2012 boundary particles
        "kernel": 0,  # cubic spline, SPlisHSPlasH's default (support 4 radii = 2 dp)
        "gradKernel": 0,
        "enableZSort": True,
        "stopAt": -1.0,
        "DFSPH": {
            "minIterations": 2,
            "maxIterations": 100,
            "maxError": 0.01,
            "maxIterationsV": 100,
            "maxErrorV": 0.1,
            "enableDivergenceSolver": True,
        },
    }
    # the project's start lattice, points ((i + 1/2) dp, (k + 1/2) dp) inside [0, L] x [0, h]
    # (SPlisHSPlasH places a block's points from one diameter past its start to one before its
    # end); the box's single layer of boundary particles lies 1.5 dp = 3 radii from the outer
    # points, the clearance of SPlisHSPlasH's own examples (at one diameter the first row starts
    # 12 % compressed and the liquid jumps up at 3 m/s)
    d = a.dp
    return {
        "Configuration": cfg,
        "Materials": [
            {
                "id": "Fluid",
                "density0": a.rho,
                "viscosityMethod": 1,  # standard (kinematic) viscosity
                "Standard viscosity": {"viscosity": a.nu, "viscosityBoundary": 0.0},
            }
        ],
        "RigidBodies": [
            {
                "geometryFile": box,
                "translation": [-d, -d, 0],
                "rotationAxis": [1, 0, 0],
                "rotationAngle": 0,
                "scale": [1, 1, 1],
                "isDynamic": False,
                "isWall": True,
            }
        ],
        "FluidBlocks": [
            {
                "denseMode": 0,
                "start": [-0.5 * d, -0.5 * d, -2.0 * d],
                "end": [a.length + 0.5 * d, a.depth + 0.5 * d, 2.0 * d],
            }
        ],
    }


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--length", type=float, required=True)
    p.add_argument("--depth", type=float, required=True)
    p.add_argument("--height", type=float, required=True)
    p.add_argument("--dp", type=float, required=True)
    p.add_argument("--dt", type=float, required=True)
    p.add_argument("--nu", type=float, default=1e-6)
    p.add_argument("--rho", type=float, default=1000.0)
    p.add_argument("--g", type=float, default=9.81)
    p.add_argument("--omega", type=float, required=True, help="sway frequency (rad/s)")
    p.add_argument("--x0", type=float, required=True, help="sway amplitude (m)")
    p.add_argument("--warmup", type=float, default=0.2)
    p.add_argument("--duration", type=float, required=True)
    p.add_argument("--cfl", action="store_true", help="CFL-adaptive step bounded by --dt")
    a = p.parse_args()
    preload_bundled_gl()
    import pysplishsplash as sph

    with tempfile.TemporaryDirectory(prefix="tld-peer-") as tmp:
        box = os.path.join(tmp, "tank.obj")
        write_box(box, a.length + 2.0 * a.dp, a.height + a.dp, 4.0 * a.dp)
        path = os.path.join(tmp, "tank.json")
        with open(path, "w") as f:
            json.dump(scene(a, box), f)
        base = sph.Exec.SimulatorBase()
        base.init(
            sceneFile=path,
            useCache=False,
            outputDir=os.path.join(tmp, "out"),
            initialPause=False,
            useGui=False,
            stopAt=-1.0,
        )
        base.initSimulation()
        sim = sph.Simulation.getCurrent()
        tm = sph.TimeManager.getCurrent()
        fluid = sim.getFluidModel(0)
        n_fluid = fluid.numActiveParticles()

        # the step's body force is set from the callback after the previous step (the first
        # step starts at rest, a_x(0) = 0); the clock starts at the first callback past the
        # warm-up and stops at the last one
        clock = {"steps": 0}

        def after_step():
            t = tm.getTime()
            # base displacement X0 sin(w t): a_x = -X0 w^2 sin(w t); tank-frame body force -a_x
            ax = -a.x0 * a.omega * a.omega * math.sin(a.omega * t)
            sim.setVec3ValueReal(sph.Simulation.GRAVITATION, [-ax, -a.g, 0.0])
            now = time.perf_counter()
            if "t0" not in clock:
                if t >= a.warmup:
                    clock["t0"], clock["w0"] = t, now
            else:
                clock["steps"] += 1
                clock["t1"], clock["w1"] = t, now

        base.setValueFloat(base.STOP_AT, a.warmup + a.duration)
        base.setTimeStepCB(after_step)
        base.runSimulation()
        n_boundary = sum(
            sim.getBoundaryModel(k).numberOfParticles() for k in range(sim.numberOfBoundaryModels())
        )
        n0 = clock["steps"]
        wall = clock["w1"] - clock["w0"]
        sim_s = clock["t1"] - clock["t0"]
        print(
            json.dumps(
                {
                    "peer": "SPlisHSPlasH " + getattr(sph, "__version__", "2.19") + " DFSPH",
                    "threads": os.environ.get("OMP_NUM_THREADS", "all"),
                    "fluid": n_fluid,
                    "boundary": n_boundary,
                    "steps": n0,
                    "mean_dt": sim_s / n0,
                    "wall_per_sim": wall / sim_s,
                    "particle_steps_per_s": n0 * n_fluid / wall,
                    "max_height": float(max(fluid.getPosition(i)[1] for i in range(n_fluid))),
                }
            ),
            flush=True,
        )
        base.cleanup()


if __name__ == "__main__":
    main()
