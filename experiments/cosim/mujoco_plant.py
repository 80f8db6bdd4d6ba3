#!/usr/bin/env python3
"""MuJoCo as an independent plant for aphri, and the co-simulation client.

The model is the same URDF + TOML manifest that aphri loads
(models/hexarotor_arm.toml), imported into MuJoCo. Nothing here shares code
with aphri: the plant's accelerations are MuJoCo's (mj_forward), the rotor and
human forces are applied through MuJoCo's own kinematics (mj_applyFT).

Conventions (identical to aphri's, book/src/conventions.md):
  p_b     base link origin (= vehicle CoM) in the world frame
  quat_b  base-to-world attitude, (w, x, y, z)
  nu      (v_b world frame, omega_b base frame, dq_a) = MuJoCo's free-joint qvel
  u       (rotor thrusts in manifest order [N], joint torques in q_A order [N m])
  w_h     human wrench (force at the EE link origin, torque), world frame
Rotor i applies thrust f_i along its link's z axis at the link origin and the
reaction torque -s_i c_d f_i about that axis (s_i = +1 ccw, -1 cw).

Subcommands:
  dynamics-check  MuJoCo's qacc against M^-1 (G u + J' w_h - c - g) from
                  `aphri inspect` at random states, inputs and wrenches.
  run             the co-simulation client: drives `aphri control --stdio`,
                  integrates the plant with its own RK4 (Munthe-Kaas on SO(3)).
  bench           MuJoCo's own time per mj_step with its RK4 integrator.
"""

import argparse
import json
import math
import re
import shlex
import subprocess
import sys
import time
import tomllib
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np

GRAVITY = 9.81
# dynamics-check passes when max|qacc_mujoco - qdd_aphri| <= TOL * max(1, max|qdd_aphri|):
# both sides are exact rigid-body algorithms in double precision, so they
# agree to round-off amplified by the conditioning of M (observed ~1e-13).
CHECK_TOLERANCE = 1e-9


# ----------------------------------------------------------------------------
# Rotations
# ----------------------------------------------------------------------------

def skew(v):
    """The cross-product matrix [v]x."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def quat_mul(a, b):
    """Hamilton product a * b, quaternions as (w, x, y, z)."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return np.array([
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    ])


def quat_exp(xi):
    """Unit quaternion of the rotation vector xi (exact exponential map)."""
    theta = math.sqrt(xi @ xi)
    if theta < 1e-6:
        s = 0.5 - theta * theta / 48.0  # sin(theta/2)/theta
    else:
        s = math.sin(0.5 * theta) / theta
    return np.array([math.cos(0.5 * theta), s * xi[0], s * xi[1], s * xi[2]])


def quat_to_matrix(q):
    """Rotation matrix of a unit quaternion (w, x, y, z)."""
    res = np.zeros(9)
    mujoco.mju_quat2Mat(res, np.asarray(q, dtype=float))
    return res.reshape(3, 3)


