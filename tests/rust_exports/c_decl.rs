//! Rust types of the exports' signatures to C types, by explicit tables that follow the FMI
//! headers' platform types (fmi2TypesPlatform.h, fmi3PlatformTypes.h). A Rust type none of
//! the tables names is an error naming it, never mapped by a guess.

use super::source::{is_ident, split_top, Export};
use std::collections::HashMap;

/// Rust primitive types and `std::ffi` types, and the C type of the same representation.
/// The FMI 2.0 header spells its integers `int` and `unsigned int`, the FMI 3.0 header
/// `int32_t` and `uint32_t`: on the platforms this library builds for these are the same C
/// types, so either spelling checks either header.
const PRIMITIVES: [(&str, &str); 17] = [
    ("f64", "double"),
    ("f32", "float"),
    ("i8", "int8_t"),
    ("u8", "uint8_t"),
    ("i16", "int16_t"),
    ("u16", "uint16_t"),
    ("i32", "int32_t"),
    ("u32", "uint32_t"),
    ("i64", "int64_t"),
    ("u64", "uint64_t"),
    ("usize", "size_t"),
    ("c_char", "char"),
    ("c_int", "int"),
    ("c_uint", "unsigned int"),
    ("c_double", "double"),
    ("c_void", "void"),
    ("bool", "bool"),
];

/// Aliases of src/ffi that stand for a C type of another kind than their Rust definition,
/// the C type, and the Rust definitions that have its representation.
///
/// The headers' enums (`fmi2Status`, `fmi3DependencyKind`, …): C99 6.7.2.2 makes each
/// enumeration constant an `int` and lets the compiler pick the enum's compatible integer
/// type; gcc and clang pick `unsigned int` for an enum without negative constants, as all of
/// these are, so a declaration with `int` in place of `fmi2Status` is refused (an
/// incompatible pointer type). The x86-64 and AArch64 C ABIs pass and return such an enum
/// as its 32-bit integer, the register or slot an `i32` uses, and every constant has the
/// same bits as `int` or `unsigned int`: an alias defined as `c_int` or `i32` is the enum.
///
/// `fmi3Boolean` is C99 `bool`: one byte holding 0 or 1, which a `u8` reads and writes
/// with the same bits (and the byte lets the library refuse any other value a master
/// passes, where a Rust `bool` would make it undefined behaviour).
const NAMED: [(&str, &str, &[&str]); 7] = [
    ("Fmi2Status", "fmi2Status", &["c_int", "i32"]),
    ("Fmi2Type", "fmi2Type", &["c_int", "i32"]),
    ("Fmi2StatusKind", "fmi2StatusKind", &["c_int", "i32"]),
    ("Fmi3Status", "fmi3Status", &["c_int", "i32"]),
    (
        "Fmi3DependencyKind",
        "fmi3DependencyKind",
        &["c_int", "i32"],
    ),
    (
        "Fmi3IntervalQualifier",
        "fmi3IntervalQualifier",
        &["c_int", "i32"],
    ),
    ("Fmi3Boolean", "bool", &["u8", "bool"]),
];

/// `#[repr(C)]` structs of src/ffi and the header's struct type each one is; their fields
/// are checked one by one (see [`super::struct_checks`]).
const STRUCTS: [(&str, &str); 2] = [
    ("CallbackFunctions", "fmi2CallbackFunctions"),
    ("EventInfo", "fmi2EventInfo"),
];

/// Translates the types of one file at a time (its aliases), collecting a C typedef for
/// each function-pointer type met.
#[derive(Default)]
pub struct Translator {
    aliases: HashMap<String, Vec<String>>,
    typedefs: Vec<String>,
    structs_used: Vec<(String, String)>,
}

impl Translator {
    pub fn set_aliases(&mut self, aliases: HashMap<String, Vec<String>>) {
        self.aliases = aliases;
    }

    /// The structs translated since the last call, (Rust name, C type), each once.
    pub fn take_structs_used(&mut self) -> Vec<(String, String)> {
        std::mem::take(&mut self.structs_used)
    }

    /// The C type of a Rust type (not `()`).
    pub fn c_type_of(&mut self, ty: &[String]) -> Result<String, String> {
        self.c_type(ty, 0)
    }

    /// `typedef R (*rust_callback_N)(…);` for the function-pointer types the declarations use.
    pub fn typedefs(&self) -> &[String] {
        &self.typedefs
    }

    /// The C declaration of an export under its own name, e.g.
    /// `fmi2Status fmi2DoStep(void*, double, double, int);`.
    pub fn declaration(&mut self, export: &Export) -> Result<String, String> {
        let ret = self.return_type(export.ret.as_deref())?;
        let params = self.parameters(&export.params)?;
        Ok(format!("{ret} {}({params});", export.name))
    }

