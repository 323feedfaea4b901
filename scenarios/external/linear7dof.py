#!/usr/bin/env python3
"""An external build for twincar: the 7-DOF full car with linear (small-angle) kinematics, written
independently of twincar's Rust code (corner forces summed by Newton-Euler, no hand-assembled
matrices; RK4 time stepping), carrying the suspension parts the vehicle file gives: anti-roll bars,
damper force-velocity curves, bump and rebound stops and tyres that lift off.

It follows the contract in docs/external.md: reads $TWINCAR_VEHICLE (vehicle TOML) and
$TWINCAR_INPUTS (time, height_*, rate_*), writes $TWINCAR_OUT (time and the standard channels).
Pure standard library (Python >= 3.11 for tomllib), so it runs wherever CI has python3.

Usage: linear7dof.py [STEP]   (STEP: the largest RK4 sub-step, s; default 1e-4)
"""
import bisect
import csv
import math
import os
import sys
import tomllib

CORNERS = ["fl", "fr", "rl", "rr"]
KEYS = ["front_left", "front_right", "rear_left", "rear_right"]


class Table:
    """Piecewise linear through (x[i], f[i]), continued past the ends with the end slopes: the
    shape of a damper curve and of a stop's force-deflection law."""

    def __init__(self, x, f):
        self.x, self.f = list(x), list(f)

    def __call__(self, v):
        x, f = self.x, self.f
        i = min(max(bisect.bisect_right(x, v) - 1, 0), len(x) - 2)
        return f[i] + (f[i + 1] - f[i]) / (x[i + 1] - x[i]) * (v - x[i])


def stop_law(stop):
    """A stop's force (>= 0, pushing the travel back) against its travel from static equilibrium
    towards it; None without a stop."""
    if stop is None:
        return None
    clearance = stop["clearance"]
    if "stiffness" in stop:
        k = stop["stiffness"]
        return lambda travel: k * (travel - clearance) if travel > clearance else 0.0
    table = Table(stop["deflection"], stop["force"])
    return lambda travel: table(travel - clearance) if travel > clearance else 0.0


def load_vehicle(path):
    with open(path, "rb") as f:
        v = tomllib.load(f)
    b = v["body"]
    g = v.get("gravity", 9.81)
    corners = []
    for i, key in enumerate(KEYS):
        axle = dict(v["front"] if i < 2 else v["rear"])
        axle.update(v.get("corners", {}).get(key, {}))
        x = b["cg_to_front_axle"] if i < 2 else -b["cg_to_rear_axle"]
        track = b["track_front"] if i < 2 else b["track_rear"]
        y = track / 2 if i % 2 == 0 else -track / 2
        # The curve as written is the one to run (already scaled to `damping`).
        curve = axle.get("damper")
        damper = Table(curve["velocity"], curve["force"]) if curve else None
        # The bar belongs to the axle: [front] or [rear] only.
        bar = (v["front"] if i < 2 else v["rear"]).get("anti_roll_stiffness", 0.0)
        corners.append(dict(axle, x=x, y=y, bar_rate=bar / track**2, damper_law=damper,
                            bump=stop_law(axle.get("bump_stop")),
                            rebound=stop_law(axle.get("rebound_stop"))))
    return b, corners, g, v.get("tyre_lift_off", False)