def rpy_matrix(rpy):
    """R = Rz(yaw) Ry(pitch) Rx(roll), the URDF (and scenario) convention."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def rpy_quat(rpy):
    """Unit quaternion (w, x, y, z) of R = Rz Ry Rx."""
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, rpy_matrix(rpy).reshape(9))
    return q


def right_jacobian_inv(xi):
    """Inverse right Jacobian of SO(3): I + [xi]x/2 + k(theta) [xi]x^2."""
    t2 = xi @ xi
    if t2 < 1e-6:
        k = 1.0 / 12.0 + t2 / 720.0
    else:
        t = math.sqrt(t2)
        k = 1.0 / t2 - (1.0 + math.cos(t)) / (2.0 * t * math.sin(t))
    s = skew(xi)
    return np.eye(3) + 0.5 * s + k * (s @ s)


# ----------------------------------------------------------------------------
# Model: manifest, URDF, MuJoCo
# ----------------------------------------------------------------------------

def load_manifest(path):
    """The manifest TOML, with the URDF path resolved against its directory."""
    path = Path(path)
    with open(path, "rb") as f:
        man = tomllib.load(f)
    man["urdf_path"] = path.parent / man["urdf"]
    return man


def parse_urdf(path):
    """Links' inertials and the movable joints in aphri's q_A order.

    aphri orders joints depth-first from the root, the child joints of a link
    in declaration order; fixed joints get no coordinate.
    """
    root = ET.parse(path).getroot()
    inertials = {}
    for link in root.findall("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue
        origin = inertial.find("origin")
        xyz = [float(x) for x in (origin.get("xyz", "0 0 0") if origin is not None else "0 0 0").split()]
        rpy = [float(x) for x in (origin.get("rpy", "0 0 0") if origin is not None else "0 0 0").split()]
        i = inertial.find("inertia")
        tensor = np.array([
            [float(i.get("ixx")), float(i.get("ixy")), float(i.get("ixz"))],
            [float(i.get("ixy")), float(i.get("iyy")), float(i.get("iyz"))],
            [float(i.get("ixz")), float(i.get("iyz")), float(i.get("izz"))],
        ])
        rot = rpy_matrix(rpy)
        inertials[link.get("name")] = {
            "mass": float(inertial.find("mass").get("value")),
            "com": np.array(xyz),
            "inertia": rot @ tensor @ rot.T,  # about the CoM, link axes
        }
    children = {}
    for joint in root.findall("joint"):
        children.setdefault(joint.find("parent").get("link"), []).append(joint)
    child_links = {j.find("child").get("link") for j in root.findall("joint")}
    (base,) = [l.get("name") for l in root.findall("link") if l.get("name") not in child_links]
    joints = []

    def walk(link):
        for joint in children.get(link, []):
            if joint.get("type") != "fixed":
                lim = joint.find("limit")
                lo, hi = (-math.inf, math.inf)
                if joint.get("type") != "continuous":
                    lo, hi = float(lim.get("lower")), float(lim.get("upper"))
                joints.append({"name": joint.get("name"), "type": joint.get("type"),
                               "lower": lo, "upper": hi, "effort": float(lim.get("effort"))})
            walk(joint.find("child").get("link"))

    walk(base)
    return {"base": base, "inertials": inertials, "joints": joints}


class Plant:
    """The manifest's robot in MuJoCo, with aphri's state and input conventions."""

    def __init__(self, manifest_path):
        self.manifest = load_manifest(manifest_path)
        self.urdf = parse_urdf(self.manifest["urdf_path"])
        self.model = self._compile()
        self.data = mujoco.MjData(self.model)
        m, man = self.model, self.manifest

        def body(name):
            return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)

        self.base = body(man["base_link"])
        self.ee = body(man["ee_link"])
        rot = man["rotors"]
        self.rotors = [body(name) for name in rot["links"]]
        if min([self.base, self.ee] + self.rotors) < 0:
            raise SystemExit("mujoco_plant: a manifest link is missing from the compiled model")
        self.spin = np.array([{"ccw": 1.0, "cw": -1.0}[s] for s in rot["spin"]])
        self.c_f = float(rot["thrust_coefficient"])
        self.c_d = float(rot["drag_to_thrust"])
        self.speed_min, self.speed_max = float(rot["speed_min"]), float(rot["speed_max"])
        self.tau_up, self.tau_down = float(rot["time_constant_up"]), float(rot["time_constant_down"])
        self.n_p = len(self.rotors)
        self.joints = self.urdf["joints"]
        self.n_a = len(self.joints)
        jid = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j["name"]) for j in self.joints]
        self.qadr = np.array([m.jnt_qposadr[j] for j in jid])  # aphri q_A order -> qpos
        self.dadr = np.array([m.jnt_dofadr[j] for j in jid])   # aphri q_A order -> qvel
        self.vperm = np.concatenate([np.arange(6), self.dadr])  # aphri nu order -> qvel
        self.lower = np.array([j["lower"] for j in self.joints])
        self.upper = np.array([j["upper"] for j in self.joints])
        self.effort = np.array([j["effort"] for j in self.joints])
        self.home = np.array(man.get("arm", {}).get("home", [0.0] * self.n_a), dtype=float)
        self.qfrc = np.zeros(m.nv)

    def _compile(self):
        """URDF -> MjModel: fixed links kept as bodies, a free joint on the root,
        no geometry, contacts, limits, damping or armature."""
        text = Path(self.manifest["urdf_path"]).read_text()
        # MuJoCo's URDF import fuses bodies on fixed joints into their parent
        # (the rotor and EE frames would vanish) and may compute inertias from
        # geometry: turn both off, and drop the visual geometry.
        extension = ('<mujoco><compiler fusestatic="false" discardvisual="true" '
                     'inertiafromgeom="false" balanceinertia="false" boundmass="0" '
                     'boundinertia="0"/></mujoco>')
        text, n = re.subn(r"(<robot\b[^>]*>)", lambda mo: mo.group(1) + extension, text, count=1)
        if n != 1:
            raise SystemExit("mujoco_plant: no <robot> element in the URDF")
        spec = mujoco.MjSpec.from_string(text)
        for geom in list(spec.geoms):
            spec.delete(geom)
        spec.body(self.manifest["base_link"]).add_freejoint()
        for joint in spec.joints:
            joint.limited = mujoco.mjtLimited.mjLIMITED_FALSE
            joint.actfrclimited = mujoco.mjtLimited.mjLIMITED_FALSE
            joint.damping[:] = 0.0
            joint.armature = 0.0
            joint.frictionloss = 0.0
            joint.stiffness[:] = 0.0
        model = spec.compile()
        model.opt.gravity[:] = (0.0, 0.0, -GRAVITY)
        model.opt.disableflags |= (mujoco.mjtDisableBit.mjDSBL_CONTACT
                                   | mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
                                   | mujoco.mjtDisableBit.mjDSBL_LIMIT)
        return model

    def check_inertias(self, tol=1e-12):
        """Largest difference between the compiled body inertias (mass, CoM,
        tensor about the CoM in link axes) and the URDF's; raises above tol."""
        m, worst = self.model, 0.0
        for i in range(1, m.nbody):
            name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, i)
            ref = self.urdf["inertials"].get(name, {"mass": 0.0, "com": None, "inertia": np.zeros((3, 3))})
            rot = quat_to_matrix(m.body_iquat[i])
            tensor = rot @ np.diag(m.body_inertia[i]) @ rot.T
            diffs = [abs(m.body_mass[i] - ref["mass"]), np.abs(tensor - ref["inertia"]).max()]
            if ref["com"] is not None:
                diffs.append(np.abs(m.body_ipos[i] - ref["com"]).max())
            worst = max(worst, *diffs)
            if max(diffs) > tol:
                raise SystemExit(f"mujoco_plant: body {name}: compiled inertia differs from the URDF by {max(diffs):.3e}")
        return worst

    # --- state ------------------------------------------------------------

    def set_state(self, p, quat, qa, v, omega, dqa):
        """Writes an aphri state into MjData (qpos, qvel)."""
        d = self.data
        d.qpos[0:3], d.qpos[3:7], d.qpos[self.qadr] = p, quat, qa
        d.qvel[0:3], d.qvel[3:6], d.qvel[self.dadr] = v, omega, dqa

    def ee_position(self):
        """EE link origin in the world (after kinematics)."""
        return self.data.xpos[self.ee].copy()

    # --- forces and accelerations -------------------------------------------

    def generalized_force(self, thrust, tau_a, w_h):
        """qfrc (MuJoCo dof order) of the rotor thrusts and drag torques, the
        joint torques and the human wrench; kinematics must be current."""
        m, d, q = self.model, self.data, self.qfrc
        q[:] = 0.0
        for i, b in enumerate(self.rotors):
            z = d.xmat[b].reshape(3, 3)[:, 2]
            f = thrust[i] * z
            mujoco.mj_applyFT(m, d, f, -self.spin[i] * self.c_d * f, d.xpos[b], b, q)
        if w_h is not None:
            mujoco.mj_applyFT(m, d, np.asarray(w_h[:3], float), np.asarray(w_h[3:], float),
                              d.xpos[self.ee], self.ee, q)
        q[self.dadr] += tau_a
        return q

    def acceleration(self, p, quat, qa, v, omega, dqa, thrust, tau_a, w_h, stops=None):
        """nu-dot in aphri order from MuJoCo's forward dynamics. `stops`, if
        given, is a function (qa, dqa) -> joint-stop torques."""
        m, d = self.model, self.data
        self.set_state(p, quat, qa, v, omega, dqa)
        mujoco.mj_fwdPosition(m, d)
        tau = tau_a if stops is None else tau_a + stops(qa, dqa)
        d.qfrc_applied[:] = self.generalized_force(thrust, tau, w_h)
        mujoco.mj_forwardSkip(m, d, mujoco.mjtStage.mjSTAGE_POS, 1)
        return d.qacc[self.vperm].copy()


