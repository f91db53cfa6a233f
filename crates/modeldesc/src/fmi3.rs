//! The FMI 3.0 model description of each FMU, derived from its checked FMI 2.0 one:
//! [`describe`] writes the text. The FMI 2.0 XML stays the one source; what has no mapping
//! below is refused with a message rather than guessed.
//!
//! The mapping, by the sections of the FMI 3.0.2 standard:
//! - `fmiModelDescription` (§2.4.1): `fmiVersion="3.0"`, the GUID becomes the
//!   `instantiationToken`; `numberOfEventIndicators` is gone (the `EventIndicator` elements
//!   count them).
//! - `ModelExchange`, `CoSimulation` (§2.4.2, §3.4, §4.4): `canGetAndSetFMUstate` and
//!   `canSerializeFMUstate` are spelled with a capital S, `providesDirectionalDerivative`
//!   becomes `providesDirectionalDerivatives` and `providesAdjointDerivatives` (both given); `completedIntegratorStepNotNeeded`
//!   turns into its negation `needsCompletedIntegratorStep`; FMI 3.0 has no memory callbacks
//!   (`canNotUseMemoryManagementFunctions`) and no `canInterpolateInputs` (see below).
//!   Co-simulation declares no intermediate update and no event mode; a model with event
//!   indicators declares that it might return early from a step (the leg's lift-off).
//! - Units (§2.4.3) and log categories, the default experiment carry over as they are.
//! - `SimpleType` (§2.4.4): Real → `Float64Type`, Integer → `Int32Type`, Boolean →
//!   `BooleanType`, Enumeration → `EnumerationType` with the same items.
//! - `ScalarVariable` (§2.4.7): one element per type: Real → `Float64`, Integer → `Int32`,
//!   Enumeration → `Enumeration` (an Int64 in FMI 3.0: `fmi3GetInt64`), Boolean → `Boolean`,
//!   with the same name, value reference, causality, variability, initial, start and type
//!   attributes, causality and variability always spelled out (FMI 3.0's defaults of
//!   variability differ from FMI 2.0's); `derivative` becomes the value reference of the
//!   variable (FMI 2.0: its 1-based index). A Float64's unit and display unit are those of its
//!   declared type, one `Float64Type` per unit and display unit in use (as Reference-FMUs'
//!   BouncingBall declares them): the `fmi` crate's FMI 3.0 schema (0.8, the Rust master's
//!   import) refuses `unit` on a variable, though the standard allows it there.
//! - `ModelStructure` (§2.4.8): Outputs → `Output`, Derivatives → `ContinuousStateDerivative`,
//!   InitialUnknowns → `InitialUnknown`, each by value reference and with its dependencies
//!   turned from indices into value references (the kinds are spelled alike); the event
//!   indicators of the vendor annotation become `EventIndicator` elements, with the
//!   dependencies of the same variable as an output.
//! - Input derivatives: FMI 3.0 has no `fmi2SetRealInputDerivatives` (§1.1, what is new: its
//!   replacement is setting inputs in Intermediate Update Mode, §4.2.2, where the FMU calls the
//!   importer back between communication points and the importer evaluates its own
//!   extrapolation polynomial; that needs `providesIntermediateUpdate`, a callback in every
//!   master and a callback per internal evaluation). §2.4.7.5 lets the `derivative` attribute
//!   of an input name another input it is the derivative of, so each input whose first
//!   derivative a co-simulation step uses gets an input `der(<input>)` of its own, at the value
//!   reference the FMI 2.0 XML's vendor annotation `<InputDerivatives derivativeOf="D:I …"/>`
//!   gives it: any FMI 3.0 master sets it with `fmi3SetFloat64` where an FMI 2.0
//!   master calls `fmi2SetRealInputDerivatives`, and the coupling stays the FMI 2.0 one. No
//!   intermediate update, so `recommendedIntermediateInputSmoothness` is not declared.

use crate::fmi2::{Attributes, Description, Unknown, Var};
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// An FMI 3.0-only input: the first time derivative of the input `of`.
#[derive(Debug, Clone)]
pub struct InputDerivative {
    pub name: String,
    pub vr: u32,
    /// The value reference of the input it is the derivative of.
    pub of: u32,
    pub input: String,
    pub unit: String,
    pub description: String,
    /// |der(input)| beyond this is refused: declared as min = −limit, max = limit.
    pub limit: Option<f64>,
}

/// Units the FMI 3.0-only inputs need that the FMI 2.0 description lacks: (name, base unit).
type NewUnits = Vec<(String, BTreeMap<String, f64>)>;