class Car:
    def __init__(self, body, corners, g, lift_off):
        self.b, self.c, self.g, self.lift_off = body, corners, g, lift_off
        # Compressions at static equilibrium, where the stops' travel is measured from.
        self.s0 = [0.0] * 4

    def tyre(self, c, deflection, rate, linear=False):
        """Total tyre load: kt*d + ct*d' with d the tyre's compression (road height minus wheel
        height, the free tyre's length zero). Unilateral: max(0, that) in contact (d > 0), else 0."""
        load = c["tyre_stiffness"] * deflection + c["tyre_damping"] * rate
        if linear or not self.lift_off:
            return load
        return load if deflection > 0.0 and load > 0.0 else 0.0

    def suspension(self, i, s, sd, s_across, linear=False):
        """Force resisting compression s (rate sd) at corner i: spring, bar, damper, stops."""
        c = self.c[i]
        left = i % 2 == 0
        # The bar's pair of forces, +-K/t^2 (s_left - s_right).
        diff = s - s_across if left else s_across - s
        bar = c["bar_rate"] * diff if left else -c["bar_rate"] * diff
        force = c["spring_stiffness"] * s + bar
        if linear or c["damper_law"] is None:
            force += c["damping"] * sd
        else:
            force += c["damper_law"](sd)
        if not linear:
            travel = s - self.s0[i]
            if c["bump"]:
                force += c["bump"](travel)
            if c["rebound"]:
                force -= c["rebound"](-travel)
        return force

    def corner_forces(self, q, qd, w, wd, linear=False):
        """Suspension and tyre force at each corner."""
        z, phi, theta = q[0], q[1], q[2]
        zd, phid, thetad = qd[0], qd[1], qd[2]
        s, sd = [], []
        for i, c in enumerate(self.c):
            s.append(q[3 + i] - (z + c["y"] * phi - c["x"] * theta))
            sd.append(qd[3 + i] - (zd + c["y"] * phid - c["x"] * thetad))
        susp = [self.suspension(i, s[i], sd[i], s[i ^ 1], linear) for i in range(4)]
        tyre = [self.tyre(c, w[i] - q[3 + i], wd[i] - qd[3 + i], linear)
                for i, c in enumerate(self.c)]
        return susp, tyre

    def accelerations(self, q, qd, w, wd, linear=False):
        """Generalised accelerations [z, roll, pitch, wheels] from the forces at each corner.
        Roll lifts the left side (+y), pitch lowers the nose (+x goes down)."""
        susp, tyre = self.corner_forces(q, qd, w, wd, linear)
        force = -self.b["mass"] * self.g
        roll_moment = pitch_moment = 0.0
        wheel_acc = []
        for i, c in enumerate(self.c):
            force += susp[i]
            roll_moment += c["y"] * susp[i]
            pitch_moment += -c["x"] * susp[i]
            m = c["unsprung_mass"]
            wheel_acc.append((tyre[i] - susp[i] - m * self.g) / m)
        return [force / self.b["mass"], roll_moment / self.b["roll_inertia"],
                pitch_moment / self.b["pitch_inertia"]] + wheel_acc

    def static(self, w):
        """q with zero acceleration at rest on road heights w: Gaussian elimination on the
        Jacobian of the linear laws (springs, bars, bilateral tyres: the stops and the damper
        carry nothing at rest) found column by column, exact because they are linear in q."""
        zero = [0.0] * 7
        a0 = self.accelerations(zero, zero, w, [0.0] * 4, linear=True)
        jac = []
        for j in range(7):
            e = [0.0] * 7
            e[j] = 1.0
            aj = self.accelerations(e, zero, w, [0.0] * 4, linear=True)
            jac.append([aj[i] - a0[i] for i in range(7)])
        a = [[jac[j][i] for j in range(7)] + [-a0[i]] for i in range(7)]
        for col in range(7):
            piv = max(range(col, 7), key=lambda r: abs(a[r][col]))
            a[col], a[piv] = a[piv], a[col]
            for r in range(7):
                if r != col:
                    f = a[r][col] / a[col][col]
                    a[r] = [a[r][k] - f * a[col][k] for k in range(8)]
        q = [a[i][7] / a[i][i] for i in range(7)]
        self.s0 = [q[3 + i] - (q[0] + c["y"] * q[1] - c["x"] * q[2])
                   for i, c in enumerate(self.c)]
        return q

    def derivative(self, state, w, wd):
        return state[7:] + self.accelerations(state[:7], state[7:], w, wd)


def main():
    body, corners, g, lift_off = load_vehicle(os.environ["TWINCAR_VEHICLE"])
    car = Car(body, corners, g, lift_off)
    with open(os.environ["TWINCAR_INPUTS"], newline="") as f:
        rows = list(csv.DictReader(f))
    t = [float(r["time"]) for r in rows]
    # A common height offset is an exact rigid heave: remove it so that absolute road elevations
    # (hundreds of metres) do not cost precision.
    ref = sum(float(rows[0]["height_" + c]) for c in CORNERS) / 4
    h = [[float(r["height_" + c]) - ref for c in CORNERS] for r in rows]
    rate = [[float(r["rate_" + c]) for c in CORNERS] for r in rows]
    dt = t[1] - t[0] if len(t) > 1 else 1.0
    # The parts' knees, stop contacts and lift-offs are stepped over, not located: each costs
    # RK4 its order for one sub-step, so the sub-step is kept short (docs/external.md).
    step = float(sys.argv[1]) if len(sys.argv) > 1 else 1e-4
    sub = max(1, math.ceil(dt / step))
    hs = dt / sub

    q0 = car.static(h[0])
    state = q0 + [0.0] * 7
    out = []
    for k in range(len(t)):
        q, qd = state[:7], state[7:]
        acc = car.accelerations(q, qd, h[k], rate[k])
        _, tyre = car.corner_forces(q, qd, h[k], rate[k])
        row = [t[k], q[0] - q0[0], q[1] - q0[1], q[2] - q0[2], acc[0], acc[1], acc[2]]
        row += [q[3 + i] - q0[3 + i] for i in range(4)]
        for i, c in enumerate(corners):
            bz = q[0] + c["y"] * q[1] - c["x"] * q[2]
            row.append(q[3 + i] - bz - car.s0[i])
        row += tyre
        out.append(row)
        if k + 1 == len(t):
            break
        # First-order hold between samples: heights linear, rate constant over the step.
        slope = [(h[k + 1][i] - h[k][i]) / dt for i in range(4)]
        for s in range(sub):
            def road(tau):
                return [h[k][i] + slope[i] * tau for i in range(4)]
            tau = s * hs
            k1 = car.derivative(state, road(tau), slope)
            k2 = car.derivative([x + hs / 2 * d for x, d in zip(state, k1)], road(tau + hs / 2), slope)
            k3 = car.derivative([x + hs / 2 * d for x, d in zip(state, k2)], road(tau + hs / 2), slope)
            k4 = car.derivative([x + hs * d for x, d in zip(state, k3)], road(tau + hs), slope)
            state = [x + hs / 6 * (a + 2 * b + 2 * c + d)
                     for x, a, b, c, d in zip(state, k1, k2, k3, k4)]

    names = (["time", "heave", "roll", "pitch", "heave_acc", "roll_acc", "pitch_acc"]
             + ["wheel_" + c for c in CORNERS] + ["susp_" + c for c in CORNERS]
             + ["tyre_" + c for c in CORNERS])
    with open(os.environ["TWINCAR_OUT"], "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(names)
        for row in out:
            w.writerow([repr(x) for x in row])


if __name__ == "__main__":
    sys.exit(main())