def run_inspect(aphri, manifest, states):
    """M, c, g, J, G... per state from `aphri inspect` (JSON lines)."""
    lines = "".join(json.dumps(s) + "\n" for s in states)
    out = subprocess.run([str(aphri), "inspect", str(manifest)], input=lines,
                         capture_output=True, text=True)
    if out.returncode != 0:
        raise SystemExit(f"mujoco_plant: aphri inspect failed ({out.returncode}): {out.stderr}")
    return [json.loads(l) for l in out.stdout.splitlines() if l.strip()]


def describe_joints(aphri, manifest):
    """aphri's joint order, from `aphri inspect --describe`."""
    out = subprocess.run([str(aphri), "inspect", str(manifest), "--describe"],
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout)["joints"]


def check_joint_order(plant, aphri, manifest):
    """The URDF walk here must give aphri's q_A order."""
    theirs = describe_joints(aphri, manifest)
    ours = [j["name"] for j in plant.joints]
    if theirs != ours:
        raise SystemExit(f"mujoco_plant: joint order {ours} differs from aphri's {theirs}")


# ----------------------------------------------------------------------------
# dynamics-check
# ----------------------------------------------------------------------------

def cmd_dynamics_check(args):
    """MuJoCo's qacc against aphri's M^-1 (G u + J' w_h - c - g) at random
    states; also M, the bias c + g and the EE position, for diagnosis."""
    plant = Plant(args.model)
    check_joint_order(plant, args.aphri, args.model)
    inertia_diff = plant.check_inertias()
    rng = np.random.default_rng(args.seed)
    n_a, n_p = plant.n_a, plant.n_p
    cases = []
    for _ in range(args.states):
        quat = rng.normal(size=4)
        quat /= np.linalg.norm(quat)
        lo = np.where(np.isfinite(plant.lower), plant.lower, -math.pi)
        hi = np.where(np.isfinite(plant.upper), plant.upper, math.pi)
        state = {"p_b": rng.uniform(-2, 2, 3).tolist(), "quat_b": quat.tolist(),
                 "q_a": rng.uniform(lo, hi).tolist(), "v_b": rng.normal(size=3).tolist(),
                 "omega_b": rng.normal(size=3).tolist(), "dq_a": rng.normal(size=n_a).tolist()}
        u = np.concatenate([rng.uniform(0.0, 15.0, n_p), rng.uniform(-plant.effort, plant.effort)])
        w_h = np.concatenate([rng.normal(0, 5, 3), rng.normal(0, 0.5, 3)])
        cases.append((state, u, w_h))
    terms = run_inspect(args.aphri, args.model, [c[0] for c in cases])
    worst = {"qacc": 0.0, "qacc_rel": 0.0, "M": 0.0, "bias": 0.0, "ee": 0.0}
    for (s, u, w_h), t in zip(cases, terms):
        M, G, J = np.array(t["M"]), np.array(t["G"]), np.array(t["J"])
        c, g = np.array(t["c"]), np.array(t["g"])
        qdd = np.linalg.solve(M, G @ u + J.T @ w_h - c - g)
        acc = plant.acceleration(np.array(s["p_b"]), np.array(s["quat_b"]), np.array(s["q_a"]),
                                 np.array(s["v_b"]), np.array(s["omega_b"]), np.array(s["dq_a"]),
                                 u[:n_p], u[n_p:], w_h)
        d, m = plant.data, plant.model
        full = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, full)
        perm = plant.vperm
        diff = np.abs(acc - qdd).max()
        worst["qacc"] = max(worst["qacc"], diff)
        worst["qacc_rel"] = max(worst["qacc_rel"], diff / max(1.0, np.abs(qdd).max()))
        worst["M"] = max(worst["M"], np.abs(full[np.ix_(perm, perm)] - M).max())
        worst["bias"] = max(worst["bias"], np.abs(d.qfrc_bias[perm] - (c + g)).max())
        worst["ee"] = max(worst["ee"], np.abs(plant.ee_position() - np.array(t["ee"]["p"])).max())
    ok = worst["qacc_rel"] <= CHECK_TOLERANCE
    print(json.dumps({"states": args.states, "seed": args.seed,
                      "max_abs_qacc_diff": worst["qacc"], "max_rel_qacc_diff": worst["qacc_rel"],
                      "max_abs_M_diff": worst["M"], "max_abs_bias_diff": worst["bias"],
                      "max_abs_ee_diff_m": worst["ee"], "max_inertia_diff": inertia_diff,
                      "tolerance": CHECK_TOLERANCE, "pass": bool(ok)}))
    return 0 if ok else 1


