//! An FMI 2.0 model description as this project writes them (`modelDescription/*.xml`):
//! [`parse`] reads it, [`check`] refuses what a wrong edit would break (FMI 2.0 §2.2, and the
//! project's own vendor annotation), each with a message that names the culprit.

use crate::xml;
use std::collections::{BTreeMap, BTreeSet, HashMap};

/// Attributes in document order.
pub type Attributes = Vec<(String, String)>;

/// One `<ScalarVariable>` and its type element.
#[derive(Debug, Default, Clone, PartialEq)]
pub struct Var {
    pub name: String,
    pub vr: u32,
    /// Real, Integer, Boolean, String or Enumeration.
    pub kind: String,
    pub causality: String,
    pub variability: String,
    pub initial: Option<String>,
    pub start: Option<String>,
    pub unit: Option<String>,
    pub display_unit: Option<String>,
    pub declared_type: Option<String>,
    /// FMI 2.0: the 1-based index of the variable this one is the derivative of.
    pub derivative: Option<usize>,
    pub min: Option<String>,
    pub max: Option<String>,
    /// The attributes of `<ScalarVariable>` and of its type element, in document order.
    pub attributes: Attributes,
    pub type_attributes: Attributes,
}

/// One `<Unknown>` of the ModelStructure, by 1-based variable index.
#[derive(Debug, Clone, PartialEq)]
pub struct Unknown {
    pub index: usize,
    pub dependencies: Option<Vec<usize>>,
    pub kinds: Option<Vec<String>>,
}

#[derive(Debug, Default, Clone, PartialEq)]
pub struct UnitDefinition {
    pub name: String,
    pub base_unit: Option<Attributes>,
    pub display_units: Vec<Attributes>,
}

#[derive(Debug, Default, Clone, PartialEq)]
pub struct SimpleType {
    pub attributes: Attributes,
    /// Real, Integer, Boolean, String or Enumeration, with its attributes.
    pub kind: String,
    pub kind_attributes: Attributes,
    pub items: Vec<Attributes>,
}

/// What this project reads of an FMI 2.0 model description.
#[derive(Debug, Default, Clone, PartialEq)]
pub struct Description {
    pub guid: String,
    pub identifier: String,
    /// Unit name → its display units.
    pub units: HashMap<String, BTreeSet<String>>,
    /// Enumeration type → its items (name, value).
    pub enums: BTreeMap<String, Vec<(String, i64)>>,
    pub vars: Vec<Var>,
    pub outputs: Vec<Unknown>,
    pub derivatives: Vec<Unknown>,
    pub initial_unknowns: Vec<Unknown>,
    /// What the FMI 3.0 description carries over, attributes in document order.
    pub root: Attributes,
    pub model_exchange: Option<Attributes>,
    pub co_simulation: Attributes,
    pub unit_definitions: Vec<UnitDefinition>,
    pub simple_types: Vec<SimpleType>,
    pub log_categories: Vec<Attributes>,
    pub default_experiment: Option<Attributes>,
    /// numberOfEventIndicators, and the variables that serve as them (Model Exchange), from
    /// the vendor annotation `<Tool name="dropjump-fmu"><Interface eventIndicators="…"/>`,
    /// z0 first.
    pub event_indicator_count: usize,
    pub event_indicators: Vec<u32>,
    /// FMI 3.0's input derivatives: (value reference of the derivative, of its input), from
    /// `<Tool name="dropjump-fmu"><Interface fmi3InputDerivatives="D:I ..."/>`.
    pub input_derivatives: Vec<(u32, u32)>,
    /// Bounds L of input derivatives the FMU refuses beyond |D| > L, declared in FMI 3.0 as
    /// `min="-L" max="L"` of `der(input)`: pairs (value reference D, L), from
    /// `<Interface fmi3InputDerivativeLimits="D:L ..."/>`.
    pub input_derivative_limits: Vec<(u32, f64)>,
    /// The variables whose `min` (`max`) is an open bound, refused itself: FMI has no
    /// exclusive bound, so `<Interface exclusiveMin="name …" exclusiveMax="name …"/>` says so.
    pub exclusive_min: BTreeSet<String>,
    pub exclusive_max: BTreeSet<String>,
}

