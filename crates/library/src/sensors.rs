//! Sensors: ideal, powerless measurements that turn physical variables into signals.

use crate::partial::two_port::{self, A as P, B as N};
use kirchhoff_model::{
    Alias, Check, Component, ComponentType, Domain, Eval, Model, Params, Port, Scalar, Start, UnitRule,
};

kirchhoff_model::parameters! {
    /// Position of a translational flange; draws no force.
    law: "dy/dt = flange.v; y(0) = x0; flange.f = 0";
    pub struct PositionSensor {
        x0: "m", Check::Finite, "initial position", default 0.0;
    }
}

kirchhoff_model::slots! {
    physical FLANGE;
    signal POSITION;
}

impl Component for PositionSensor {
    fn ports(&self) -> Vec<Port> {
        vec![
            Port::physical("flange", Domain::Translational, "measured flange"),
            Port::output("y", "position [m]"),
        ]
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["position integrates velocity"]
    }
    fn aliases(&self) -> Vec<Alias> {
        vec![Alias::constant(FLANGE.through(), 0.0)]
    }
    fn starts(&self) -> Vec<Start> {
        vec![Start::fixed(POSITION, self.x0)]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        r[0] = e.dsignal(POSITION) - e.across(FLANGE);
    }
    fn unit_rules(&self, _p: &Params) -> Vec<UnitRule> {
        vec![UnitRule::is(POSITION.port(), UnitRule::dim_of("m"))]
    }
}

kirchhoff_model::with_law! {
    /// A sensor that reads its port's across variable and draws no through variable.
    law: "y = port's across variable; port's through variable = 0";
    pub struct AcrossSensor {
        domain: Domain,
    }
}

kirchhoff_model::slots! {
    physical PORT;
    signal Y;
}

impl Component for AcrossSensor {
    fn ports(&self) -> Vec<Port> {
        vec![
            Port::physical("port", self.domain, "measured port"),
            Port::output("y", "the across variable (SI)"),
        ]
    }
    fn equations(&self) -> Vec<&'static str> {
        Vec::new()
    }
    fn aliases(&self) -> Vec<Alias> {
        vec![Alias::constant(PORT.through(), 0.0), Alias::equal(Y, PORT.across())]
    }
    fn residuals<S: Scalar>(&self, _e: &Eval<S>, _r: &mut [S]) {}
    fn unit_rules(&self, _p: &Params) -> Vec<UnitRule> {
        vec![UnitRule::is(Y.port(), UnitRule::dim_of(self.domain.across().1))]
    }
}

kirchhoff_model::with_law! {
    /// Current through the sensor, p → n; zero voltage drop.
    law: "p.v = n.v; y = p.i = −n.i";
    pub struct CurrentSensor;
}

kirchhoff_model::slots! {
    after N;
    signal CURRENT;
}

impl Component for CurrentSensor {
    fn ports(&self) -> Vec<Port> {
        vec![
            Port::physical("p", Domain::Electrical, "current enters here"),
            Port::physical("n", Domain::Electrical, "and leaves here"),
            Port::output("y", "current [A]"),
        ]
    }
    fn equations(&self) -> Vec<&'static str> {
        Vec::new()
    }
    fn aliases(&self) -> Vec<Alias> {
        vec![
            Alias::equal(N.across(), P.across()),
            two_port::flow_through(),
            Alias::equal(CURRENT, P.through()),
        ]
    }
    fn residuals<S: Scalar>(&self, _e: &Eval<S>, _r: &mut [S]) {}
    fn unit_rules(&self, _p: &Params) -> Vec<UnitRule> {
        vec![UnitRule::is(CURRENT.port(), UnitRule::dim_of("A"))]
    }
}

/// Position sensor.
pub static POSITION_SENSOR: ComponentType = ComponentType {
    name: "PositionSensor",
    domain: "sensors",
    summary: "position of a translational flange as a signal",
    doc: PositionSensor::LAW,
    params: PositionSensor::PARAMS,
    build: |p| Ok(Box::new(PositionSensor::from_params(p)) as Box<dyn Model>),
};

macro_rules! across_sensor {
    ($stat:ident, $name:literal, $domain:expr, $what:literal) => {
        #[doc = $what]
        pub static $stat: ComponentType = ComponentType {
            name: $name,
            domain: "sensors",
            summary: $what,
            doc: AcrossSensor::LAW,
            params: &[],
            build: |_| Ok(Box::new(AcrossSensor { domain: $domain }) as Box<dyn Model>),
        };
    };
}
across_sensor!(
    VELOCITY_SENSOR,
    "VelocitySensor",
    Domain::Translational,
    "velocity of a flange [m/s] as a signal"
);
across_sensor!(
    SPEED_SENSOR,
    "SpeedSensor",
    Domain::Rotational,
    "angular velocity of a shaft [rad/s] as a signal"
);
across_sensor!(
    PRESSURE_SENSOR,
    "PressureSensor",
    Domain::Hydraulic,
    "absolute pressure of a port [Pa] as a signal"
);
across_sensor!(VOLTAGE_SENSOR, "PotentialSensor", Domain::Electrical, "potential of a pin [V] as a signal");

/// Current sensor.
pub static CURRENT_SENSOR: ComponentType = ComponentType {
    name: "CurrentSensor",
    domain: "sensors",
    summary: "current through a branch [A] as a signal (zero voltage drop)",
    doc: CurrentSensor::LAW,
    params: &[],
    build: |_| Ok(Box::new(CurrentSensor) as Box<dyn Model>),
};
