//! What a model's variable table is made of. Each model declares its variables
//! once, in one table of [`Variable`]s; the model description, the
//! documentation page and every getter and setter are driven by it.

use crate::model::Model;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
    Independent,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
}

/// The most inputs a model may have (input slots are a fixed array so that
/// instances and FMU states need no allocation for them).
pub const MAX_INPUTS: usize = 8;

/// Where a variable's value lives and how it is reached.
pub enum Access<M: Model> {
    Time,
    /// A model input, stored in the instance's input slot `slot`.
    Input {
        slot: usize,
        start: f64,
    },
    RealParam {
        get: fn(&M::Params) -> f64,
        set: fn(&mut M::Params, f64),
    },
    /// The value is checked against the declared range before `set` sees it.
    IntParam {
        get: fn(&M::Params) -> i32,
        set: fn(&mut M::Params, i32),
    },
    BoolParam {
        get: fn(&M::Params) -> bool,
        set: fn(&mut M::Params, bool),
    },
    /// Computed from the parameters (through the model's cached `Derived`).
    RealCalculated(fn(&M::Derived, &M::Params) -> f64),
    RealOutput(fn(&M::Observation, &M::Params) -> f64),
    /// Entry `index` of an array the observation holds (one per body, element,
    /// lash …): one reader serves every entry, so the model's layout can
    /// generate the variables instead of listing them.
    RealOutputAt {
        get: fn(&M::Observation, &M::Params, usize) -> f64,
        index: usize,
    },
    IntOutput(fn(&M::Observation) -> i32),
    IntOutputAt {
        get: fn(&M::Observation, usize) -> i32,
        index: usize,
    },
    BoolOutput(fn(&M::Observation) -> bool),
}

impl<M: Model> Clone for Access<M> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<M: Model> Copy for Access<M> {}

/// What an output or a derivative depends on, for the model structure.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dependencies {
    /// Not stated: an importer must assume every input and state.
    Unstated,
    /// Exactly these variables, by name: inputs and continuous states (for
    /// outputs and derivatives), inputs, parameters and `time` (at initialisation).
    On(&'static [&'static str]),
    /// Every continuous state of Model Exchange (`ModelExchangeInfo::states`)
    /// and these variables (inputs).
    OnStatesAnd(&'static [&'static str]),
    /// At initialisation: every parameter, and these variables (inputs). For
    /// what the model's whole quasi-static start sets: the parameters reach
    /// it through the element laws, the inertias, the drags and the road load.
    OnParametersAnd(&'static [&'static str]),
}

impl Dependencies {
    /// The variables named, parameters included, as a table resolves them.
    pub fn names<M: Model>(self, table: &VariableTable<M>) -> Option<Vec<&'static str>> {
        match self {
            Dependencies::Unstated => None,
            Dependencies::On(names) => Some(names.to_vec()),
            Dependencies::OnStatesAnd(names) => Some(
                M::description().model_exchange.map_or(&[][..], |me| me.states).iter().chain(names).copied().collect(),
            ),
            Dependencies::OnParametersAnd(names) => Some(
                table
                    .variables
                    .iter()
                    .filter(|v| v.causality == Causality::Parameter)
                    .map(|v| v.name)
                    .chain(names.iter().copied())
                    .collect(),
            ),
        }
    }
}

pub struct Variable<M: Model> {
    pub name: &'static str,
    pub vr: u32,
    pub causality: Causality,
    pub variability: Variability,
    pub unit: &'static str,
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub description: &'static str,
    pub access: Access<M>,
    /// For outputs and derivatives: what they depend on directly.
    pub dependencies: Dependencies,
    /// For initial unknowns (outputs, calculated parameters, derivatives):
    /// what they depend on in initialisation mode, among the knowns there:
    /// inputs, parameters (`initial="exact"`) and `time`, the start time.
    pub initial_dependencies: Dependencies,
    /// For a derivative: the name of the continuous state it is the derivative of.
    pub derivative_of: Option<&'static str>,
}

impl<M: Model> Clone for Variable<M> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<M: Model> Copy for Variable<M> {}

impl<M: Model> Variable<M> {
    /// The independent variable, simulation time in s, at value reference 0.
    pub const fn time() -> Self {
        Variable {
            name: "time",
            vr: 0,
            causality: Causality::Independent,
            variability: Variability::Continuous,
            unit: "s",
            min: None,
            max: None,
            description: "Simulation time",
            access: Access::Time,
            dependencies: Dependencies::Unstated,
            initial_dependencies: Dependencies::Unstated,
            derivative_of: None,
        }
    }

    pub fn var_type(&self) -> VarType {
        match self.access {
            Access::Time
            | Access::Input { .. }
            | Access::RealParam { .. }
            | Access::RealCalculated(_)
            | Access::RealOutput(_)
            | Access::RealOutputAt { .. } => VarType::Real,
            Access::IntParam { .. } | Access::IntOutput(_) | Access::IntOutputAt { .. } => VarType::Integer,
            Access::BoolParam { .. } | Access::BoolOutput(_) => VarType::Boolean,
        }
    }