/// One end of a variable's range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bound {
    pub value: f64,
    /// The bound itself is outside the range (FMI's `min`/`max` are closed; see
    /// [`Description::exclusive_min`]).
    pub open: bool,
}

/// The fixed range of a parameter or input: what the FMU refuses outside it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Domain {
    pub min: Option<Bound>,
    pub max: Option<Bound>,
}

impl Domain {
    pub fn contains(&self, x: f64) -> bool {
        let above = self
            .min
            .is_none_or(|b| if b.open { x > b.value } else { x >= b.value });
        let below = self
            .max
            .is_none_or(|b| if b.open { x < b.value } else { x <= b.value });
        x.is_finite() && above && below
    }
}

impl Description {
    pub fn var(&self, name: &str) -> Option<&Var> {
        self.vars.iter().find(|v| v.name == name)
    }

    pub fn var_by_vr(&self, vr: u32) -> Option<&Var> {
        self.vars.iter().find(|v| v.vr == vr)
    }

    /// The declared range of a variable with a `min` or a `max` (checked by [`check`]).
    pub fn domain(&self, v: &Var) -> Result<Option<Domain>, String> {
        let bound = |s: &Option<String>, open: &BTreeSet<String>, what: &str| {
            s.as_ref()
                .map(|s| {
                    let value = s
                        .parse::<f64>()
                        .ok()
                        .filter(|x| x.is_finite())
                        .ok_or_else(|| format!("{}: {what} {s:?} is not a number", v.name))?;
                    Ok::<_, String>(Bound {
                        value,
                        open: open.contains(&v.name),
                    })
                })
                .transpose()
        };
        let min = bound(&v.min, &self.exclusive_min, "min")?;
        let max = bound(&v.max, &self.exclusive_max, "max")?;
        Ok((min.is_some() || max.is_some()).then_some(Domain { min, max }))
    }
}

fn get<'a>(a: &'a HashMap<String, String>, key: &str, element: &str) -> Result<&'a String, String> {
    a.get(key)
        .ok_or_else(|| format!("{element} has no {key} attribute"))
}

fn number<T: std::str::FromStr>(s: &str, what: &str) -> Result<T, String> {
    s.parse().map_err(|_| format!("bad {what} {s:?}"))
}

fn list<T: std::str::FromStr>(s: &str, what: &str) -> Result<Vec<T>, String> {
    s.split_whitespace().map(|x| number(x, what)).collect()
}