fn attr(k: &str, v: &str) -> (String, String) {
    (k.to_string(), v.to_string())
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn attributes(a: &[(String, String)]) -> String {
    a.iter()
        .map(|(k, v)| format!(" {k}=\"{}\"", escape(v)))
        .collect()
}

/// `<name a="…"/>` or, with children, `<name a="…">` … `</name>`, indented.
fn element(out: &mut String, indent: usize, name: &str, a: &[(String, String)], children: &str) {
    let pad = " ".repeat(indent);
    if children.is_empty() {
        writeln!(out, "{pad}<{name}{}/>", attributes(a)).unwrap();
    } else {
        write!(
            out,
            "{pad}<{name}{}>\n{children}{pad}</{name}>\n",
            attributes(a)
        )
        .unwrap();
    }
}

fn is_true(v: &str) -> bool {
    v == "true" || v == "1"
}

/// The exponents (and factor, offset) of a `<BaseUnit>`, absent ones as 0 (factor 1).
fn base_unit(a: &[(String, String)]) -> Result<BTreeMap<String, f64>, String> {
    let mut m: BTreeMap<String, f64> = ["kg", "m", "s", "A", "K", "mol", "cd", "rad", "offset"]
        .iter()
        .map(|k| (k.to_string(), 0.0))
        .collect();
    m.insert("factor".into(), 1.0);
    for (k, v) in a {
        let x: f64 = v
            .parse()
            .map_err(|_| format!("BaseUnit/@{k}={v} is not a number"))?;
        m.insert(k.clone(), x);
    }
    Ok(m)
}

fn base_unit_attributes(m: &BTreeMap<String, f64>) -> Attributes {
    let mut a = Vec::new();
    for k in ["kg", "m", "s", "A", "K", "mol", "cd", "rad"] {
        if m[k] != 0.0 {
            a.push(attr(k, &format!("{}", m[k])));
        }
    }
    if m["factor"] != 1.0 {
        a.push(attr("factor", &format!("{:?}", m["factor"])));
    }
    if m["offset"] != 0.0 {
        a.push(attr("offset", &format!("{:?}", m["offset"])));
    }
    a
}

/// The FMI 3.0-only inputs of this model, and the units they need that the FMI 2.0
/// description does not define (name, base unit), each checked against the FMI 2.0 inputs.
pub fn input_derivatives(d: &Description) -> Result<(Vec<InputDerivative>, NewUnits), String> {
    let mut extras = Vec::new();
    let mut new_units: NewUnits = Vec::new();
    for &(vr, of) in &d.input_derivatives {
        let fail = |msg: String| Err(format!("FMI 3.0 input derivative {vr}: {msg}"));
        let Some(v) = d.vars.iter().find(|v| v.vr == of) else {
            return fail(format!("no variable has the value reference {of}"));
        };
        let input = v.name.as_str();
        if v.causality != "input" || v.variability != "continuous" || v.kind != "Real" {
            return fail(format!("{input} is not a continuous Real input"));
        }
        let name = format!("der({input})");
        if d.vars.iter().any(|w| w.name == name) {
            return fail(format!("{name} is already a variable"));
        }
        if let Some(w) = d.vars.iter().find(|w| w.vr == vr) {
            return fail(format!("value reference {vr} is {}'s", w.name));
        }
        if extras.iter().any(|e: &InputDerivative| e.vr == vr) {
            return fail(format!("value reference {vr} is given twice"));
        }
        let Some(unit) = v.unit.clone() else {
            return fail(format!("{input} has no unit"));
        };
        let rate_unit = if unit == "1" {
            "1/s".to_string()
        } else {
            format!("{unit}/s")
        };
        let base = |name: &str| {
            d.unit_definitions
                .iter()
                .find(|u| u.name == name)
                .map(|u| base_unit(u.base_unit.as_deref().unwrap_or_default()))
                .transpose()
        };
        let Some(mut expected) = base(&unit)? else {
            return fail(format!("its unit {unit} is not defined"));
        };
        if expected["offset"] != 0.0 {
            return fail(format!("its unit {unit} has an offset"));
        }
        *expected.entry("s".into()).or_default() -= 1.0;
        match base(&rate_unit)?.or_else(|| {
            new_units
                .iter()
                .find(|(n, _)| *n == rate_unit)
                .map(|(_, b)| b.clone())
        }) {
            Some(defined) if defined != expected => {
                return fail(format!(
                    "the unit {rate_unit} is defined, but not as {unit} per second"
                ))
            }
            Some(_) => {}
            None => new_units.push((rate_unit.clone(), expected)),
        }
        extras.push(InputDerivative {
            description: format!(
                "First time derivative of {input} (FMI 3.0 only, in place of FMI 2.0's \
                 fmi2SetRealInputDerivatives): within a co-simulation step {input} is \
                 extrapolated linearly from its value at the step's start with this rate; \
                 held until set again, 0 holds {input} constant over the step. Model \
                 Exchange does not use it"
            ),
            name,
            vr,
            of: v.vr,
            input: input.to_string(),
            unit: rate_unit,
            limit: d
                .input_derivative_limits
                .iter()
                .find(|(der, _)| *der == vr)
                .map(|&(_, limit)| limit),
        });
    }
    Ok((extras, new_units))
}

fn root_attributes(d: &Description) -> Result<Attributes, String> {
    let mut out = Vec::new();
    for (k, v) in &d.root {
        match k.as_str() {
            "fmiVersion" => out.push(attr("fmiVersion", "3.0")),
            "guid" => out.push(attr("instantiationToken", v)),
            // FMI 3.0 counts the EventIndicator elements of the ModelStructure.
            "numberOfEventIndicators" | "xmlns:xsi" | "xsi:noNamespaceSchemaLocation" => {}
            "modelName"
            | "description"
            | "author"
            | "version"
            | "copyright"
            | "license"
            | "generationTool"
            | "generationDateAndTime"
            | "variableNamingConvention" => out.push(attr(k, v)),
            other => {
                return Err(format!(
                    "fmiModelDescription/@{other} has no FMI 3.0 mapping here"
                ))
            }
        }
    }
    Ok(out)
}

/// `<ModelExchange>` (`me`) or `<CoSimulation>` attributes. A model with event indicators
/// locates its events inside a co-simulation step and may end the step there (the leg's
/// lift-off with contactEvents: FMI 2.0's fmi2Discard with fmi2Terminated, FMI 3.0's early
/// return with terminateSimulation), so it declares `mightReturnEarlyFromDoStep`.
fn interface_attributes(
    a: &[(String, String)],
    me: bool,
    has_events: bool,
) -> Result<Attributes, String> {
    let mut out = Vec::new();
    let mut needs_completed_integrator_step = true; // FMI 2.0's default
    for (k, v) in a {
        match k.as_str() {
            "modelIdentifier" | "needsExecutionTool" | "canBeInstantiatedOnlyOncePerProcess" => {
                out.push(attr(k, v))
            }
            "canGetAndSetFMUstate" => out.push(attr("canGetAndSetFMUState", v)),
            "canSerializeFMUstate" => out.push(attr("canSerializeFMUState", v)),
            // Every FMU here that gives directional derivatives gives adjoint ones too.
            "providesDirectionalDerivative" => {
                out.push(attr("providesDirectionalDerivatives", v));
                out.push(attr("providesAdjointDerivatives", v));
            }
            // FMI 3.0 has no memory callbacks.
            "canNotUseMemoryManagementFunctions" => {}
            "completedIntegratorStepNotNeeded" if me => {
                needs_completed_integrator_step = !is_true(v)
            }
            "canHandleVariableCommunicationStepSize" | "maxOutputDerivativeOrder" if !me => {
                out.push(attr(k, v))
            }
            // In FMI 3.0 the inputs' derivatives are inputs of their own (input_derivatives).
            "canInterpolateInputs" if !me => {}
            // Removed in FMI 3.0 (§1.1).
            "canRunAsynchronuously" if !me => {}
            other => {
                return Err(format!(
                    "{}/@{other} has no FMI 3.0 mapping here",
                    if me { "ModelExchange" } else { "CoSimulation" }
                ))
            }
        }
    }
    if me {
        out.push(attr(
            "needsCompletedIntegratorStep",
            &needs_completed_integrator_step.to_string(),
        ));
    } else {
        out.push(attr("providesIntermediateUpdate", "false"));
        out.push(attr("mightReturnEarlyFromDoStep", &has_events.to_string()));
        out.push(attr("hasEventMode", "false"));
    }
    Ok(out)
}

fn fmi3_type(kind: &str, name: &str) -> Result<&'static str, String> {
    Ok(match kind {
        "Real" => "Float64",
        "Integer" => "Int32",
        "Boolean" => "Boolean",
        "Enumeration" => "Enumeration",
        // FMI 3.0 gives String start values as <Start> elements: not mapped (none here).
        other => return Err(format!("{name}: {other} has no FMI 3.0 mapping here")),
    })
}

