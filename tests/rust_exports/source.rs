//! Rust source as tokens: the file's own `macro_rules!` expanded, its type aliases, and its
//! `#[no_mangle] extern "C"` functions. Only what src/ffi uses is understood; anything else
//! is an error naming it, never a guess.

use std::collections::HashMap;

/// One exported function: its name, each parameter's type and its return type, as tokens
/// (`None`: no `->`).
#[derive(Debug)]
pub struct Export {
    pub name: String,
    pub params: Vec<Vec<String>>,
    pub ret: Option<Vec<String>>,
}

fn is_ident_start(c: char) -> bool {
    c.is_alphabetic() || c == '_'
}

pub fn is_ident(token: &str) -> bool {
    token.chars().next().is_some_and(is_ident_start)
        && token.chars().all(|c| c.is_alphanumeric() || c == '_')
}

/// Tokens of Rust source; comments (doc comments too) are dropped, a literal is one token,
/// `$name` is one token.
pub fn tokenize(text: &str) -> Result<Vec<String>, String> {
    const PUNCT: [&str; 16] = [
        "...", "..", "->", "=>", "::", "==", "!=", "<=", ">=", "&&", "||", "+=", "-=", "*=", "/=",
        "|=",
    ];
    let c: Vec<char> = text.chars().collect();
    let at = |i: usize, s: &str| {
        s.chars()
            .enumerate()
            .all(|(k, ch)| c.get(i + k) == Some(&ch))
    };
    let string_end = |mut i: usize| -> Result<usize, String> {
        // `i` is just past the opening quote.
        while i < c.len() && c[i] != '"' {
            i += if c[i] == '\\' { 2 } else { 1 };
        }
        if i >= c.len() {
            return Err("unterminated string literal".into());
        }
        Ok(i + 1)
    };
    let mut tokens = Vec::new();
    let mut i = 0;
    while i < c.len() {
        let start = i;
        if c[i].is_whitespace() {
            i += 1;
            continue;
        } else if at(i, "//") {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
            continue;
        } else if at(i, "/*") {
            let mut depth = 0;
            while i < c.len() {
                if at(i, "/*") {
                    depth += 1;
                    i += 2;
                } else if at(i, "*/") {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
            continue;
        } else if c[i] == '"' {
            i = string_end(i + 1)?;
        } else if c[i] == '\'' {
            // A char literal ('x', '\n') or a lifetime ('a).
            if c.get(i + 1) == Some(&'\\') {
                i += 2;
                while i < c.len() && c[i] != '\'' {
                    i += 1;
                }
                i += 1;
            } else if c.get(i + 2) == Some(&'\'') {
                i += 3;
            } else {
                i += 1;
                while i < c.len() && (c[i].is_alphanumeric() || c[i] == '_') {
                    i += 1;
                }
            }
        } else if is_ident_start(c[i]) {
            while i < c.len() && (c[i].is_alphanumeric() || c[i] == '_') {
                i += 1;
            }
            let word: String = c[start..i].iter().collect();
            if c.get(i) == Some(&'"') && ["c", "b"].contains(&word.as_str()) {
                i = string_end(i + 1)?;
            } else if c.get(i) == Some(&'"') || (c.get(i) == Some(&'#') && word == "r") {
                return Err(format!("a literal `{word}\"…` this reader does not know"));
            }
        } else if c[i].is_ascii_digit() {
            while i < c.len()
                && (c[i].is_alphanumeric()
                    || c[i] == '_'
                    || (c[i] == '.' && c.get(i + 1).is_some_and(|d| d.is_ascii_digit())))
            {
                i += 1;
            }
        } else if c[i] == '$' && c.get(i + 1).is_some_and(|&d| is_ident_start(d)) {
            i += 1;
            while i < c.len() && (c[i].is_alphanumeric() || c[i] == '_') {
                i += 1;
            }
        } else if let Some(p) = PUNCT.iter().find(|p| at(i, p)) {
            i += p.len();
        } else {
            i += 1;
        }
        tokens.push(c[start..i].iter().collect());
    }
    Ok(tokens)
}

/// The index of the bracket that closes the one at `open`.
pub fn closing(tokens: &[String], open: usize) -> Result<usize, String> {
    let mut depth = 0usize;
    for (i, t) in tokens.iter().enumerate().skip(open) {
        match t.as_str() {
            "(" | "[" | "{" => depth += 1,
            ")" | "]" | "}" => {
                depth -= 1;
                if depth == 0 {
                    return Ok(i);
                }
            }
            _ => {}
        }
    }
    Err(format!("`{}` is never closed", tokens[open]))
}

/// Splits at each `sep` outside brackets, angle brackets included; a trailing separator
/// leaves no empty part.
pub fn split_top<'a>(tokens: &'a [String], sep: &str) -> Vec<&'a [String]> {
    let mut parts = Vec::new();
    let (mut depth, mut start) = (0i32, 0);
    for (i, t) in tokens.iter().enumerate() {
        match t.as_str() {
            "(" | "[" | "{" | "<" => depth += 1,
            ")" | "]" | "}" | ">" => depth -= 1,
            s if s == sep && depth == 0 => {
                parts.push(&tokens[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    if start < tokens.len() {
        parts.push(&tokens[start..]);
    }
    parts
}

/// A `macro_rules!` matcher: a literal token, `$name:kind`, or `$( … ) sep? op`.
#[derive(Debug)]
enum Matcher {
    Literal(String),
    Fragment(String, String),
    Repeat(Vec<Matcher>, Option<String>),
}

#[derive(Clone, Debug)]
enum Binding {
    One(Vec<String>),
    Many(Vec<Vec<String>>),
}

type Bindings = HashMap<String, Binding>;

struct Macro {
    matcher: Vec<Matcher>,
    body: Vec<String>,
}

fn repetition_end(tokens: &[String], open: usize) -> Result<(usize, Option<String>), String> {
    let close = closing(tokens, open)?;
    match tokens.get(close + 1).map(String::as_str) {
        Some("*" | "+" | "?") => Ok((close + 2, None)),
        Some(sep) if matches!(tokens.get(close + 2).map(String::as_str), Some("*" | "+")) => {
            Ok((close + 3, Some(sep.to_owned())))
        }
        _ => Err("a `$(…)` without `*`, `+` or `?`".into()),
    }
}

fn parse_matcher(tokens: &[String]) -> Result<Vec<Matcher>, String> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < tokens.len() {
        let t = &tokens[i];
        if t == "$" && tokens.get(i + 1).is_some_and(|t| t == "(") {
            let close = closing(tokens, i + 1)?;
            let inner = parse_matcher(&tokens[i + 2..close])?;
            if inner.iter().any(|m| matches!(m, Matcher::Repeat(..))) {
                return Err("a nested `$(…)` in a macro matcher".into());
            }
            let (next, sep) = repetition_end(tokens, i + 1)?;
            out.push(Matcher::Repeat(inner, sep));
            i = next;
        } else if let Some(name) = t.strip_prefix('$').filter(|n| !n.is_empty()) {
            match (tokens.get(i + 1), tokens.get(i + 2)) {
                (Some(colon), Some(kind)) if colon == ":" => {
                    out.push(Matcher::Fragment(name.to_owned(), kind.clone()));
                    i += 3;
                }
                _ => return Err(format!("`${name}` without a fragment kind")),
            }
        } else {
            out.push(Matcher::Literal(t.clone()));
            i += 1;
        }
    }
    Ok(out)
}

fn leading_literal(matchers: &[Matcher]) -> Option<&str> {
    match matchers.first() {
        Some(Matcher::Literal(t)) => Some(t),
        _ => None,
    }
}

/// Where a fragment other than `ident` ends: at `stop` outside brackets, or at the end.
fn fragment_end(input: &[String], start: usize, stop: Option<&str>) -> usize {
    let mut depth = 0i32;
    let mut i = start;
    while i < input.len() {
        let t = input[i].as_str();
        if depth == 0 && Some(t) == stop {
            break;
        }
        match t {
            "(" | "[" | "{" | "<" => depth += 1,
            ")" | "]" | "}" | ">" => depth -= 1,
            _ => {}
        }
        i += 1;
    }
    i
}

/// Matches `matchers` against `input` from `pos`, greedily and without backtracking (enough
/// for macros whose fragments are separated by literals); the position after the match.
fn match_sequence(
    matchers: &[Matcher],
    input: &[String],
    mut pos: usize,
    follow: Option<&str>,
    bindings: &mut Bindings,
) -> Result<usize, String> {
    for (k, m) in matchers.iter().enumerate() {
        let next = leading_literal(&matchers[k + 1..]).or(follow);
        match m {
            Matcher::Literal(t) => {
                if input.get(pos) != Some(t) {
                    return Err(format!("expected `{t}`, found {:?}", input.get(pos)));
                }
                pos += 1;
            }
            Matcher::Fragment(name, kind) => {
                let end = if kind == "ident" {
                    if !input.get(pos).is_some_and(|t| is_ident(t)) {
                        return Err(format!("`${name}:ident` given {:?}", input.get(pos)));
                    }
                    pos + 1
                } else {
                    fragment_end(input, pos, next)
                };
                if end == pos {
                    return Err(format!("`${name}:{kind}` given nothing"));
                }
                bindings.insert(name.clone(), Binding::One(input[pos..end].to_vec()));
                pos = end;
            }
            Matcher::Repeat(inner, sep) => {
                let first = leading_literal(inner);
                let inner_follow = sep.as_deref().or(first).or(next);
                let mut rounds: Vec<Bindings> = Vec::new();
                while pos < input.len() {
                    if let (false, Some(sep)) = (rounds.is_empty(), sep) {
                        if input[pos] != *sep {
                            break;
                        }
                        pos += 1;
                    }
                    if first.is_some_and(|f| input.get(pos).map(String::as_str) != Some(f)) {
                        break;
                    }
                    let mut round = Bindings::new();
                    pos = match_sequence(inner, input, pos, inner_follow, &mut round)?;
                    rounds.push(round);
                }
                for name in inner.iter().filter_map(|m| match m {
                    Matcher::Fragment(name, _) => Some(name),
                    _ => None,
                }) {
                    let each = rounds
                        .iter()
                        .map(|r| match &r[name] {
                            Binding::One(tokens) => tokens.clone(),
                            Binding::Many(_) => unreachable!("no nested repetitions"),
                        })
                        .collect();
                    bindings.insert(name.clone(), Binding::Many(each));
                }
            }
        }
    }
    Ok(pos)
}

fn transcribe(body: &[String], bindings: &Bindings) -> Result<Vec<String>, String> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < body.len() {
        let t = &body[i];
        if t == "$" && body.get(i + 1).is_some_and(|t| t == "(") {
            let close = closing(body, i + 1)?;
            let inner = &body[i + 2..close];
            let (next, sep) = repetition_end(body, i + 1)?;
            let lengths: Vec<usize> = inner
                .iter()
                .filter_map(|t| match bindings.get(t.strip_prefix('$')?) {
                    Some(Binding::Many(each)) => Some(each.len()),
                    _ => None,
                })
                .collect();
            let Some(&rounds) = lengths.first() else {
                return Err("a `$(…)` in a macro body that repeats no fragment".into());
            };
            if lengths.iter().any(|&n| n != rounds) {
                return Err("a `$(…)` over fragments repeated unequally often".into());
            }
            for k in 0..rounds {
                if let (true, Some(sep)) = (k > 0, &sep) {
                    out.push(sep.clone());
                }
                let mut round = bindings.clone();
                for (name, binding) in bindings {
                    if let Binding::Many(each) = binding {
                        round.insert(name.clone(), Binding::One(each[k].clone()));
                    }
                }
                out.extend(transcribe(inner, &round)?);
            }
            i = next;
        } else if let Some(name) = t.strip_prefix('$').filter(|n| !n.is_empty()) {
            match bindings.get(name) {
                Some(Binding::One(tokens)) => out.extend(tokens.iter().cloned()),
                Some(Binding::Many(_)) => return Err(format!("`${name}` used outside `$(…)`")),
                None => return Err(format!("`${name}` is no fragment of the macro")),
            }
            i += 1;
        } else {
            out.push(t.clone());
            i += 1;
        }
    }
    Ok(out)
}

/// The tokens with every `macro_rules!` of the file removed and each invocation of one
/// replaced by its expansion. Other macros (`format!`, …) are left as they are.
pub fn expand_macros(tokens: &[String]) -> Result<Vec<String>, String> {
    let mut macros: HashMap<String, Macro> = HashMap::new();
    let mut rest = Vec::new();
    let mut i = 0;
    while i < tokens.len() {
        if tokens[i] == "macro_rules" && tokens.get(i + 1).is_some_and(|t| t == "!") {
            let name = tokens.get(i + 2).cloned().unwrap_or_default();
            let open = i + 3;
            if tokens.get(open).map(String::as_str) != Some("{") {
                return Err(format!("macro_rules! {name}: expected `{{`"));
            }
            let end = closing(tokens, open)?;
            let rules = &tokens[open + 1..end];
            let bad = || format!("macro_rules! {name}: only one rule `(…) => {{…}}` is read");
            if rules.first().map(String::as_str) != Some("(") {
                return Err(bad());
            }
            let matcher_end = closing(rules, 0)?;
            if rules.get(matcher_end + 1).map(String::as_str) != Some("=>")
                || rules.get(matcher_end + 2).map(String::as_str) != Some("{")
            {
                return Err(bad());
            }
            let body_end = closing(rules, matcher_end + 2)?;
            if !rules[body_end + 1..].iter().all(|t| t == ";") {
                return Err(bad());
            }
            let matcher = parse_matcher(&rules[1..matcher_end])
                .map_err(|e| format!("macro_rules! {name}: {e}"))?;
            let body = rules[matcher_end + 3..body_end].to_vec();
            macros.insert(name, Macro { matcher, body });
            i = end + 1;
        } else {
            rest.push(tokens[i].clone());
            i += 1;
        }
    }
    let mut out = Vec::new();
    let mut i = 0;
    while i < rest.len() {
        let invoked = macros.get(&rest[i]).filter(|_| {
            rest.get(i + 1).is_some_and(|t| t == "!")
                && rest.get(i + 2).is_some_and(|t| t == "(" || t == "{")
        });
        let Some(m) = invoked else {
            out.push(rest[i].clone());
            i += 1;
            continue;
        };
        let name = &rest[i];
        let close = closing(&rest, i + 2)?;
        let args = &rest[i + 3..close];
        let mut bindings = Bindings::new();
        let used = match_sequence(&m.matcher, args, 0, None, &mut bindings)
            .map_err(|e| format!("{name}!({}): {e}", args.join(" ")))?;
        if used != args.len() {
            return Err(format!(
                "{name}!({}): `{}` is left over",
                args.join(" "),
                args[used..].join(" ")
            ));
        }
        out.extend(transcribe(&m.body, &bindings).map_err(|e| format!("{name}!: {e}"))?);
        i = close + 1;
        if rest.get(i).is_some_and(|t| t == ";") {
            i += 1;
        }
    }
    Ok(out)
}

/// `type Name = Type;` of the file, by name.
pub fn type_aliases(tokens: &[String]) -> HashMap<String, Vec<String>> {
    let mut aliases = HashMap::new();
    for (i, t) in tokens.iter().enumerate() {
        let (Some(name), Some(eq)) = (tokens.get(i + 1), tokens.get(i + 2)) else {
            continue;
        };
        if t == "type" && is_ident(name) && eq == "=" {
            let end = (i + 3..tokens.len())
                .find(|&k| tokens[k] == ";")
                .unwrap_or(tokens.len());
            aliases.insert(name.clone(), tokens[i + 3..end].to_vec());
        }
    }
    aliases
}

/// A struct's fields (name, type tokens) and whether it is `#[repr(C)]`.
#[derive(Debug)]
pub struct Struct {
    pub repr_c: bool,
    pub fields: Vec<(String, Vec<String>)>,
}

/// `struct Name { field: Type, … }` of the file, by name.
pub fn structs(tokens: &[String]) -> Result<HashMap<String, Struct>, String> {
    let mut found = HashMap::new();
    for i in 0..tokens.len() {
        let (Some(name), Some(open)) = (tokens.get(i + 1), tokens.get(i + 2)) else {
            continue;
        };
        if tokens[i] != "struct" || !is_ident(name) || open != "{" {
            continue;
        }
        // The attributes before `[pub] struct`.
        let mut start = if i > 0 && tokens[i - 1] == "pub" {
            i - 1
        } else {
            i
        };
        let mut repr_c = false;
        while start > 0 && tokens[start - 1] == "]" {
            let Some(hash) = (0..start)
                .rev()
                .find(|&k| tokens[k] == "#" && closing(tokens, k + 1).ok() == Some(start - 1))
            else {
                break;
            };
            let attribute = &tokens[hash..start];
            repr_c |= attribute.iter().any(|t| t == "repr") && attribute.iter().any(|t| t == "C");
            start = hash;
        }
        let close = closing(tokens, i + 2)?;
        let mut fields = Vec::new();
        for field in split_top(&tokens[i + 3..close], ",") {
            let mut field = field;
            while field.first().is_some_and(|t| t == "#") {
                field = &field[closing(field, 1)? + 1..];
            }
            if field.first().is_some_and(|t| t == "pub") {
                field = &field[1..];
                if field.first().is_some_and(|t| t == "(") {
                    field = &field[closing(field, 0)? + 1..];
                }
            }
            match field {
                [name, colon, ty @ ..] if colon == ":" && is_ident(name) && !ty.is_empty() => {
                    fields.push((name.clone(), ty.to_vec()))
                }
                _ => return Err(format!("struct {name}: a field `{}`", field.join(" "))),
            }
        }
        found.insert(name.clone(), Struct { repr_c, fields });
    }
    Ok(found)
}

/// Every `#[no_mangle] pub [unsafe] extern "C" fn`, in the order of the file.
pub fn exports(tokens: &[String]) -> Result<Vec<Export>, String> {
    let no_mangle = ["#", "[", "no_mangle", "]"];
    let mut found = Vec::new();
    for i in 0..tokens.len() {
        if tokens.len() < i + 4 || !tokens[i..i + 4].iter().zip(no_mangle).all(|(t, n)| t == n) {
            continue;
        }
        let mut j = i + 4;
        while tokens.get(j).is_some_and(|t| t == "#") {
            j = closing(tokens, j + 1)? + 1;
        }
        let at = |k: usize| tokens.get(k).map(String::as_str).unwrap_or("");
        if at(j) == "pub" {
            j += 1;
        }
        if at(j) == "unsafe" {
            j += 1;
        }
        if at(j) != "extern" || at(j + 1) != "\"C\"" || at(j + 2) != "fn" {
            return Err(format!(
                "#[no_mangle] on `{}`, not on an `extern \"C\" fn`",
                tokens[j..tokens.len().min(j + 6)].join(" ")
            ));
        }
        let name = at(j + 3).to_owned();
        if at(j + 4) != "(" {
            return Err(format!("{name}: generic or malformed signature"));
        }
        let close = closing(tokens, j + 4)?;
        let mut params = Vec::new();
        for param in split_top(&tokens[j + 5..close], ",") {
            let Some(colon) = param.iter().position(|t| t == ":") else {
                return Err(format!("{name}: a parameter without a type: {param:?}"));
            };
            params.push(param[colon + 1..].to_vec());
        }
        let ret = if at(close + 1) == "->" {
            let body = (close + 2..tokens.len())
                .find(|&k| tokens[k] == "{" || tokens[k] == "where")
                .ok_or_else(|| format!("{name}: no body"))?;
            Some(tokens[close + 2..body].to_vec())
        } else {
            None
        };
        found.push(Export { name, params, ret });
    }
    Ok(found)
}
