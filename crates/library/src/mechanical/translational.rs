//! Translational mechanics: fixed point, mass, spring, damper and force.

use super::{mech_types, TRANSLATIONAL};

mech_types!(
    TRANSLATIONAL, "translational",
    fixed: T_FIXED, "Fixed", "fixed point (the flange does not move)", "flange.v = 0";
    body: MASS, "Mass",
        "m·dv/dt = flange.f (the force into the flange); dx/dt = v; x(0) = x0, v(0) = v0",
        "m", "kg", "mass",
        "x0", "m", "initial position", "v0", "m/s", "initial velocity";
    spring: T_SPRING, "Spring",
        "b.f = −a.f = k·s; ds/dt = b.v − a.v; s(0) = s0", "N/m", "initial elongation";
    damper: T_DAMPER, "Damper", "b.f = −a.f = d·(b.v − a.v)", "N*s/m";
    source: FORCE, "Force", "applies a force to a flange, from a parameter or a signal",
        "flange.f = −f: the source pushes the flange with f towards positive position",
        "f", "N", "force when the input `f` is unconnected"
);