# ----------------------------------------------------------------------------
# Scenario
# ----------------------------------------------------------------------------

class ScenarioError(Exception):
    """A scenario this plant cannot run, with the key path in the message."""


def _take(table, path, allowed):
    """Copy of `table` after refusing keys not in `allowed`."""
    table = dict(table or {})
    for key in table:
        if key not in allowed:
            raise ScenarioError(f"[{path}] {key}: not supported by the MuJoCo plant "
                                f"(supported: {', '.join(sorted(allowed))})")
    return table


def _is_neutral(value, key=""):
    """A setting that changes nothing: false, 0 (1 for scales and factors),
    "none", empty; `seed` keys never matter."""
    if key == "seed":
        return True
    if isinstance(value, dict):
        return all(_is_neutral(v, k) for k, v in value.items())
    if isinstance(value, list):
        return all(_is_neutral(v, key) for v in value)
    if isinstance(value, bool):
        return value is False
    if isinstance(value, (int, float)):
        return value == (1 if ("scale" in key or "factor" in key) else 0)
    if isinstance(value, str):
        return value in ("", "none")
    return False


def load_scenario(path):
    """The settings of a scenario that concern the plant, with their defaults."""
    path = Path(path)
    with open(path, "rb") as f:
        sc = tomllib.load(f)
    if "model" not in sc or "duration" not in sc:
        raise ScenarioError("the scenario needs top-level `model` and `duration`")
    out = {"model": path.parent / sc["model"], "duration": float(sc["duration"])}
    rates = _take(sc.get("rates"), "rates", {"control", "physics", "integrator"})
    out["control"] = int(rates.get("control", 1000))
    out["physics"] = int(rates.get("physics", 2000))
    if out["control"] <= 0 or out["physics"] % out["control"] != 0:
        raise ScenarioError(f"[rates] physics = {out['physics']} must be a positive multiple of control = {out['control']}")
    if rates.get("integrator", "rk4") != "rk4":
        raise ScenarioError(f"[rates] integrator = {rates['integrator']!r}: the MuJoCo plant has only \"rk4\"")
    ini = _take(sc.get("initial"), "initial", {"base_position", "base_rpy", "joints"})
    out["base_position"] = np.array(ini.get("base_position", [0.0, 0.0, 1.5]), dtype=float)
    out["base_rpy"] = np.array(ini.get("base_rpy", [0.0, 0.0, 0.0]), dtype=float)
    out["joints"] = ini.get("joints")
    plant = _take(sc.get("plant"), "plant", {"rotors", "arm", "mismatch", "noise"})
    for section in ("mismatch", "noise"):
        if not _is_neutral(plant.get(section, {})):
            raise ScenarioError(f"[plant.{section}]: the MuJoCo plant is the nominal, noise-free model; "
                                f"remove the section or make it neutral")
    rot = _take(plant.get("rotors"), "plant.rotors", {"lag", "speed_limits"})
    arm = _take(plant.get("arm"), "plant.arm", {"torque_limits", "joint_stops", "stop_stiffness", "stop_damping"})
    out["lag"] = bool(rot.get("lag", False))
    out["speed_limits"] = bool(rot.get("speed_limits", True))
    out["torque_limits"] = bool(arm.get("torque_limits", True))
    out["joint_stops"] = bool(arm.get("joint_stops", True))
    out["stop_stiffness"] = float(arm.get("stop_stiffness", 1000.0))
    out["stop_damping"] = float(arm.get("stop_damping", 5.0))
    human = sc.get("human", {"kind": "none"})
    kind = human.get("kind", "none")
    if kind == "none":
        _take(human, "human", {"kind"})
        out["human"] = None
    elif kind == "pulse-train":
        _take(human, "human", {"kind", "amplitude", "direction", "start", "width", "gap", "count", "edge"})
        missing = {"amplitude", "direction", "start", "width", "gap", "count"} - set(human)
        if missing:
            raise ScenarioError(f"[human] pulse-train needs {', '.join(sorted(missing))}")
        out["human"] = PulseTrain(**{k: v for k, v in human.items() if k != "kind"})
    else:
        raise ScenarioError(f"[human] kind = {kind!r}: the MuJoCo plant supports \"none\" and \"pulse-train\"")
    meas = _take(sc.get("measurement"), "measurement", {"wrench"})
    out["measure_wrench"] = bool(meas.get("wrench", True))
    return out


