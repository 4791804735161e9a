"""WPILib (robotpy-wpimath) reference runs and the gaingen/replay plumbing the tests share.

The reference is WPILib's own LinearSystemLoop_1_1_1 (KalmanFilter_1_1_1 +
LinearQuadraticRegulator_1_1, 12 V), stepped as the tutorial does: setNextR, correct,
predict, U. The simulated plant is WPILib's LinearSystem driven by WPILib's u; its
measurements (seeded noise, disturbances) are what the replay tool is fed.
"""
import json
import os
import subprocess
from dataclasses import dataclass, field

import numpy as np
from wpimath.controller import LinearQuadraticRegulator_1_1
from wpimath.estimator import KalmanFilter_1_1_1
from wpimath.system import LinearSystemLoop_1_1_1
from wpimath.system.plant import DCMotor, LinearSystemId

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
GAINGEN = os.environ.get("GAINGEN", os.path.join(ROOT, "build/host/bin/gaingen"))
REPLAY = os.environ.get("REPLAY", os.path.join(ROOT, "build/host/bin/flywheel-replay"))
WORK = os.environ.get("CTL_WORK", os.path.join(ROOT, "build/tests/control/py"))
RATES = (50, 1000)
U_MAX = 12.0


@dataclass(frozen=True)
class Config:
    name: str
    model_std: float
    meas_std: float
    qelms: float = 8.0
    relms: float = 12.0
    kv: float = 0.0  # sysid model when kv > 0
    ka: float = 0.0
    motor: str = ""  # motor model otherwise
    motor_count: int = 1
    moi: float = 0.0
    gearing: float = 1.0
    time_scale: float = 1.0  # scenario timeline stretch (a heavy wheel needs seconds to spin up)

    def plant(self):
        if self.kv > 0:
            return LinearSystemId.identifyVelocitySystemRadians(self.kv, self.ka)
        motors = {"NEO": DCMotor.NEO, "Falcon500": DCMotor.falcon500, "CIM": DCMotor.CIM}
        return LinearSystemId.flywheelSystem(
            motors[self.motor](self.motor_count), self.moi, self.gearing
        )

    def gaingen_args(self):
        if self.kv > 0:
            model = ["--kv", repr(self.kv), "--ka", repr(self.ka)]
        else:
            model = ["--motor", self.motor, "--motor-count", str(self.motor_count),
                     "--moi", repr(self.moi), "--gearing", repr(self.gearing)]
        return model + [
            "--dt", ",".join(repr(1.0 / hz) for hz in RATES),
            "--model-std", repr(self.model_std), "--meas-std", repr(self.meas_std),
            "--qelms", repr(self.qelms), "--relms", repr(self.relms), "--json",
        ]


CONFIGS = [
    # The WPILib tutorial's identified flywheel.
    Config("tutorial_sysid", model_std=3.0, meas_std=0.01, kv=0.023, ka=0.001),
    # The tutorial's physical model, with its noise-tolerant filter tuning.
    Config("neo2_light", model_std=3.0, meas_std=0.2, motor="NEO", motor_count=2,
           moi=0.00032, gearing=1.0),
    # A heavy wheel with a filter that trusts the model: Kalman gain ~1e-3 at 1 kHz, Ad ~ 0.9997.
    Config("falcon2_heavy", model_std=1.3, meas_std=1.0, motor="Falcon500", motor_count=2,
           moi=0.05, gearing=1.0, time_scale=4.0),
]


def gains_json(cfg):
    """Runs gaingen for cfg, returns (path, parsed JSON)."""
    os.makedirs(WORK, exist_ok=True)
    path = os.path.join(WORK, cfg.name + ".json")
    if not os.access(GAINGEN, os.X_OK):
        raise AssertionError(f"gaingen not built at {GAINGEN}")
    res = subprocess.run([GAINGEN] + cfg.gaingen_args(), capture_output=True, text=True)
    assert res.returncode == 0, f"gaingen failed: {res.stderr}"
    with open(path, "w") as f:
        f.write(res.stdout)
    return path, json.loads(res.stdout)


@dataclass
class Run:
    r: np.ndarray
    y: np.ndarray
    u: np.ndarray
    xhat: np.ndarray
    x: np.ndarray = field(default=None)