    pub fn is_parameter(&self) -> bool {
        matches!(self.access, Access::RealParam { .. } | Access::IntParam { .. } | Access::BoolParam { .. })
    }

    /// Start value as the model description states it (parameters and inputs).
    pub fn start(&self) -> Option<String> {
        let d = M::Params::default();
        match self.access {
            Access::Input { start, .. } => Some(fmt_real(start)),
            Access::RealParam { get, .. } => Some(fmt_real(get(&d))),
            Access::IntParam { get, .. } => Some(get(&d).to_string()),
            Access::BoolParam { get, .. } => Some(get(&d).to_string()),
            _ => None,
        }
    }

    /// Allowed-range text for error messages.
    pub fn range_text(&self) -> String {
        match (self.min, self.max) {
            (Some(a), Some(b)) => format!("[{a}, {b}]"),
            (Some(a), None) => format!("[{a}, inf)"),
            (None, Some(b)) => format!("(-inf, {b}]"),
            (None, None) => "any finite value".into(),
        }
    }

    /// A finite value inside the declared range, or why not.
    pub fn check_range(&self, x: f64, function: &str) -> Result<(), String> {
        if !x.is_finite() {
            return Err(format!("{function}: {} = {x} rejected: not a finite number", self.name));
        }
        if self.min.is_some_and(|m| x < m) || self.max.is_some_and(|m| x > m) {
            return Err(format!(
                "{function}: {} = {x} rejected: allowed range {} {}",
                self.name,
                self.range_text(),
                self.unit
            ));
        }
        Ok(())
    }
}

/// Shortest text that reads back to the same f64.
pub fn fmt_real(v: f64) -> String {
    format!("{v:?}")
}

/// A model's variables with a lookup by value reference. Value references are
/// unique across types, so a tool that keys by reference alone cannot mix up
/// two variables.
pub struct VariableTable<M: Model> {
    pub variables: &'static [Variable<M>],
    position: Vec<Option<u16>>,
}

impl<M: Model> VariableTable<M> {
    /// Indexes the table; a duplicate name or value reference, an input slot
    /// out of range or a derivative of an unknown state is a defect of the
    /// model and stops here (the model's tests build every table).
    pub fn new(variables: &'static [Variable<M>]) -> Self {
        let mut position: Vec<Option<u16>> = Vec::new();
        for (i, v) in variables.iter().enumerate() {
            let at = v.vr as usize;
            if position.len() <= at {
                position.resize(at + 1, None);
            }
            assert!(position[at].is_none(), "value reference {} used twice ({})", v.vr, v.name);
            assert!(variables[..i].iter().all(|w| w.name != v.name), "variable name {} used twice", v.name);
            position[at] = Some(u16::try_from(i).expect("fewer than 65536 variables"));
            if let Access::Input { slot, .. } = v.access {
                assert!(slot < MAX_INPUTS, "{}: input slot {slot} beyond {MAX_INPUTS}", v.name);
            }
            if let Some(state) = v.derivative_of {
                assert!(variables.iter().any(|w| w.name == state), "{} is the derivative of unknown {state}", v.name);
            }
        }
        VariableTable { variables, position }
    }

    pub fn find(&self, vr: u32) -> Option<&'static Variable<M>> {
        let at = self.position.get(vr as usize).copied().flatten()?;
        Some(&self.variables[at as usize])
    }

    /// The variable with this reference and type, or an error naming the function.
    pub fn lookup(&self, var_type: VarType, vr: u32, function: &str) -> Result<&'static Variable<M>, String> {
        match self.find(vr) {
            Some(v) if v.var_type() == var_type => Ok(v),
            Some(v) => Err(format!(
                "{function}: value reference {vr} is {} of type {:?}, not {var_type:?}",
                v.name,
                v.var_type()
            )),
            None => Err(format!("{function}: unknown value reference {vr} for type {var_type:?}")),
        }
    }

    pub fn by_name(&self, name: &str) -> Option<&'static Variable<M>> {
        self.variables.iter().find(|v| v.name == name)
    }

    /// The inputs' start values by slot.
    pub fn input_starts(&self) -> [f64; MAX_INPUTS] {
        let mut starts = [0.0; MAX_INPUTS];
        for v in self.variables {
            if let Access::Input { slot, start } = v.access {
                starts[slot] = start;
            }
        }
        starts
    }

    /// 1-based index of a variable in model-description order.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.variables.iter().position(|v| v.name == name).map(|i| i + 1)
    }

    /// Every real parameter in its declared range.
    pub fn check_parameter_ranges(&self, p: &M::Params) -> Result<(), String> {
        for v in self.variables {
            if let Access::RealParam { get, .. } = v.access {
                v.check_range(get(p), "parameter check")?;
            }
        }
        Ok(())
    }
}