def raised_cosine(x):
    """The ramp from 0 at x = 0 to 1 at x = 1."""
    return 0.5 * (1.0 - math.cos(math.pi * x))


class PulseTrain:
    """`count` force pulses of `amplitude` N along `direction` (world frame),
    pulse k on for t in [s_k, s_k + width), s_k = start + k (width + gap).
    With edge > 0 each pulse ramps up and down by a raised cosine of length
    `edge` inside it. The arithmetic follows aphri-sim's PulseTrain
    operation for operation, so both plants see the same wrench bit for bit."""

    def __init__(self, amplitude, direction, start, width, gap, count, edge=0.0):
        d = np.array(direction, dtype=float)
        if d.shape != (3,) or not np.all(np.isfinite(d)) or not np.linalg.norm(d) > 0:
            raise ScenarioError("[human] direction must be a non-zero [x, y, z]")
        if not (start >= 0 and width > 0 and gap >= 0 and count >= 1 and 0 <= edge <= 0.5 * width):
            raise ScenarioError("[human] needs start >= 0, width > 0, gap >= 0, count >= 1, "
                                "0 <= edge <= width / 2")
        self.force = d / np.linalg.norm(d) * float(amplitude)
        self.start, self.width, self.period = float(start), float(width), float(width) + float(gap)
        self.count, self.edge = int(count), float(edge)

    def onset(self, k):
        return self.start + k * self.period

    def profile(self, t):
        """The pulse envelope in [0, 1] at time t."""
        if t < self.start:
            return 0.0
        # The last onset at or before t: the guess by division is corrected
        # against onset() itself, so the edges are exactly those of onset(k).
        k = min(int(math.floor((t - self.start) / self.period)), self.count - 1)
        if k + 1 < self.count and t >= self.onset(k + 1):
            k += 1
        elif k > 0 and t < self.onset(k):
            k -= 1
        u = t - self.onset(k)
        if u >= self.width:
            return 0.0
        if u < self.edge:
            return raised_cosine(u / self.edge)
        if u > self.width - self.edge:
            return raised_cosine((self.width - u) / self.edge)
        return 1.0

    def wrench(self, t):
        """(force, torque) world frame at time t."""
        return np.concatenate([self.force * self.profile(t), np.zeros(3)])