/// Reads a model description; [`check`] it before use.
pub fn parse(text: &str) -> Result<Description, String> {
    let mut d = Description::default();
    let mut current_unit = String::new();
    let mut current_type = String::new();
    // Inside `<VendorAnnotations><Tool name="dropjump-fmu">`, at any depth (FMI 2.0's schema
    // allows one element in a Tool, so the annotations may sit in a wrapper element).
    let mut in_our_tool = false;
    let mut root_seen = false;
    xml::for_each_element(text, |parent, name, attributes| {
        let a: HashMap<String, String> = attributes.iter().cloned().collect();
        let all = attributes.to_vec();
        if parent == "fmiModelDescription" {
            in_our_tool = false;
        }
        match (parent, name) {
            ("", "fmiModelDescription") => {
                root_seen = true;
                d.root = all;
                if a.get("fmiVersion").map(String::as_str) != Some("2.0") {
                    return Err("fmiVersion must be 2.0".into());
                }
                d.guid = get(&a, "guid", name)?.clone();
                d.event_indicator_count = match a.get("numberOfEventIndicators") {
                    Some(n) => number(n, "numberOfEventIndicators")?,
                    None => 0,
                };
            }
            ("", other) => {
                return Err(format!(
                    "the root element is {other}, not fmiModelDescription"
                ))
            }
            ("fmiModelDescription", "CoSimulation") => {
                d.identifier = get(&a, "modelIdentifier", name)?.clone();
                d.co_simulation = all;
            }
            ("fmiModelDescription", "ModelExchange") => d.model_exchange = Some(all),
            ("UnitDefinitions", "Unit") => {
                current_unit = get(&a, "name", name)?.clone();
                if d.units
                    .insert(current_unit.clone(), BTreeSet::new())
                    .is_some()
                {
                    return Err(format!("unit {current_unit} is defined twice"));
                }
                d.unit_definitions.push(UnitDefinition {
                    name: current_unit.clone(),
                    ..UnitDefinition::default()
                });
            }
            ("Unit", "BaseUnit") => {
                if let Some(u) = d.unit_definitions.last_mut() {
                    u.base_unit = Some(all);
                }
            }
            ("Unit", "DisplayUnit") => {
                let display = get(&a, "name", name)?.clone();
                if let (Some(set), Some(u)) = (
                    d.units.get_mut(&current_unit),
                    d.unit_definitions.last_mut(),
                ) {
                    set.insert(display);
                    u.display_units.push(all);
                }
            }
            ("TypeDefinitions", "SimpleType") => {
                current_type = get(&a, "name", name)?.clone();
                d.simple_types.push(SimpleType {
                    attributes: all,
                    ..SimpleType::default()
                });
            }
            ("SimpleType", kind @ ("Real" | "Integer" | "Boolean" | "String" | "Enumeration")) => {
                if let Some(t) = d.simple_types.last_mut() {
                    t.kind = kind.to_string();
                    t.kind_attributes = all;
                }
                if kind == "Enumeration" {
                    d.enums.entry(current_type.clone()).or_default();
                }
            }
            ("LogCategories", "Category") => d.log_categories.push(all),
            ("fmiModelDescription", "DefaultExperiment") => d.default_experiment = Some(all),
            ("VendorAnnotations", "Tool") => {
                in_our_tool = a.get("name").map(String::as_str) == Some("dropjump-fmu")
            }
            (_, "Interface") if in_our_tool => {
                if let Some(s) = a.get("eventIndicators") {
                    d.event_indicators = list(s, "event indicator")?;
                }
                for (key, set) in [
                    ("exclusiveMin", &mut d.exclusive_min),
                    ("exclusiveMax", &mut d.exclusive_max),
                ] {
                    if let Some(names) = a.get(key) {
                        for name in names.split_whitespace() {
                            if !set.insert(name.to_string()) {
                                return Err(format!("{key}: {name} is named twice"));
                            }
                        }
                    }
                }
                if let Some(s) = a.get("fmi3InputDerivativeLimits") {
                    d.input_derivative_limits = s
                        .split_whitespace()
                        .map(|pair| {
                            let (der, limit) = pair.split_once(':').ok_or_else(|| {
                                format!("fmi3InputDerivativeLimits: {pair} is not D:L")
                            })?;
                            let limit: f64 = limit.parse().map_err(|_| {
                                format!("fmi3InputDerivativeLimits: {limit} is not a number")
                            })?;
                            Ok((number(der, "derivative value reference")?, limit))
                        })
                        .collect::<Result<_, String>>()?;
                }
                if let Some(s) = a.get("fmi3InputDerivatives") {
                    d.input_derivatives = s
                        .split_whitespace()
                        .map(|pair| {
                            let (der, input) = pair.split_once(':').ok_or_else(|| {
                                format!("fmi3InputDerivatives: {pair} is not D:I")
                            })?;
                            Ok((
                                number(der, "derivative value reference")?,
                                number(input, "input value reference")?,
                            ))
                        })
                        .collect::<Result<_, String>>()?;
                }
            }
            ("Enumeration", "Item") => {
                let item = get(&a, "name", name)?.clone();
                let value = number(get(&a, "value", name)?, "enumeration value")?;
                if let (Some(t), Some(items)) =
                    (d.simple_types.last_mut(), d.enums.get_mut(&current_type))
                {
                    t.items.push(all);
                    items.push((item, value));
                }
            }
            ("ModelVariables", "ScalarVariable") => {
                let var = get(&a, "name", name)?.clone();
                d.vars.push(Var {
                    vr: number(get(&a, "valueReference", &var)?, "valueReference")?,
                    name: var,
                    causality: a
                        .get("causality")
                        .cloned()
                        .unwrap_or_else(|| "local".into()),
                    variability: a
                        .get("variability")
                        .cloned()
                        .unwrap_or_else(|| "continuous".into()),
                    initial: a.get("initial").cloned(),
                    attributes: all,
                    ..Var::default()
                })
            }
            (
                "ScalarVariable",
                kind @ ("Real" | "Integer" | "Boolean" | "String" | "Enumeration"),
            ) => {
                let Some(v) = d.vars.last_mut() else {
                    return Ok(());
                };
                if !v.kind.is_empty() {
                    return Err(format!("{} has two type elements", v.name));
                }
                v.kind = kind.to_string();
                v.start = a.get("start").cloned();
                v.unit = a.get("unit").cloned();
                v.display_unit = a.get("displayUnit").cloned();
                v.declared_type = a.get("declaredType").cloned();
                v.min = a.get("min").cloned();
                v.max = a.get("max").cloned();
                v.derivative = match a.get("derivative") {
                    Some(s) => Some(number(s, "derivative index")?),
                    None => None,
                };
                v.type_attributes = all;
            }
            (kind @ ("Outputs" | "Derivatives" | "InitialUnknowns"), "Unknown") => {
                let u = Unknown {
                    index: number(get(&a, "index", "an Unknown")?, "index")?,
                    dependencies: match a.get("dependencies") {
                        Some(s) => Some(list(s, "dependency")?),
                        None => None,
                    },
                    kinds: a
                        .get("dependenciesKind")
                        .map(|s| s.split_whitespace().map(String::from).collect()),
                };
                match kind {
                    "Outputs" => d.outputs.push(u),
                    "Derivatives" => d.derivatives.push(u),
                    _ => d.initial_unknowns.push(u),
                }
            }
            _ => {}
        }
        Ok(())
    })?;
    if !root_seen {
        return Err("no fmiModelDescription element".into());
    }
    Ok(d)
}