    fn return_type(&mut self, ret: Option<&[String]>) -> Result<String, String> {
        match ret {
            None => Ok("void".into()),
            Some([open, close]) if open == "(" && close == ")" => Ok("void".into()),
            Some(ty) => self.c_type(ty, 0),
        }
    }

    /// A C parameter list: `void` for none (an empty `()` would declare no prototype, which
    /// C lets match any parameters).
    fn parameters(&mut self, params: &[Vec<String>]) -> Result<String, String> {
        if params.is_empty() {
            return Ok("void".into());
        }
        let c: Result<Vec<String>, String> = params
            .iter()
            .map(|p| {
                if p.len() == 1 && p[0] == "..." {
                    Ok("...".into())
                } else {
                    self.c_type(p, 0)
                }
            })
            .collect();
        Ok(c?.join(", "))
    }

    fn c_type(&mut self, ty: &[String], depth: usize) -> Result<String, String> {
        let text = ty.join(" ");
        let unknown = || Err(format!("no C type for the Rust type `{text}`"));
        if depth > 16 {
            return Err(format!("`{text}`: aliases nest too deep"));
        }
        match ty.first().map(String::as_str) {
            Some("*") => {
                let pointee = self.c_type(&ty[2..], depth + 1)?;
                match ty.get(1).map(String::as_str) {
                    Some("const") if pointee.contains('*') || pointee.contains('(') => {
                        Ok(format!("{pointee} const*"))
                    }
                    Some("const") => Ok(format!("const {pointee}*")),
                    Some("mut") => Ok(format!("{pointee}*")),
                    _ => unknown(),
                }
            }
            Some("Option")
                if ty.get(1).is_some_and(|t| t == "<") && ty.last().is_some_and(|t| t == ">") =>
            {
                let inner = &ty[2..ty.len() - 1];
                let inner = inner
                    .strip_suffix([",".to_owned()].as_slice())
                    .unwrap_or(inner);
                self.function_pointer(inner, &text)
            }
            Some("fn" | "extern" | "unsafe") => Err(format!(
                "`{text}`: a function pointer a master may pass as NULL must be `Option<…>`"
            )),
            _ => {
                // A path (`std::ffi::c_int`) by its last segment.
                let segments = split_top(ty, "::");
                if segments.is_empty() || segments.iter().any(|s| s.len() != 1 || !is_ident(&s[0]))
                {
                    return unknown();
                }
                let name = segments[segments.len() - 1][0].as_str();
                if let Some((_, c, representations)) = NAMED.iter().find(|(r, ..)| *r == name) {
                    let definition = self.aliases.get(name).map(|d| d.join(" "));
                    return match definition {
                        Some(d) if representations.contains(&d.as_str()) => Ok((*c).to_owned()),
                        Some(d) => Err(format!(
                            "`{name}` is `{d}`; it stands for the C `{c}` only as one of {representations:?}"
                        )),
                        None => Err(format!("`{name}` is no type alias of this file")),
                    };
                }
                if let Some((_, c)) = STRUCTS.iter().find(|(r, _)| *r == name) {
                    let used = (name.to_owned(), (*c).to_owned());
                    if !self.structs_used.contains(&used) {
                        self.structs_used.push(used);
                    }
                    return Ok((*c).to_owned());
                }
                if let Some((_, c)) = PRIMITIVES.iter().find(|(r, _)| *r == name) {
                    return Ok((*c).to_owned());
                }
                if let Some(definition) = self.aliases.get(name).cloned() {
                    return self.c_type(&definition, depth + 1);
                }
                unknown()
            }
        }
    }

    /// `unsafe extern "C" fn(A, B) -> R` (the inside of an `Option`) as a typedef's name.
    fn function_pointer(&mut self, ty: &[String], text: &str) -> Result<String, String> {
        let ty = ty
            .strip_prefix(["unsafe".to_owned()].as_slice())
            .unwrap_or(ty);
        let is = |k: usize, s: &str| ty.get(k).is_some_and(|t| t == s);
        if !(is(0, "extern") && is(1, "\"C\"") && is(2, "fn") && is(3, "(")) {
            return Err(format!("no C type for the Rust type `{text}`"));
        }
        let close = super::source::closing(ty, 3)?;
        let params: Vec<Vec<String>> = split_top(&ty[4..close], ",")
            .into_iter()
            .map(|p| match p.iter().position(|t| t == ":") {
                Some(colon) => p[colon + 1..].to_vec(),
                None => p.to_vec(),
            })
            .collect();
        let ret = match ty.get(close + 1).map(String::as_str) {
            Some("->") => self.return_type(Some(&ty[close + 2..]))?,
            Some(_) => return Err(format!("no C type for the Rust type `{text}`")),
            None => "void".into(),
        };
        let params = self.parameters(&params)?;
        let name = format!("rust_callback_{}", self.typedefs.len());
        self.typedefs
            .push(format!("typedef {ret} (*{name})({params});"));
        Ok(name)
    }
}