# ----------------------------------------------------------------------------
# run: the co-simulation client
# ----------------------------------------------------------------------------

class Bridge:
    """`aphri control --stdio SCENARIO`: one JSON line out, one back."""

    def __init__(self, command):
        self.proc = subprocess.Popen(command, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     text=True, bufsize=1)

    def step(self, t, state, w_h):
        msg = {"t": t, "state": {k: v.tolist() for k, v in state.items()}, "w_h": w_h.tolist()}
        try:
            self.proc.stdin.write(json.dumps(msg) + "\n")
            self.proc.stdin.flush()
            line = self.proc.stdout.readline()
        except BrokenPipeError:
            line = ""
        if not line:
            raise SystemExit(f"mujoco_plant: the controller ended at t = {t} (exit {self.proc.wait()})")
        try:
            reply = json.loads(line)
        except ValueError as e:
            raise SystemExit(f"mujoco_plant: the controller's answer at t = {t} is not JSON ({e}): {line!r}")
        if "error" in reply:
            raise SystemExit(f"mujoco_plant: the controller refused the step at t = {t}: {reply['error']}")
        return reply

    def close(self):
        self.proc.stdin.close()
        self.proc.wait()


class Actuators:
    """The plant's rotor and arm models, as set in the scenario."""

    def __init__(self, plant, sc):
        self.p, self.sc = plant, sc
        self.f_min, self.f_max = plant.c_f * plant.speed_min ** 2, plant.c_f * plant.speed_max ** 2

    def ideal_thrust(self, u_p):
        """The command clipped to [c_f w_min^2, c_f w_max^2], or to >= 0 without
        speed limits (a propeller does not pull)."""
        if self.sc["speed_limits"]:
            return np.clip(u_p, self.f_min, self.f_max)
        return np.maximum(np.asarray(u_p, float), 0.0)

    def commanded_speed(self, u_p):
        """w_c = sqrt(f_c / c_f) of the clipped command (so w_c is in the speed
        range when the limits are on)."""
        return np.sqrt(self.ideal_thrust(u_p) / self.p.c_f)

    def arm_torque(self, u_a):
        return np.clip(u_a, -self.p.effort, self.p.effort) if self.sc["torque_limits"] else np.array(u_a, float)

    def speed_rate(self, w_c, w):
        """First-order lag, separate spin-up and spin-down time constants."""
        return (w_c - w) / np.where(w_c > w, self.p.tau_up, self.p.tau_down)

    def stops(self, qa, dqa):
        """Unilateral spring-damper at the URDF limits (pushes, never pulls)."""
        k, c = self.sc["stop_stiffness"], self.sc["stop_damping"]
        over, under = qa - self.p.upper, self.p.lower - qa
        tau = np.where(over > 0, np.minimum(0.0, -k * over - c * dqa), 0.0)
        return tau + np.where(under > 0, np.maximum(0.0, k * under - c * dqa), 0.0)


def rk4_step(plant, act, x, held, h):
    """One RK4 (Munthe-Kaas) step of the plant state x = dict(p, quat, qa, v,
    omega, dqa, w) with the inputs `held` = (tau_a, w_c or thrust, w_h)."""
    n_a = plant.n_a
    tau_a, drive, w_h = held
    lag = act.sc["lag"]
    stops = act.stops if act.sc["joint_stops"] else None
    # Flat part y = (p, qa, v, omega, dqa, w); rotation through xi.
    y0 = np.concatenate([x["p"], x["qa"], x["v"], x["omega"], x["dqa"], x["w"]])
    iq, iv, io, idq, iw = 3, 3 + n_a, 6 + n_a, 9 + n_a, 9 + 2 * n_a

    def deriv(y, xi):
        quat = quat_mul(x["quat"], quat_exp(xi))
        w = y[iw:]
        thrust = plant.c_f * w * w if lag else drive
        acc = plant.acceleration(y[0:3], quat, y[iq:iv], y[iv:io], y[io:idq], y[idq:iw],
                                 thrust, tau_a, w_h, stops)
        wdot = act.speed_rate(drive, w) if lag else np.zeros_like(w)
        dy = np.concatenate([y[iv:io], y[idq:iw], acc, wdot])
        dxi = right_jacobian_inv(xi) @ y[io:idq]
        return dy, dxi

    k1, d1 = deriv(y0, np.zeros(3))
    k2, d2 = deriv(y0 + 0.5 * h * k1, 0.5 * h * d1)
    k3, d3 = deriv(y0 + 0.5 * h * k2, 0.5 * h * d2)
    k4, d4 = deriv(y0 + h * k3, h * d3)
    y = y0 + (k1 + 2.0 * (k2 + k3) + k4) * (h / 6.0)
    xi = (d1 + (d2 + d3) * 2.0 + d4) * (h / 6.0)
    return {"p": y[0:3], "quat": quat_mul(x["quat"], quat_exp(xi)), "qa": y[iq:iv],
            "v": y[iv:io], "omega": y[io:idq], "dqa": y[idq:iw], "w": y[iw:]}


