//! `modelDescription.xml` from a model's [`ModelInfo`] and [`Table`], through our own serde
//! structs and quick-xml. The start values are read from `M::new()` through the table's
//! rows, so the physics defaults are the only place a default is written down.

use serde::Serialize;

use super::logger::CATEGORIES;
use super::model::Model;
use super::table::{Kind, Meta, Table};
use super::units;

/// The name of the angle type: Reals in rad are declared of this type, shown in deg.
pub const ANGLE_TYPE: &str = "Angle";

#[derive(Serialize)]
#[serde(rename = "fmiModelDescription")]
struct Fmi2ModelDescription {
    #[serde(rename = "@fmiVersion")]
    fmi_version: &'static str,
    #[serde(rename = "@modelName")]
    model_name: &'static str,
    #[serde(rename = "@guid")]
    guid: String,
    #[serde(rename = "@description")]
    description: &'static str,
    #[serde(rename = "@generationTool")]
    generation_tool: String,
    #[serde(rename = "@variableNamingConvention")]
    naming: &'static str,
    #[serde(rename = "@numberOfEventIndicators")]
    event_indicators: u32,
    #[serde(rename = "CoSimulation")]
    co_simulation: CoSimulation,
    #[serde(rename = "UnitDefinitions")]
    units: UnitDefinitions,
    #[serde(rename = "TypeDefinitions")]
    types: TypeDefinitions,
    #[serde(rename = "LogCategories")]
    log_categories: LogCategories,
    #[serde(rename = "DefaultExperiment")]
    default_experiment: DefaultExperiment,
    #[serde(rename = "ModelVariables")]
    variables: ModelVariables,
    #[serde(rename = "ModelStructure")]
    structure: ModelStructure,
}

#[derive(Serialize)]
struct CoSimulation {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: &'static str,
    #[serde(rename = "@needsExecutionTool")]
    needs_execution_tool: bool,
    #[serde(rename = "@canHandleVariableCommunicationStepSize")]
    variable_step: bool,
    #[serde(rename = "@canInterpolateInputs")]
    interpolate_inputs: bool,
    #[serde(rename = "@maxOutputDerivativeOrder")]
    max_output_derivative_order: u32,
    #[serde(rename = "@canRunAsynchronuously")]
    asynchronous: bool,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess")]
    once_per_process: bool,
    #[serde(rename = "@canNotUseMemoryManagementFunctions")]
    own_allocator: bool,
    #[serde(rename = "@canGetAndSetFMUstate")]
    fmu_state: bool,
    #[serde(rename = "@canSerializeFMUstate")]
    serialize: bool,
    #[serde(rename = "@providesDirectionalDerivative")]
    directional_derivative: bool,
}

#[derive(Serialize)]
struct UnitDefinitions {
    #[serde(rename = "Unit")]
    units: Vec<Unit>,
}

#[derive(Serialize)]
struct Unit {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "BaseUnit")]
    base: BaseUnit,
    #[serde(rename = "DisplayUnit", skip_serializing_if = "Vec::is_empty")]
    display: Vec<DisplayUnit>,
}

#[derive(Serialize)]
struct BaseUnit {
    #[serde(rename = "@kg", skip_serializing_if = "is_zero")]
    kg: i8,
    #[serde(rename = "@m", skip_serializing_if = "is_zero")]
    m: i8,
    #[serde(rename = "@s", skip_serializing_if = "is_zero")]
    s: i8,
    #[serde(rename = "@A", skip_serializing_if = "is_zero")]
    a: i8,
    #[serde(rename = "@rad", skip_serializing_if = "is_zero")]
    rad: i8,
}

fn is_zero(v: &i8) -> bool {
    *v == 0
}

#[derive(Serialize)]
struct DisplayUnit {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@factor")]
    factor: f64,
}

#[derive(Serialize)]
struct TypeDefinitions {
    #[serde(rename = "SimpleType")]
    types: Vec<SimpleType>,
}

#[derive(Serialize)]
struct SimpleType {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@description")]
    description: &'static str,
    #[serde(rename = "Real")]
    real: RealType,
}

#[derive(Serialize)]
struct RealType {
    #[serde(rename = "@quantity")]
    quantity: &'static str,
    #[serde(rename = "@unit")]
    unit: &'static str,
    #[serde(rename = "@displayUnit")]
    display_unit: &'static str,
}

#[derive(Serialize)]
struct LogCategories {
    #[serde(rename = "Category")]
    categories: Vec<Category>,
}

#[derive(Serialize)]
struct Category {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@description")]
    description: &'static str,
}

#[derive(Serialize)]
struct DefaultExperiment {
    #[serde(rename = "@startTime")]
    start: f64,
    #[serde(rename = "@stopTime")]
    stop: f64,
    #[serde(rename = "@stepSize")]
    step: f64,
}

#[derive(Serialize)]
struct ModelVariables {
    #[serde(rename = "ScalarVariable")]
    variables: Vec<ScalarVariable>,
}