/// FMI 2.0, section 2.2.7: the default of `initial`, and the legal combinations.
pub fn effective_initial(v: &Var) -> Option<&str> {
    if let Some(i) = &v.initial {
        return Some(i.as_str());
    }
    match (v.causality.as_str(), v.variability.as_str()) {
        (_, "constant") => Some("exact"),
        ("parameter", _) => Some("exact"),
        ("calculatedParameter", _) => Some("calculated"),
        ("output" | "local", _) => Some("calculated"),
        _ => None,
    }
}

/// FMI 2.0 §2.2.7, the table of causality, variability and initial.
const LEGAL: &[(&str, &str, Option<&str>)] = &[
    ("parameter", "fixed", Some("exact")),
    ("parameter", "tunable", Some("exact")),
    ("calculatedParameter", "fixed", Some("calculated")),
    ("calculatedParameter", "fixed", Some("approx")),
    ("calculatedParameter", "tunable", Some("calculated")),
    ("calculatedParameter", "tunable", Some("approx")),
    ("input", "discrete", None),
    ("input", "continuous", None),
    ("output", "constant", Some("exact")),
    ("output", "discrete", Some("calculated")),
    ("output", "discrete", Some("exact")),
    ("output", "discrete", Some("approx")),
    ("output", "continuous", Some("calculated")),
    ("output", "continuous", Some("exact")),
    ("output", "continuous", Some("approx")),
    ("local", "constant", Some("exact")),
    ("local", "fixed", Some("calculated")),
    ("local", "fixed", Some("approx")),
    ("local", "tunable", Some("calculated")),
    ("local", "tunable", Some("approx")),
    ("local", "discrete", Some("calculated")),
    ("local", "discrete", Some("exact")),
    ("local", "discrete", Some("approx")),
    ("local", "continuous", Some("calculated")),
    ("local", "continuous", Some("exact")),
    ("local", "continuous", Some("approx")),
    ("independent", "continuous", None),
];