def log_header(n_p, n_a):
    """CSV columns, `name[unit]`."""
    cols = ["t[s]"] + [f"p_b_{a}[m]" for a in "xyz"] + [f"quat_b_{a}[1]" for a in "wxyz"]
    cols += [f"q_a_{i + 1}[rad]" for i in range(n_a)] + [f"v_b_{a}[m/s]" for a in "xyz"]
    cols += [f"omega_b_{a}[rad/s]" for a in "xyz"] + [f"dq_a_{i + 1}[rad/s]" for i in range(n_a)]
    cols += [f"ee_{a}[m]" for a in "xyz"] + [f"u_{i + 1}[N]" for i in range(n_p)]
    cols += [f"u_{n_p + i + 1}[N m]" for i in range(n_a)] + [f"thrust_{i + 1}[N]" for i in range(n_p)]
    cols += [f"w_{i + 1}[rev/s]" for i in range(n_p)]
    cols += [f"w_h_f{a}[N]" for a in "xyz"] + [f"w_h_t{a}[N m]" for a in "xyz"]
    return cols


def cmd_run(args):
    """Closes the loop: MuJoCo plant here, `aphri control --stdio` there."""
    try:
        sc = load_scenario(args.scenario)
    except (ScenarioError, KeyError, TypeError, ValueError) as e:
        print(f"mujoco_plant: {args.scenario}: {e}", file=sys.stderr)
        return 2
    plant = Plant(sc["model"])
    check_joint_order(plant, args.aphri, sc["model"])
    plant.check_inertias()
    act = Actuators(plant, sc)
    n_p, n_a = plant.n_p, plant.n_a
    n_sub = sc["physics"] // sc["control"]
    h = 1.0 / sc["physics"]
    steps = int(round(sc["duration"] * sc["control"]))
    qa0 = np.array(sc["joints"] if sc["joints"] is not None else plant.home, dtype=float)
    if qa0.shape != (n_a,):
        raise SystemExit(f"mujoco_plant: [initial] joints must have {n_a} entries")
    x = {"p": sc["base_position"], "quat": rpy_quat(sc["base_rpy"]), "qa": qa0,
         "v": np.zeros(3), "omega": np.zeros(3), "dqa": np.zeros(n_a), "w": np.zeros(n_p)}
    human = sc["human"]
    wrench = (lambda t: human.wrench(t)) if human else (lambda t: np.zeros(6))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.controller:
        command = shlex.split(args.controller) + [str(args.scenario)]
    else:
        command = [str(args.aphri), "control", "--stdio", str(args.scenario)]
    bridge = Bridge(command)
    not_optimal, wall = 0, time.perf_counter()
    with open(out / "mujoco_log.csv", "w") as log:
        log.write(",".join(log_header(n_p, n_a)) + "\n")
        for k in range(steps + 1):
            t_k = k / sc["control"]
            w_h = wrench(t_k)
            state = {"p_b": x["p"], "quat_b": x["quat"], "q_a": x["qa"],
                     "v_b": x["v"], "omega_b": x["omega"], "dq_a": x["dqa"]}
            reply = bridge.step(t_k, state, w_h if sc["measure_wrench"] else np.zeros(6))
            not_optimal += reply.get("status") != "optimal"
            u = np.array(reply["u"], dtype=float)
            if u.shape != (n_p + n_a,):
                raise SystemExit(f"mujoco_plant: the controller sent {u.size} inputs, expected {n_p + n_a}")
            tau_a = act.arm_torque(u[n_p:])
            if sc["lag"]:
                drive = act.commanded_speed(u[:n_p])
                if k == 0:
                    x["w"] = drive.copy()
                thrust = plant.c_f * x["w"] ** 2
                speed = x["w"]
            else:
                drive = thrust = act.ideal_thrust(u[:n_p])
                speed = np.sqrt(np.maximum(thrust, 0.0) / plant.c_f)
            plant.set_state(x["p"], x["quat"], x["qa"], x["v"], x["omega"], x["dqa"])
            mujoco.mj_kinematics(plant.model, plant.data)
            row = np.concatenate([[t_k], x["p"], x["quat"], x["qa"], x["v"], x["omega"], x["dqa"],
                                  plant.ee_position(), u, thrust, speed, w_h])
            log.write(",".join(repr(float(r)) for r in row) + "\n")
            if k == steps:
                break
            for j in range(n_sub):
                # The human wrench is held over each physics step, taken at its start.
                w_h_j = w_h if j == 0 else wrench(t_k + j * h)
                x = rk4_step(plant, act, x, (tau_a, drive, w_h_j), h)
            if not all(np.all(np.isfinite(v)) for v in x.values()):
                print(f"mujoco_plant: non-finite state after t = {t_k}", file=sys.stderr)
                break
    bridge.close()
    print(json.dumps({"steps": k + 1, "duration_s": t_k, "not_optimal_steps": int(not_optimal),
                      "wall_s": time.perf_counter() - wall, "log": str(out / "mujoco_log.csv")}))
    return 0