def free_speed(plant):
    a = float(np.ravel(plant.A())[0])
    b = float(np.ravel(plant.B())[0])
    return -b / a * U_MAX


SCENARIOS = ["spin_up", "spin_down", "reversal", "saturation", "noisy", "ball_dips",
             "encoder_counts"]
COUNTS_PER_REV = 2048  # encoder_counts: y is whole counts per period, as the firmware sees


def scenario(name, w, t_real, time_scale):
    """Reference r(t), measurement noise std, and velocity dips (time, factor) per scenario."""
    t = t_real / time_scale
    r = np.zeros_like(t)
    noise = 0.002 * w
    dips = []
    if name == "spin_up":
        r[t >= 0.1] = 0.8 * w
    elif name == "spin_down":
        r[t < 2.0] = 0.8 * w
    elif name == "reversal":
        r[:] = 0.6 * w
        r[t >= 2.0] = -0.6 * w
    elif name == "saturation":  # far beyond free speed: u pinned at +12 V for 2.5 s
        r[:] = 3.0 * w
        r[t >= 2.5] = 0.5 * w
    elif name == "noisy":
        r[t >= 0.1] = 0.5 * w
        noise = 0.03 * w
    elif name == "encoder_counts":  # quantization instead of Gaussian noise
        r[t >= 0.1] = 0.6 * w
        noise = 0.0
    elif name == "hold":  # used after reset(x0 = 0.6 w): nothing should move
        r[:] = 0.6 * w
    elif name == "ball_dips":  # balls through a shooter: sudden 20 % velocity drops
        r[:] = 0.7 * w
        dips = [(1.0, 0.8), (1.6, 0.75), (2.2, 0.8), (2.8, 0.7)]
    else:
        raise ValueError(name)
    return r, noise, dips


def run_wpilib(cfg, hz, name, seconds=4.0, seed=1, x0=0.0):
    dt = 1.0 / hz
    plant = cfg.plant()
    kf = KalmanFilter_1_1_1(plant, [cfg.model_std], [cfg.meas_std], dt)
    lqr = LinearQuadraticRegulator_1_1(plant, [cfg.qelms], [cfg.relms], dt)
    loop = LinearSystemLoop_1_1_1(plant, lqr, kf, U_MAX, dt)
    n = int(round(seconds * cfg.time_scale * hz))
    t = np.arange(n) * dt
    w = free_speed(plant)
    r, noise, dips = scenario(name, w, t, cfg.time_scale)
    if x0:
        loop.reset([x0])
    rng = np.random.default_rng([seed, hz, sum(map(ord, name)), sum(map(ord, cfg.name))])
    y = np.empty(n)
    u = np.empty(n)
    xhat = np.empty(n)
    xs = np.empty(n)
    x = np.array([x0])
    dip_steps = {int(round(td * cfg.time_scale * hz)): f for td, f in dips}
    for k in range(n):
        if k in dip_steps:
            x = x * dip_steps[k]
        xs[k] = x[0]
        y[k] = x[0] + noise * rng.standard_normal()
        if name == "encoder_counts":
            enc_vel = 2.0 * np.pi / (COUNTS_PER_REV * dt)
            y[k] = np.round(x[0] / enc_vel) * enc_vel
        loop.setNextR([r[k]])
        loop.correct([y[k]])
        loop.predict(dt)
        u[k] = loop.U(0)
        xhat[k] = loop.xhat(0)
        x = plant.calculateX(x, [u[k]], dt)
    return Run(r=r, y=y, u=u, xhat=xhat, x=xs)


def replay(gains_path, impl, hz, r, y, exe=None, x0=None):
    """Runs flywheel-replay; returns (u, xhat) arrays."""
    exe = exe or REPLAY
    text = "r,y\n" + "".join(f"{float(a)!r},{float(b)!r}\n" for a, b in zip(r, y))
    args = [exe, "--gains", gains_path, "--impl", impl, "--rate", str(hz)]
    if x0 is not None:
        args += ["--x0", repr(float(x0))]
    res = subprocess.run(args, input=text, capture_output=True, text=True)
    assert res.returncode == 0, f"replay failed ({res.returncode}): {res.stderr}"
    lines = res.stdout.splitlines()
    assert lines[0] == "u,xhat", lines[0]
    out = np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]])
    assert out.shape == (len(r), 2), out.shape
    return out[:, 0], out[:, 1]
