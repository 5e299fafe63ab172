//! Fixed volume of compressible fluid.

use kirchhoff_model::{
    Check, Component, ComponentType, Domain, Eval, Limit, Model, Port, Scalar, Start, View,
};

kirchhoff_model::parameters! {
    /// Fixed volume of compressible fluid; `p` and `q` name the pressure and the flow in at its port.
    /// With entrained air (`air_fraction` `a` > 0: the free-air volume fraction at `p_atm`), the
    /// effective bulk modulus falls at low pressure, `β_e = β·(1 + a·r)/(1 + a·r·β/(n·p))` with
    /// `r = (p_atm/p)^(1/n)`, `n` the polytropic exponent; `a = 0` (the default) is the pure liquid.
    law: "(volume/β_e(p))·dp/dt = q; β_e = bulk_modulus·(1 + air_fraction·(p_atm/p)^(1/polytropic))/(1 + air_fraction·(p_atm/p)^(1/polytropic)·bulk_modulus/(polytropic·p)); p = port.p, q = port.q; p(0) = p0";
    pub struct Volume {
        volume: "m^3", Check::Positive, "volume";
        bulk_modulus: "Pa", Check::Positive, "fluid bulk modulus", default 1.5e9;
        p0: "Pa", Check::Finite, "initial pressure (absolute)", default 1e5;
        air_fraction: "1", Check::Range(0.0, 0.5), "entrained free-air volume fraction at p_atm (0: none)", default 0.0;
        polytropic: "1", Check::Range(1.0, 1.4), "polytropic exponent n of the air (1 isothermal, 1.4 adiabatic)", default 1.0;
        p_atm: "Pa", Check::Positive, "pressure at which air_fraction is given", default 1e5;
    }
}

kirchhoff_model::slots! {
    physical PORT;
}

/// Entrained air ([`Volume`]'s law): `1/β_e(p) = (1 + a·r·β/(n·p))/(β·(1 + a·r))`,
/// `r = (p_atm/p)^(1/n)`, `a` the free-air volume fraction at `p_atm`.
pub(crate) fn inverse_bulk_modulus<S: Scalar>(p: S, beta: f64, a: f64, n: f64, p_atm: f64) -> S {
    let ar = (p.recip() * p_atm).powf(1.0 / n) * a;
    (ar * (beta / n) / p + 1.0) / ((ar + 1.0) * beta)
}

impl Component for Volume {
    fn ports(&self) -> Vec<Port> {
        vec![Port::physical("port", Domain::Hydraulic, "flow enters the volume")]
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["mass balance of the compressible volume"]
    }
    fn views(&self) -> Vec<View> {
        vec![
            View::new("p", "Pa", "pressure in the volume (= port.p)", PORT.across()),
            View::new("q", "m^3/s", "flow into the volume (= port.q)", PORT.through()),
        ]
    }
    fn starts(&self) -> Vec<Start> {
        vec![Start::fixed(PORT.across(), self.p0)]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        if self.air_fraction == 0.0 {
            r[0] = e.der_across(PORT) * (self.volume / self.bulk_modulus) - e.through(PORT);
        } else {
            r[0] = e.der_across(PORT)
                * (inverse_bulk_modulus(
                    e.across(PORT),
                    self.bulk_modulus,
                    self.air_fraction,
                    self.polytropic,
                    self.p_atm,
                ) * self.volume)
                - e.through(PORT);
        }
    }
    fn surfaces(&self) -> Vec<&'static str> {
        vec!["pressure (absolute)"]
    }
    fn limit(&self, _s: usize) -> Option<Limit> {
        Some(Limit::Pressure)
    }
    fn surface_values<S: Scalar>(&self, e: &Eval<S>, g: &mut [S]) {
        g[0] = e.across(PORT);
    }
}

/// Volume.
pub static VOLUME: ComponentType = ComponentType {
    name: "Volume",
    domain: "hydraulic",
    summary: "fixed volume of compressible fluid",
    doc: Volume::LAW,
    params: Volume::PARAMS,
    build: |p| Ok(Box::new(Volume::from_params(p)) as Box<dyn Model>),
};