/// The `Float64Type` that carries a unit and display unit: FMI 3.0 lets a variable take them
/// from its declared type (§2.4.4), which every FMI 3.0 importer reads, where some (the `fmi`
/// crate's schema, 0.8) refuse `unit` on the variable itself.
fn unit_type(unit: &str, display_unit: Option<&str>) -> String {
    match display_unit {
        Some(du) => format!("{unit} ({du})"),
        None => unit.to_string(),
    }
}

/// Every (unit, display unit) of the Real variables without a declared type of their own,
/// and of the input derivatives, in first-use order.
fn unit_types(d: &Description, extras: &[InputDerivative]) -> Vec<(String, Option<String>)> {
    let mut out: Vec<(String, Option<String>)> = Vec::new();
    let used = d
        .vars
        .iter()
        .filter(|v| v.kind == "Real" && v.declared_type.is_none())
        .filter_map(|v| Some((v.unit.clone()?, v.display_unit.clone())))
        .chain(extras.iter().map(|e| (e.unit.clone(), None)));
    for pair in used {
        if !out.contains(&pair) {
            out.push(pair);
        }
    }
    out
}

fn variable_attributes(v: &Var, d: &Description) -> Result<Attributes, String> {
    let mut out = vec![
        attr("name", &v.name),
        attr("valueReference", &v.vr.to_string()),
        attr("causality", &v.causality),
        attr("variability", &v.variability),
    ];
    let mut description = None;
    for (k, x) in &v.attributes {
        match k.as_str() {
            "name" | "valueReference" | "causality" | "variability" => {}
            "initial" | "canHandleMultipleSetPerTimeInstant" => out.push(attr(k, x)),
            "description" => description = Some(x.clone()),
            other => {
                return Err(format!(
                    "{}: ScalarVariable/@{other} has no FMI 3.0 mapping here",
                    v.name
                ))
            }
        }
    }
    // A Real's unit and display unit go to its declared type (unit_type).
    let unit_in_type = v.kind == "Real" && v.declared_type.is_none() && v.unit.is_some();
    if let (true, Some(unit)) = (unit_in_type, &v.unit) {
        let name = unit_type(unit, v.display_unit.as_deref());
        out.push(attr("declaredType", &name));
    }
    for (k, x) in &v.type_attributes {
        match k.as_str() {
            "unit" | "displayUnit" if unit_in_type => {}
            "declaredType" | "quantity" | "unit" | "displayUnit" | "relativeQuantity" | "min"
            | "max" | "nominal" | "unbounded" | "start" | "reinit" => out.push(attr(k, x)),
            // FMI 2.0: the 1-based index of the variable; FMI 3.0: its value reference.
            "derivative" => {
                let of = v
                    .derivative
                    .and_then(|i| d.vars.get(i.wrapping_sub(1)))
                    .ok_or_else(|| format!("{}: derivative {x} names no variable", v.name))?;
                out.push(attr("derivative", &of.vr.to_string()));
            }
            other => {
                return Err(format!(
                    "{}: {}/@{other} has no FMI 3.0 mapping here",
                    v.name, v.kind
                ))
            }
        }
    }
    if let Some(x) = description {
        out.push(attr("description", &x));
    }
    Ok(out)
}