#[derive(Serialize)]
struct ScalarVariable {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@valueReference")]
    vr: u32,
    #[serde(rename = "@description")]
    description: String,
    #[serde(rename = "@causality")]
    causality: &'static str,
    #[serde(rename = "@variability")]
    variability: &'static str,
    #[serde(rename = "@initial", skip_serializing_if = "Option::is_none")]
    initial: Option<&'static str>,
    #[serde(rename = "$value")]
    element: TypeElement,
}

/// The description as written: the declared one, then what fmpy info would not show
/// otherwise (it shows a variable's unit and description only): the display unit and the
/// plausible range, `(shown in km/h; plausible [0, 45] m/s)`. A master reads the range with
/// the pattern `plausible \[LO, HI\]` (SI units); rust-fmi's strict schema parser refuses
/// per-variable `<Annotations>`, so the description carries it.
fn described(
    text: &str,
    shown: Option<&str>,
    plausible: Option<(String, String)>,
    unit: &str,
) -> String {
    let mut notes = Vec::new();
    if let Some(d) = shown {
        notes.push(format!("shown in {d}"));
    }
    if let Some((lo, hi)) = plausible {
        let unit = if unit.is_empty() || unit == "1" {
            String::new()
        } else {
            format!(" {unit}")
        };
        notes.push(format!("plausible [{lo}, {hi}]{unit}"));
    }
    if notes.is_empty() {
        text.to_string()
    } else {
        format!("{text} ({})", notes.join("; "))
    }
}

fn plausible<T: ToString + Copy>(p: Option<(T, T)>) -> Option<(String, String)> {
    p.map(|(lo, hi)| (lo.to_string(), hi.to_string()))
}

#[derive(Serialize)]
enum TypeElement {
    Real {
        #[serde(rename = "@declaredType", skip_serializing_if = "Option::is_none")]
        declared_type: Option<&'static str>,
        #[serde(rename = "@unit")]
        unit: &'static str,
        #[serde(rename = "@displayUnit", skip_serializing_if = "Option::is_none")]
        display_unit: Option<&'static str>,
        #[serde(rename = "@min", skip_serializing_if = "Option::is_none")]
        min: Option<f64>,
        #[serde(rename = "@max", skip_serializing_if = "Option::is_none")]
        max: Option<f64>,
        #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
        start: Option<f64>,
    },
    Integer {
        #[serde(rename = "@min", skip_serializing_if = "Option::is_none")]
        min: Option<i32>,
        #[serde(rename = "@max", skip_serializing_if = "Option::is_none")]
        max: Option<i32>,
        #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
        start: Option<i32>,
    },
    Boolean {
        #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
        start: Option<bool>,
    },
}

#[derive(Serialize)]
struct ModelStructure {
    #[serde(rename = "Outputs")]
    outputs: Unknowns,
    #[serde(rename = "InitialUnknowns")]
    initial_unknowns: Unknowns,
}

#[derive(Serialize)]
struct Unknowns {
    #[serde(rename = "Unknown")]
    unknowns: Vec<Unknown>,
}

#[derive(Serialize)]
struct Unknown {
    #[serde(rename = "@index")]
    index: usize,
    #[serde(rename = "@dependencies")]
    dependencies: String,
    #[serde(rename = "@dependenciesKind", skip_serializing_if = "String::is_empty")]
    dependencies_kind: String,
}

impl Unknown {
    /// The unknown at ScalarVariable index `index` depending on the indices `deps`, in
    /// increasing order (FMI 2.0 §2.2.8), each of dependenciesKind "dependent": no
    /// particular structure claimed, which is true of every dependency.
    fn new(index: usize, mut deps: Vec<usize>) -> Self {
        deps.sort_unstable();
        let words =
            |f: fn(usize) -> String| deps.iter().map(|&d| f(d)).collect::<Vec<_>>().join(" ");
        Unknown {
            index,
            dependencies: words(|d| d.to_string()),
            dependencies_kind: words(|_| "dependent".to_string()),
        }
    }
}

