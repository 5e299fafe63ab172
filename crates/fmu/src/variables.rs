//! The FMU's variables and their value references, from the netlist's declared interface
//! (`inputs:`, `outputs:`, `parameters:`) and the compiled model (its states).
//!
//! Value references are the positions in one list, in this order: the parameters, the inputs,
//! the outputs, the continuous states, their derivatives. The export (the model description)
//! and the runtime (the instance behind the C functions) build the list with the same code from
//! the same model file, so they agree by construction; the GUID ties the two together.

use kirchhoff_compiler::Dae;
use kirchhoff_netlist::Netlist;

/// What a variable is, and where its value lives.
#[derive(Clone, Debug, PartialEq)]
pub enum Role {
    /// Exported parameter `k` of the netlist (`parameters:`).
    Parameter(usize),
    /// Input `k` (`inputs:`); `comp` is its component's index in the compiled model.
    Input {
        /// Position among the inputs.
        k: usize,
        /// The input component's index in [`Dae::components`].
        comp: usize,
    },
    /// Output `k` (`outputs:`).
    Output(usize),
    /// A continuous state: IDA's unknown `ida`, state number `k`.
    State {
        /// Position among the states.
        k: usize,
        /// IDA's index.
        ida: usize,
    },
    /// The derivative of state `k` (value reference of the state: `of`).
    Derivative {
        /// Position among the states.
        k: usize,
        /// IDA's index.
        ida: usize,
        /// Value reference of the state.
        of: u32,
    },
}

/// One model variable as the model description lists it.
#[derive(Clone, Debug, PartialEq)]
pub struct Variable {
    /// Its name (`cylinder.bulk_modulus`, `x`, `der(load.x)`).
    pub name: String,
    /// Value reference.
    pub vr: u32,
    /// What it is.
    pub role: Role,
    /// SI unit (`"1"` for none).
    pub unit: String,
    /// Start value where the variable has one (parameters, inputs).
    pub start: Option<f64>,
    /// A short description.
    pub description: String,
}

impl Variable {
    /// FMI causality.
    pub fn causality(&self) -> &'static str {
        match self.role {
            Role::Parameter(_) => "parameter",
            Role::Input { .. } => "input",
            Role::Output(_) => "output",
            Role::State { .. } | Role::Derivative { .. } => "local",
        }
    }

    /// FMI variability.
    pub fn variability(&self) -> &'static str {
        match self.role {
            Role::Parameter(_) => "fixed",
            _ => "continuous",
        }
    }

    /// FMI initial, where the attribute is given.
    pub fn initial(&self) -> Option<&'static str> {
        match self.role {
            Role::Parameter(_) => Some("exact"),
            Role::Input { .. } => None,
            Role::Output(_) | Role::State { .. } | Role::Derivative { .. } => Some("calculated"),
        }
    }
}

/// Every variable of the FMU, with the positions of each kind.
#[derive(Clone, Debug, PartialEq)]
pub struct Variables {
    /// All, in value-reference order.
    pub all: Vec<Variable>,
    /// IDA's indices of the continuous states, in state order.
    pub states: Vec<usize>,
    /// Number of parameters, inputs and outputs (the states and derivatives follow).
    pub n_params: usize,
    /// Number of inputs.
    pub n_inputs: usize,
    /// Number of outputs.
    pub n_outputs: usize,
}

impl Variables {
    /// The variables of `netlist` compiled to `dae`. Fails when an input's component is missing
    /// from the compiled model (it cannot be: the parser made it).
    pub fn new(netlist: &Netlist, dae: &Dae) -> Result<Variables, String> {
        let mut all = Vec::new();
        let mut push = |name: String, role: Role, unit: String, start: Option<f64>, description: String| {
            let vr = all.len() as u32;
            all.push(Variable { name, vr, role, unit, start, description });
        };
        for (k, p) in netlist.parameters.iter().enumerate() {
            let unit = if p.unit.is_empty() { "1".to_string() } else { p.unit.clone() };
            push(p.path.clone(), Role::Parameter(k), unit, Some(p.value), format!("parameter {}", p.path));
        }
        let comps = dae.components();
        for (k, input) in netlist.inputs.iter().enumerate() {
            let comp = comps
                .iter()
                .position(|c| c.name == input.name)
                .ok_or_else(|| format!("input `{}` has no component in the compiled model", input.name))?;
            let c = &comps[comp];
            let unit = c.signal_units.first().copied().filter(|u| !u.is_empty()).unwrap_or("1");
            let start = netlist.component(&input.name).map_or(0.0, |d| d.params.get("start"));
            push(
                input.name.clone(),
                Role::Input { k, comp },
                unit.to_string(),
                Some(start),
                format!("input to {}", input.port),
            );
        }
        for (k, o) in dae.outputs.iter().enumerate() {
            let unit = if o.unit.is_empty() { "1" } else { o.unit };
            push(o.name.clone(), Role::Output(k), unit.to_string(), None, format!("output {}", o.name));
        }
        let states: Vec<usize> = (0..dae.n).filter(|&i| dae.differential[i]).collect();
        let first_state = (netlist.parameters.len() + netlist.inputs.len() + dae.outputs.len()) as u32;
        for (k, &ida) in states.iter().enumerate() {
            let unit = if dae.units[ida].is_empty() { "1" } else { dae.units[ida] };
            push(
                dae.names[ida].clone(),
                Role::State { k, ida },
                unit.to_string(),
                None,
                "continuous state".into(),
            );
        }
        for (k, &ida) in states.iter().enumerate() {
            let unit = derivative_unit(dae.units[ida]);
            let of = first_state + k as u32;
            push(
                format!("der({})", dae.names[ida]),
                Role::Derivative { k, ida, of },
                unit,
                None,
                String::new(),
            );
        }
        Ok(Variables {
            all,
            states,
            n_params: netlist.parameters.len(),
            n_inputs: netlist.inputs.len(),
            n_outputs: dae.outputs.len(),
        })
    }

    /// The variable with value reference `vr`.
    pub fn get(&self, vr: u32) -> Option<&Variable> {
        self.all.get(vr as usize)
    }

    /// Value reference of state `k`.
    pub fn state_vr(&self, k: usize) -> u32 {
        (self.n_params + self.n_inputs + self.n_outputs + k) as u32
    }

    /// Value reference of the derivative of state `k`.
    pub fn derivative_vr(&self, k: usize) -> u32 {
        (self.n_params + self.n_inputs + self.n_outputs + self.states.len() + k) as u32
    }
}

/// The unit of a quantity's time derivative: `unit/s`.
fn derivative_unit(unit: &str) -> String {
    match unit {
        "" | "1" => "1/s".to_string(),
        u if u.contains('/') || u.contains('*') => format!("({u})/s"),
        u => format!("{u}/s"),
    }
}
