"""Expected SysId constants of flywheel-sim's plant, derived from its physical parameters.

Independent of tools/sysid: motor constants come from robotpy-wpimath's DCMotor (WPILib's
own table), not from the project's motors.def.

Plant, flywheel side (omega rad/s, gearing G = motor turns per flywheel turn):
    I = (V - G omega / Kv) / R                          (N motors: R, Kt as WPILib's DCMotor(N))
    J domega/dt = G Kt I - b omega - tau_c sgn(omega)
Solve for V:
    V = (R J / (G Kt)) domega/dt + (G / Kv + b R / (G Kt)) omega + (tau_c R / (G Kt)) sgn(omega)
so  kA = R J / (G Kt),  kV = G / Kv + b R / (G Kt),  kS = tau_c R / (G Kt).
V is the motor terminal voltage. The log records exactly that, so the battery's internal
resistance (the sag) does not enter: a fit against the commanded voltage at a sagging bus
would see R + R_batt instead of R.
"""

from wpimath.system.plant import DCMotor

MOTORS = {
    "NEO": DCMotor.NEO,
    "Falcon500": DCMotor.falcon500,
    "KrakenX60": DCMotor.krakenX60,
    "CIM": DCMotor.CIM,
}


def expected(motor, motors, gearing, inertia, viscous, coulomb):
    m = MOTORS[motor](motors)
    k = m.R / (gearing * m.Kt)
    return {
        "ks": coulomb * k,
        "kv": gearing / m.Kv + viscous * k,
        "ka": inertia * k,
    }