/// Builds the description. `guid` is a placeholder while the GUID itself is computed.
fn build<M: Model>(guid: String) -> Fmi2ModelDescription {
    let info = M::info();
    let table = M::table();
    table
        .check()
        .unwrap_or_else(|e| panic!("variable table of {}: {e}", info.model_identifier));
    let defaults = M::new();
    let start = |kind: Kind| kind.has_start();

    let mut variables = Vec::new();
    // fmpy info shows a variable's unit and description, not its display unit: the
    // description says it.
    let row = |m: &Meta, real: bool, description: String, element| ScalarVariable {
        name: m.name,
        vr: m.vr,
        description,
        causality: m.kind.causality(),
        variability: m.kind.variability(real),
        initial: m.kind.initial(),
        element,
    };
    for v in table.reals {
        let angle = v.unit == "rad";
        variables.push(row(
            &v.meta,
            true,
            described(
                v.meta.description,
                v.display_unit.or(angle.then_some("deg")),
                plausible(v.plausible),
                v.unit,
            ),
            TypeElement::Real {
                declared_type: angle.then_some(ANGLE_TYPE),
                unit: v.unit,
                display_unit: v.display_unit,
                min: v.min,
                max: v.max,
                start: start(v.meta.kind).then(|| v.get(&defaults)),
            },
        ));
    }
    for v in table.integers {
        variables.push(row(
            &v.meta,
            false,
            described(v.meta.description, None, plausible(v.plausible), ""),
            TypeElement::Integer {
                min: v.min,
                max: v.max,
                start: start(v.meta.kind).then(|| v.get(&defaults)),
            },
        ));
    }
    for v in table.booleans {
        variables.push(row(
            &v.meta,
            false,
            v.meta.description.to_string(),
            TypeElement::Boolean {
                start: start(v.meta.kind).then(|| v.get(&defaults)),
            },
        ));
    }

    let used: Vec<&str> = table.reals.iter().map(|v| v.unit).collect();
    let units = units::UNITS
        .iter()
        .filter(|(name, _, _)| used.contains(name) || *name == "rad")
        .map(|&(name, b, display)| Unit {
            name,
            base: BaseUnit {
                kg: b.kg,
                m: b.m,
                s: b.s,
                a: b.a,
                rad: b.rad,
            },
            display: display
                .iter()
                .map(|&(name, factor)| DisplayUnit { name, factor })
                .collect(),
        })
        .collect();

    Fmi2ModelDescription {
        fmi_version: "2.0",
        model_name: info.model_name,
        guid,
        description: info.description,
        generation_tool: format!("powered-trailer {}", env!("CARGO_PKG_VERSION")),
        naming: "structured",
        event_indicators: 0,
        co_simulation: CoSimulation {
            model_identifier: info.model_identifier,
            needs_execution_tool: false,
            variable_step: true,
            interpolate_inputs: false,
            max_output_derivative_order: 0,
            asynchronous: false,
            once_per_process: false,
            own_allocator: true,
            fmu_state: true,
            serialize: true,
            directional_derivative: false,
        },
        units: UnitDefinitions { units },
        types: TypeDefinitions {
            types: vec![SimpleType {
                name: ANGLE_TYPE,
                description: "Plane angle, computed in rad, shown in deg",
                real: RealType {
                    quantity: "Angle",
                    unit: "rad",
                    display_unit: "deg",
                },
            }],
        },
        log_categories: LogCategories {
            categories: CATEGORIES
                .iter()
                .map(|&(name, description)| Category { name, description })
                .collect(),
        },
        default_experiment: DefaultExperiment {
            start: 0.0,
            stop: info.default_stop_time,
            step: info.default_step,
        },
        variables: ModelVariables { variables },
        structure: model_structure(table),
    }
}

/// `<ModelStructure>` from the declarations (contract §7.6). Outputs: each output with the
/// inputs it feeds through directly at a communication point (its `depends`); a co-simulation
/// FMU exposes no states, so that is all a master can be told. InitialUnknowns (every output:
/// all are initial="calculated"): by FMI 2.0 §2.2.8 the Knowns there are the inputs and the
/// initial="exact" variables (our parameters); the initial state is a function of the
/// parameters alone, so an output depends on its `depends` inputs and its `init` parameters.
/// Both lists are exact: `tests/model_structure.rs` perturbs every Known and sees exactly
/// the declared unknowns move.
fn model_structure<M>(table: &Table<M>) -> ModelStructure {
    let outputs: Vec<(usize, &Meta)> = table
        .metas()
        .enumerate()
        .filter(|(_, m)| m.kind.is_output())
        .map(|(i, m)| (i + 1, m))
        .collect();
    let index = |name: &&str| table.index_of(name).expect("checked by Table::check");
    let unknowns = |initial: bool| Unknowns {
        unknowns: outputs
            .iter()
            .map(|&(i, m)| {
                let mut deps: Vec<usize> = m.depends_on.iter().map(index).collect();
                if initial {
                    deps.extend(m.init_depends_on.iter().map(index));
                }
                Unknown::new(i, deps)
            })
            .collect(),
    };
    ModelStructure {
        outputs: unknowns(false),
        initial_unknowns: unknowns(true),
    }
}

fn render(desc: &Fmi2ModelDescription) -> String {
    let mut xml = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let mut ser = quick_xml::se::Serializer::new(&mut xml);
    ser.indent(' ', 2);
    desc.serialize(ser).expect("the description serialises");
    xml.push('\n');
    xml
}

/// The GUID: a name-based UUID of the description rendered with a fixed placeholder, so
/// any change to the interface, a default or a unit gives a new GUID, and nothing else does.
pub fn guid<M: Model>() -> String {
    let content = render(&build::<M>(String::new()));
    format!(
        "{{{}}}",
        uuid::Uuid::new_v5(&uuid::Uuid::NAMESPACE_OID, content.as_bytes())
    )
}

/// The complete `modelDescription.xml`.
pub fn model_description_xml<M: Model>() -> String {
    render(&build::<M>(guid::<M>()))
}