/// A start value as f64 (Integer, Enumeration and Boolean too), checked against its type.
pub fn start_value(v: &Var, d: &Description) -> Result<Option<f64>, String> {
    let Some(s) = &v.start else {
        return Ok(None);
    };
    let bad = || format!("{}: start {s:?} is not a {}", v.name, v.kind);
    Ok(Some(match v.kind.as_str() {
        "Real" => s
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(bad)?,
        "Integer" | "Enumeration" => {
            let x: i32 = s.parse().map_err(|_| bad())?;
            if v.kind == "Enumeration" {
                let items = v.declared_type.as_ref().and_then(|t| d.enums.get(t));
                if !items.is_some_and(|items| items.iter().any(|(_, val)| *val == i64::from(x))) {
                    return Err(format!("{}: start {x} is not an item", v.name));
                }
            }
            f64::from(x)
        }
        "Boolean" => match s.as_str() {
            "true" | "1" => 1.0,
            "false" | "0" => 0.0,
            _ => return Err(bad()),
        },
        _ => return Ok(None),
    }))
}

/// Refuses what a wrong edit of a model description would break, naming what and where.
pub fn check(d: &Description) -> Result<(), String> {
    macro_rules! fail {
        ($($t:tt)*) => { return Err(format!($($t)*)) };
    }
    if d.identifier.is_empty() {
        fail!("no CoSimulation/@modelIdentifier");
    }
    if d.event_indicators.len() != d.event_indicator_count {
        fail!(
            "numberOfEventIndicators = {} but the EventIndicators annotation names {}",
            d.event_indicator_count,
            d.event_indicators.len()
        );
    }
    if d.model_exchange.is_none() {
        fail!("no ModelExchange element: both FMUs serve model exchange");
    }
    for (der, input) in &d.input_derivatives {
        if !d.vars.iter().any(|v| {
            v.vr == *input
                && v.kind == "Real"
                && v.causality == "input"
                && v.variability == "continuous"
        }) {
            fail!("input derivative {der}: {input} is not a continuous Real input");
        }
        if d.vars.iter().any(|v| v.vr == *der) {
            fail!("input derivative {der}: the value reference is a variable's");
        }
    }
    for (der, limit) in &d.input_derivative_limits {
        if !d.input_derivatives.iter().any(|(d, _)| d == der) {
            fail!("input derivative limit {der}: no input derivative has that value reference");
        }
        if !(limit.is_finite() && *limit > 0.0) {
            fail!("input derivative limit {der}: {limit} is not finite and positive");
        }
    }
    let mut names = BTreeSet::new();
    let mut vrs = BTreeSet::new();
    for v in &d.vars {
        if !names.insert(&v.name) {
            fail!("variable name {} is not unique", v.name);
        }
        if !vrs.insert(v.vr) {
            fail!("value reference {} of {} is not unique", v.vr, v.name);
        }
        if v.kind.is_empty() {
            fail!("{} has no type element", v.name);
        }
        let init = effective_initial(v);
        if !LEGAL.contains(&(v.causality.as_str(), v.variability.as_str(), init)) {
            fail!(
                "{}: causality {} / variability {} / initial {:?} is not a legal combination",
                v.name,
                v.causality,
                v.variability,
                init
            );
        }
        let needs_start = v.causality == "input" || matches!(init, Some("exact" | "approx"));
        if needs_start && v.start.is_none() {
            fail!("{} needs a start value", v.name);
        }
        if init == Some("calculated") && v.start.is_some() {
            fail!("{} is calculated and must not have a start value", v.name);
        }
        start_value(v, d)?;
        if let Some(u) = &v.unit {
            let Some(display) = d.units.get(u) else {
                fail!("{}: unit {u} is not in UnitDefinitions", v.name)
            };
            if let Some(du) = &v.display_unit {
                if !display.contains(du) {
                    fail!("{}: display unit {du} is not defined for unit {u}", v.name);
                }
            }
        } else if v.kind == "Real" && v.causality != "independent" {
            fail!("{} has no unit (use unit=\"1\" for dimensionless)", v.name);
        }
        if v.kind == "Enumeration" {
            let t = v.declared_type.as_deref().unwrap_or_default();
            if !d.enums.contains_key(t) {
                fail!("{}: declaredType {t} is not an enumeration type", v.name);
            }
        }
    }
    for (key, names, end) in [
        ("exclusiveMin", &d.exclusive_min, "min"),
        ("exclusiveMax", &d.exclusive_max, "max"),
    ] {
        for name in names {
            let Some(v) = d.var(name) else {
                fail!("{key}: {name} is not a variable")
            };
            let declared = if end == "min" { &v.min } else { &v.max };
            if declared.is_none() || v.kind != "Real" {
                fail!("{key}: {name} is not a Real with a {end}");
            }
        }
    }
    for v in &d.vars {
        if (v.min.is_some() || v.max.is_some())
            && !matches!(v.kind.as_str(), "Real" | "Integer" | "Enumeration")
        {
            fail!("{}: a {} has no min or max", v.name, v.kind);
        }
        let Some(domain) = d.domain(v)? else {
            continue;
        };
        if let (Some(lo), Some(hi)) = (domain.min, domain.max) {
            let empty = lo.value > hi.value || (lo.value == hi.value && (lo.open || hi.open));
            if empty {
                fail!(
                    "{}: min {} and max {} leave no value",
                    v.name,
                    lo.value,
                    hi.value
                );
            }
        }
        if let Some(start) = start_value(v, d)? {
            if !domain.contains(start) {
                fail!("{}: start {start} is outside its min and max", v.name);
            }
        }
    }
    let n = d.vars.len();
    let var = |i: usize| -> Result<&Var, String> {
        if i == 0 || i > n {
            return Err(format!("index {i} is outside 1..={n}"));
        }
        Ok(&d.vars[i - 1])
    };
    let mut states = BTreeSet::new();
    for u in &d.derivatives {
        let Some(state) = var(u.index)?.derivative else {
            fail!("Derivatives entry {} has no derivative attribute", u.index)
        };
        var(state)?;
        states.insert(state);
    }
    let with_derivative: BTreeSet<usize> = (1..=n)
        .filter(|&i| d.vars[i - 1].derivative.is_some())
        .collect();
    let listed: BTreeSet<usize> = d.derivatives.iter().map(|u| u.index).collect();
    if with_derivative != listed {
        fail!("Derivatives must list exactly the variables with a derivative attribute");
    }
    let outputs: BTreeSet<usize> = (1..=n)
        .filter(|&i| d.vars[i - 1].causality == "output")
        .collect();
    let listed: BTreeSet<usize> = d.outputs.iter().map(|u| u.index).collect();
    if outputs != listed || listed.len() != d.outputs.len() {
        fail!("ModelStructure/Outputs must list each output once: expected {outputs:?}, found {listed:?}");
    }
    for u in d.outputs.iter().chain(&d.derivatives) {
        for &dep in u.dependencies.iter().flatten() {
            let dv = var(dep)?;
            if dv.causality != "input" && !states.contains(&dep) {
                fail!(
                    "{} depends on {}, which is neither an input nor a state",
                    var(u.index)?.name,
                    dv.name
                );
            }
        }
    }
    let mut expected: BTreeSet<usize> = (1..=n)
        .filter(|&i| {
            let v = &d.vars[i - 1];
            (v.causality == "output"
                && matches!(effective_initial(v), Some("approx" | "calculated")))
                || v.causality == "calculatedParameter"
        })
        .collect();
    for u in &d.derivatives {
        for i in [u.index, var(u.index)?.derivative.unwrap_or(u.index)] {
            if matches!(effective_initial(var(i)?), Some("approx" | "calculated")) {
                expected.insert(i);
            }
        }
    }
    let listed: Vec<usize> = d.initial_unknowns.iter().map(|u| u.index).collect();
    if listed.iter().copied().collect::<BTreeSet<_>>() != expected
        || !listed.windows(2).all(|w| w[0] < w[1])
    {
        fail!("InitialUnknowns must list {expected:?} in ascending order, found {listed:?}");
    }
    // FMI 2.0 §2.2.8: without `dependencies` an Unknown depends on every Known, so a master
    // sees algebraic loops that are not there (FootShank's l_MT on its input F_MT). Each
    // Output and InitialUnknown lists its own, one dependenciesKind per dependency.
    let lists = [
        (
            "Outputs",
            &d.outputs,
            &["dependent", "constant", "fixed", "tunable", "discrete"][..],
        ),
        (
            "InitialUnknowns",
            &d.initial_unknowns,
            &["dependent", "constant"][..],
        ),
    ];
    for (list, unknowns, legal_kinds) in lists {
        for u in unknowns {
            let name = &var(u.index)?.name;
            let Some(deps) = &u.dependencies else {
                fail!("{list}: {name} has no dependencies attribute")
            };
            let kinds = u.kinds.as_deref().unwrap_or_default();
            if kinds.len() != deps.len() || !kinds.iter().all(|k| legal_kinds.contains(&k.as_str()))
            {
                fail!("{list}: {name} needs one dependenciesKind out of {legal_kinds:?} per dependency");
            }
            if !deps.windows(2).all(|w| w[0] < w[1]) {
                fail!("{list}: the dependencies of {name} must ascend");
            }
        }
    }
    // The event indicators of the vendor annotation: continuous Real variables, each once.
    let mut indicators = BTreeSet::new();
    for &vr in &d.event_indicators {
        match d.var_by_vr(vr) {
            Some(v) if v.kind == "Real" && v.variability == "continuous" => {}
            _ => fail!("event indicator {vr} is not the value reference of a continuous Real"),
        }
        if !indicators.insert(vr) {
            fail!("event indicator {vr} is named twice");
        }
    }
    // In initialization mode the Knowns are the inputs, the independent variable and the
    // variables with initial="exact" (the parameters).
    for u in &d.initial_unknowns {
        for &dep in u.dependencies.iter().flatten() {
            let dv = var(dep)?;
            let known = matches!(dv.causality.as_str(), "input" | "independent")
                || (effective_initial(dv) == Some("exact") && dv.variability != "constant");
            if !known {
                fail!(
                    "InitialUnknowns: {} depends on {}, which is not known in initialization mode",
                    var(u.index)?.name,
                    dv.name
                );
            }
        }
    }
    Ok(())
}

/// Refuses an XML comment inside `<ModelVariables>` or `<ModelStructure>`: some importers
/// (OMSimulator's Python reader) take every child node there for an element.
pub fn no_comments_in_lists(text: &str) -> Result<(), String> {
    for list in ["ModelVariables", "ModelStructure"] {
        let (Some(start), Some(end)) = (
            text.find(&format!("<{list}>")),
            text.find(&format!("</{list}>")),
        ) else {
            continue;
        };
        if start < end && text[start..end].contains("<!--") {
            return Err(format!(
                "an XML comment inside <{list}>: some importers read it as a variable; put it outside the list"
            ));
        }
    }
    Ok(())
}

/// Reads and checks a model description.
pub fn read(text: &str) -> Result<Description, String> {
    no_comments_in_lists(text)?;
    let d = parse(text)?;
    check(&d)?;
    Ok(d)
}
