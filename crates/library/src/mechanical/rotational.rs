//! Rotational mechanics: fixed mount, inertia, spring, damper and torque.

use super::{mech_types, ROTATIONAL};

mech_types!(
    ROTATIONAL, "rotational",
    fixed: R_FIXED, "RotationalFixed", "fixed mount (the flange does not rotate)", "flange.w = 0";
    body: INERTIA, "Inertia",
        "j·dw/dt = flange.tau (the torque into the flange); dphi/dt = w; phi(0) = phi0, w(0) = w0",
        "j", "kg*m^2", "moment of inertia",
        "phi0", "rad", "initial angle", "w0", "rad/s", "initial angular velocity";
    spring: R_SPRING, "RotationalSpring",
        "b.tau = −a.tau = k·s; ds/dt = b.w − a.w (s: twist angle); s(0) = s0", "N*m/rad", "initial twist";
    damper: R_DAMPER, "RotationalDamper", "b.tau = −a.tau = d·(b.w − a.w)", "N*m*s/rad";
    source: TORQUE, "Torque", "applies a torque to a flange, from a parameter or a signal",
        "flange.tau = −tau: the source turns the flange with tau towards positive angle",
        "tau", "N*m", "torque when the input `tau` is unconnected"
);