# ----------------------------------------------------------------------------
# bench
# ----------------------------------------------------------------------------

def hover_force(plant):
    """qfrc (MuJoCo order) of the rotor thrusts and joint torques that hold
    the home state at rest: the allocation from MuJoCo's rotor frames."""
    m, d = plant.model, plant.data
    plant.set_state([0, 0, 1.5], [1, 0, 0, 0], plant.home, np.zeros(3), np.zeros(3), np.zeros(plant.n_a))
    mujoco.mj_forward(m, d)
    # Columns: the generalized force of a unit thrust on each rotor.
    cols = [plant.generalized_force(np.eye(plant.n_p)[i], np.zeros(plant.n_a), None).copy()
            for i in range(plant.n_p)]
    A = np.array(cols).T
    base = d.qfrc_bias[:6]
    thrust = np.linalg.lstsq(A[:6], base, rcond=None)[0]
    return plant.generalized_force(thrust, d.qfrc_bias[plant.dadr] - A[plant.dadr] @ thrust, None).copy()


def cmd_bench(args):
    """Median ns per mj_step with MuJoCo's RK4 at 1/physics, hover input held."""
    plant = Plant(args.model)
    m, d = plant.model, plant.data
    qfrc = hover_force(plant)
    m.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    m.opt.timestep = 1.0 / args.physics
    per_step = []
    for _ in range(args.repeats):
        mujoco.mj_resetData(m, d)
        plant.set_state([0, 0, 1.5], [1, 0, 0, 0], plant.home, np.zeros(3), np.zeros(3), np.zeros(plant.n_a))
        d.qfrc_applied[:] = qfrc
        step = mujoco.mj_step
        t0 = time.perf_counter_ns()
        for _ in range(args.steps):
            step(m, d)
        per_step.append((time.perf_counter_ns() - t0) / args.steps)
    drift = float(np.abs(d.qpos[0:3] - [0, 0, 1.5]).max())
    print(json.dumps({"physics_hz": args.physics, "steps": args.steps, "repeats": args.repeats,
                      "integrator": "mujoco RK4 (mj_step)", "mujoco": mujoco.__version__,
                      "median_ns_per_step": float(np.median(per_step)),
                      "min_ns_per_step": float(np.min(per_step)), "hover_drift_m": drift}))
    return 0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("dynamics-check", help="MuJoCo's qacc against aphri inspect's M, c, g, G, J")
    p.add_argument("--model", required=True, type=Path)
    p.add_argument("--aphri", required=True, type=Path)
    p.add_argument("--states", type=int, default=50)
    p.add_argument("--seed", type=int, default=1)
    p.set_defaults(func=cmd_dynamics_check)
    p = sub.add_parser("run", help="co-simulation: MuJoCo plant, aphri control --stdio")
    p.add_argument("scenario", type=Path)
    p.add_argument("--aphri", required=True, type=Path)
    p.add_argument("--out", required=True, type=Path)
    p.add_argument("--controller", help="another controller speaking the protocol, instead of "
                   "`APHRI control --stdio` (a shell-quoted command; the scenario path is appended)")
    p.set_defaults(func=cmd_run)
    p = sub.add_parser("bench", help="MuJoCo's own time per RK4 step")
    p.add_argument("--model", required=True, type=Path)
    p.add_argument("--physics", type=int, default=2000)
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--repeats", type=int, default=25)
    p.set_defaults(func=cmd_bench)
    args = ap.parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