fn unknown_attributes(u: &Unknown, d: &Description) -> Attributes {
    let mut a = vec![attr("valueReference", &d.vars[u.index - 1].vr.to_string())];
    if let Some(deps) = &u.dependencies {
        let vrs: Vec<String> = deps.iter().map(|&i| d.vars[i - 1].vr.to_string()).collect();
        a.push(attr("dependencies", &vrs.join(" ")));
    }
    if let Some(kinds) = &u.kinds {
        a.push(attr("dependenciesKind", &kinds.join(" ")));
    }
    a
}

/// The FMI 3.0 model description of a checked FMI 2.0 one (`fmi2::check`), and the FMI
/// 3.0-only inputs it declares.
pub fn describe(d: &Description) -> Result<(String, Vec<InputDerivative>), String> {
    let (extras, new_units) = input_derivatives(d)?;
    let mut s = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    writeln!(
        s,
        "<!-- Generated by build.rs from the FMI 2.0 model description of {}. Do not edit. -->",
        d.identifier
    )
    .unwrap();
    s += "<fmiModelDescription";
    for (k, v) in root_attributes(d)? {
        write!(s, "\n  {k}=\"{}\"", escape(&v)).unwrap();
    }
    s += ">\n\n";
    if let Some(me) = &d.model_exchange {
        element(
            &mut s,
            2,
            "ModelExchange",
            &interface_attributes(me, true, !d.event_indicators.is_empty())?,
            "",
        );
        s += "\n";
    }
    element(
        &mut s,
        2,
        "CoSimulation",
        &interface_attributes(&d.co_simulation, false, !d.event_indicators.is_empty())?,
        "",
    );
    s += "\n";

    let mut units = String::new();
    for u in &d.unit_definitions {
        let mut children = String::new();
        if let Some(b) = &u.base_unit {
            element(&mut children, 6, "BaseUnit", b, "");
        }
        for du in &u.display_units {
            element(&mut children, 6, "DisplayUnit", du, "");
        }
        element(&mut units, 4, "Unit", &[attr("name", &u.name)], &children);
    }
    for (name, base) in &new_units {
        let mut children = String::new();
        element(
            &mut children,
            6,
            "BaseUnit",
            &base_unit_attributes(base),
            "",
        );
        element(&mut units, 4, "Unit", &[attr("name", name)], &children);
    }
    if !units.is_empty() {
        element(&mut s, 2, "UnitDefinitions", &[], &units);
        s += "\n";
    }

    let unit_types = unit_types(d, &extras);
    if !d.simple_types.is_empty() || !unit_types.is_empty() {
        let mut types = String::new();
        for (unit, display_unit) in &unit_types {
            let mut a = vec![
                attr("name", &unit_type(unit, display_unit.as_deref())),
                attr("unit", unit),
            ];
            if let Some(du) = display_unit {
                a.push(attr("displayUnit", du));
            }
            element(&mut types, 4, "Float64Type", &a, "");
        }
        for t in &d.simple_types {
            let name = t
                .attributes
                .iter()
                .find(|(k, _)| k == "name")
                .map_or("", |(_, v)| v.as_str());
            let kind = format!("{}Type", fmi3_type(&t.kind, name)?);
            let mut a = t.attributes.clone();
            a.extend(t.kind_attributes.iter().cloned());
            let mut items = String::new();
            for item in &t.items {
                element(&mut items, 6, "Item", item, "");
            }
            element(&mut types, 4, &kind, &a, &items);
        }
        element(&mut s, 2, "TypeDefinitions", &[], &types);
        s += "\n";
    }

    if !d.log_categories.is_empty() {
        let mut categories = String::new();
        for c in &d.log_categories {
            element(&mut categories, 4, "Category", c, "");
        }
        element(&mut s, 2, "LogCategories", &[], &categories);
        s += "\n";
    }
    if let Some(e) = &d.default_experiment {
        element(&mut s, 2, "DefaultExperiment", e, "");
        s += "\n";
    }

    let mut variables = String::new();
    for v in &d.vars {
        let kind = fmi3_type(&v.kind, &v.name)?;
        element(&mut variables, 4, kind, &variable_attributes(v, d)?, "");
    }
    // The FMI 3.0-only inputs follow the FMI 2.0 variables; no XML comment says so, since
    // some importers (OMSimulator) take a comment in ModelVariables for a variable.
    for e in &extras {
        let mut a = vec![
            attr("name", &e.name),
            attr("valueReference", &e.vr.to_string()),
            attr("causality", "input"),
            attr("variability", "continuous"),
            attr("declaredType", &unit_type(&e.unit, None)),
        ];
        if let Some(limit) = e.limit {
            a.push(attr("min", &format!("{}", -limit)));
            a.push(attr("max", &format!("{limit}")));
        }
        a.extend([
            attr("start", "0"),
            attr("derivative", &e.of.to_string()),
            attr("description", &e.description),
        ]);
        element(&mut variables, 4, "Float64", &a, "");
    }
    element(&mut s, 2, "ModelVariables", &[], &variables);
    s += "\n";

    let mut structure = String::new();
    for (list, name) in [
        (&d.outputs, "Output"),
        (&d.derivatives, "ContinuousStateDerivative"),
        (&d.initial_unknowns, "InitialUnknown"),
    ] {
        for u in list {
            element(&mut structure, 4, name, &unknown_attributes(u, d), "");
        }
    }
    for &vr in &d.event_indicators {
        // An event indicator that is also an output depends on what the output depends on
        // (the same knowns: inputs, states, parameters, time).
        let as_output = d.outputs.iter().find(|u| d.vars[u.index - 1].vr == vr);
        let a = match as_output {
            Some(u) => unknown_attributes(u, d),
            None => vec![attr("valueReference", &vr.to_string())],
        };
        element(&mut structure, 4, "EventIndicator", &a, "");
    }
    element(&mut s, 2, "ModelStructure", &[], &structure);
    s += "\n</fmiModelDescription>\n";
    Ok((s, extras))
}
