//! The controller's numbers and expressions, and `MG`'s formats.
//!
//! Galil DMC-41x3 command reference (`read_file` id 53751207785): numbers are fixed point,
//! "32 bits of integer and 16 bits of fraction" (`$` entry); "Mathmatical operations are
//! calculated left to right rather than multiplication and division calculations performed
//! prior to addition and subraction. Example:1+2*3 = 9, not 7" (`%` entry, and `( , )`:
//! `MG 1+2*3` gives ` 9.0000`); comparators give 1 or 0. Where the reference is silent
//! (stated, conservative):
//! - `+`/`-` exact; `*` and `/` truncate toward zero to 1/65536; leaving +-2^31 is error 6;
//! - a literal is rounded to the nearest 1/65536;
//! - `@SQR`, `@SIN`, `@COS` (degrees) return the true value truncated to 1/65536; `@RND`
//!   rounds half away from zero; `@ABS` is exact; `@FRAC`, `@INT` split at the point;
//! - an undefined variable is `?` with code 1 (the controller reads an unknown word as an
//!   unrecognized command);
//! - `{Fn.m}` prints n integer digits with leading zeros and m decimals (none when m = 0),
//!   a `-` before negative numbers and nothing before others; `{Zn.m}` the same without the
//!   leading zeros; the default format is a space, the sign, the integer and 4 decimals
//!   (` 2.0000`, ` -0.4000` in the reference's MG and @FRAC examples).

use crate::bench::galil::codes::{self, DmcError};

/// 1.0 in the controller's fixed point.
pub const ONE: i64 = 1 << 16;
const LIMIT: i128 = (1i128 << 31) << 16;

/// A fixed-point value as f64.
pub fn to_f(v: i64) -> f64 {
    v as f64 / ONE as f64
}

/// An f64 as fixed point (nearest 1/65536).
pub fn from_f(v: f64) -> i64 {
    (v * ONE as f64).round() as i64
}

/// Within the controller's range, or error 6.
pub fn checked(v: i128) -> Result<i64, DmcError> {
    if v.abs() >= LIMIT {
        Err(DmcError::new(codes::OUT_OF_RANGE, format!("{} out of the controller's range", v as f64 / ONE as f64)))
    } else {
        Ok(v as i64)
    }
}

/// What an expression can read from the controller.
pub trait Operands {
    /// A variable's value.
    fn variable(&self, name: &str) -> Option<i64>;
    /// An array element; index -1 gives the length (command reference, `[ ]` entry).
    fn array(&self, name: &str, index: i64) -> Result<i64, DmcError>;
    /// An operand: `TPA` for `_TPA`, `TIME`.
    fn operand(&self, name: &str) -> Result<i64, DmcError>;
    /// `@IN[n]` and `@OUT[n]`.
    fn io(&self, function: &str, n: i64) -> Result<i64, DmcError>;
}

/// Evaluate an expression strictly left to right.
pub fn eval(e: &str, env: &dyn Operands) -> Result<i64, DmcError> {
    let t: Vec<char> = e.trim().chars().collect();
    if t.is_empty() {
        return Err(DmcError::new(codes::OPERAND, "an expression is missing"));
    }
    let mut i = 0;
    let v = chain(&t, &mut i, env)?;
    if i != t.len() {
        let rest: String = t[i..].iter().collect();
        let code = if rest.starts_with(')') { codes::PARENTHESES } else { codes::UNRECOGNIZED };
        return Err(DmcError::new(code, format!("unexpected `{rest}` in `{}`", e.trim())));
    }
    Ok(v)
}

fn chain(t: &[char], i: &mut usize, env: &dyn Operands) -> Result<i64, DmcError> {
    let mut acc = operand(t, i, env)?;
    skip_ws(t, i);
    while *i < t.len() && t[*i] != ')' && t[*i] != ']' {
        let two: String = t[*i..(*i + 2).min(t.len())].iter().collect();
        let op = match two.as_str() {
            "<=" | ">=" | "<>" => {
                *i += 2;
                two
            }
            _ => {
                let c = t[*i];
                if !"+-*/%<>=&|".contains(c) {
                    return Err(DmcError::new(codes::UNRECOGNIZED, format!("unexpected `{c}`")));
                }
                *i += 1;
                c.to_string()
            }
        };
        let b = operand(t, i, env)?;
        skip_ws(t, i);
        let (a, bw) = (acc as i128, b as i128);
        let truth = |c: bool| if c { ONE } else { 0 };
        acc = match op.as_str() {
            "+" => checked(a + bw)?,
            "-" => checked(a - bw)?,
            "*" => checked(a * bw / ONE as i128)?,
            "/" | "%" if b == 0 => return Err(DmcError::new(codes::OUT_OF_RANGE, "division by zero")),
            "/" => checked(a * ONE as i128 / bw)?,
            "%" => checked(a % bw)?,
            "<" => truth(acc < b),
            ">" => truth(acc > b),
            "=" => truth(acc == b),
            "<=" => truth(acc <= b),
            ">=" => truth(acc >= b),
            "<>" => truth(acc != b),
            "&" => acc & b,
            "|" => acc | b,
            _ => unreachable!("operators are listed above"),
        };
    }
    Ok(acc)
}

fn skip_ws(t: &[char], i: &mut usize) {
    while t.get(*i) == Some(&' ') {
        *i += 1;
    }
}

fn operand(t: &[char], i: &mut usize, env: &dyn Operands) -> Result<i64, DmcError> {
    skip_ws(t, i);
    let c = *t.get(*i).ok_or_else(|| DmcError::new(codes::OPERAND, "expression ends early"))?;
    if c == '(' {
        *i += 1;
        let v = chain(t, i, env)?;
        skip_ws(t, i);
        if t.get(*i) != Some(&')') {
            return Err(DmcError::new(codes::PARENTHESES, "missing )"));
        }
        *i += 1;
        return Ok(v);
    }
    if c == '-' {
        *i += 1;
        return checked(-(operand(t, i, env)? as i128));
    }
    if c == '$' {
        *i += 1;
        let s: String = t[*i..].iter().take_while(|c| c.is_ascii_hexdigit() || **c == '.').collect();
        *i += s.len();
        let (int, frac) = s.split_once('.').unwrap_or((&s, ""));
        let bad = || DmcError::new(codes::NOT_A_NUMBER, format!("bad hexadecimal ${s}"));
        if int.is_empty() || int.len() > 8 || frac.len() > 4 {
            return Err(bad());
        }
        let iv = u32::from_str_radix(int, 16).map_err(|_| bad())? as i32 as i64;
        let fv =
            if frac.is_empty() { 0 } else { i64::from_str_radix(&format!("{frac:0<4}"), 16).map_err(|_| bad())? };
        return Ok((iv << 16) | fv);
    }
    if c.is_ascii_digit() || c == '.' {
        let s: String = t[*i..].iter().take_while(|c| c.is_ascii_digit() || **c == '.').collect();
        *i += s.len();
        let v: f64 = s.parse().map_err(|_| DmcError::new(codes::NOT_A_NUMBER, format!("bad number {s}")))?;
        return checked((v * ONE as f64).round() as i128);
    }
    if c == '"' {
        return Err(DmcError::new(codes::UNRECOGNIZED, "strings are not modelled as values"));
    }
    let word: String = t[*i..].iter().take_while(|c| c.is_ascii_alphanumeric() || **c == '_' || **c == '@').collect();
    if word.is_empty() {
        return Err(DmcError::new(codes::UNRECOGNIZED, format!("unexpected `{c}`")));
    }
    *i += word.len();
    if let Some(f) = word.strip_prefix('@') {
        let arg = bracket(t, i, env)?;
        if f == "IN" || f == "OUT" {
            return env.io(f, arg >> 16);
        }
        let x = to_f(arg);
        let r = match f {
            "SQR" if x >= 0.0 => x.sqrt(),
            "SQR" => return Err(DmcError::new(codes::OUT_OF_RANGE, format!("@SQR of {x}"))),
            "ABS" => return checked((arg as i128).abs()),
            "SIN" => x.to_radians().sin(),
            "COS" => x.to_radians().cos(),
            "RND" => x.round(),
            "INT" => return Ok(arg / ONE * ONE),
            "FRAC" => return Ok(arg - arg / ONE * ONE),
            _ => return Err(DmcError::new(codes::BAD_FUNCTION, format!("function @{f} not modelled"))),
        };
        return checked((r * ONE as f64).trunc() as i128);
    }
    if let Some(op) = word.strip_prefix('_') {
        return env.operand(op);
    }
    if word == "TIME" {
        return env.operand("TIME");
    }
    if t.get(*i) == Some(&'[') {
        let idx = bracket(t, i, env)? >> 16;
        return env.array(&word, idx);
    }
    env.variable(&word).ok_or_else(|| DmcError::new(codes::UNRECOGNIZED, format!("variable {word} not defined")))
}

fn bracket(t: &[char], i: &mut usize, env: &dyn Operands) -> Result<i64, DmcError> {
    if t.get(*i) != Some(&'[') {
        return Err(DmcError::new(codes::MISSING_BRACKET, "expected ["));
    }
    *i += 1;
    let v = chain(t, i, env)?;
    if t.get(*i) != Some(&']') {
        return Err(DmcError::new(codes::MISSING_BRACKET, "missing ]"));
    }
    *i += 1;
    Ok(v)
}

/// Split at `sep` outside strings, brackets, braces and parentheses.
pub fn split_top(s: &str, sep: char) -> Vec<String> {
    let mut out = vec![String::new()];
    let (mut depth, mut quoted) = (0i32, false);
    for c in s.chars() {
        match c {
            '"' => quoted = !quoted,
            '(' | '[' | '{' if !quoted => depth += 1,
            ')' | ']' | '}' if !quoted => depth -= 1,
            _ => {}
        }
        if c == sep && depth == 0 && !quoted {
            out.push(String::new());
        } else if let Some(last) = out.last_mut() {
            last.push(c);
        }
    }
    out
}

/// The default number format: ` 2.0000`, ` -0.4000`.
pub fn default_format(v: i64) -> String {
    format!(" {:.4}", to_f(v))
}

/// An integer report as `TP`, `TE` give it (PF 10.0, the default): ` 200, -10, 0, -110`
/// (command reference, TP and TE examples).
pub fn integer_report(values: &[i64]) -> String {
    let v: Vec<String> = values.iter().map(|v| v.to_string()).collect();
    format!(" {}", v.join(", "))
}

/// A number in a `{...}` format (`F10.0`, `Z5.2`, `$8.4`).
pub fn formatted(v: i64, spec: &str) -> Result<String, DmcError> {
    let bad = || DmcError::new(codes::FORMAT, format!("format {{{spec}}}"));
    let (kind, rest) = spec.split_at(1);
    let (n, m) = rest.split_once('.').unwrap_or((rest, "0"));
    let (n, m): (usize, usize) = (n.parse().map_err(|_| bad())?, m.parse().map_err(|_| bad())?);
    if n > 10 || m > 4 {
        return Err(bad());
    }
    match kind {
        "F" | "Z" => {
            let x = to_f(v);
            let sign = if x < 0.0 { "-" } else { "" };
            let body = format!("{:.m$}", x.abs());
            let (int, frac) = body.split_once('.').unwrap_or((&body, ""));
            let int = if kind == "F" { format!("{int:0>n$}") } else { int.to_string() };
            Ok(if m == 0 { format!("{sign}{int}") } else { format!("{sign}{int}.{frac}") })
        }
        "$" => {
            let int = ((v >> 16) as u32) as u64;
            let hex = format!("{int:08X}");
            let int = &hex[8 - n.clamp(1, 8)..];
            let frac = format!("{:04X}", v & 0xFFFF);
            Ok(if m == 0 { format!("${int}") } else { format!("${int}.{}", &frac[..m]) })
        }
        _ => Err(bad()),
    }
}

/// Where a message goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Route {
    /// The configured port (`CF`), or the asking handle for a solicited message.
    Default,
    /// `{Ex}`: Ethernet handle x (0 = A).
    Handle(usize),
    /// `{Pn}`: a serial port (not on Ethernet: lost here).
    Serial,
}

/// An `MG` message: its text, whether a line end follows (`{N}` suppresses it), its route.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Message {
    pub text: String,
    pub newline: bool,
    pub route: Route,
}

/// `MG "str", {^n}, expr{F10.0}, ...` (command reference, MG entry: "Multiple strings,
/// variables, and ASCII characters may be used; each must be separated by a comma";
/// `{Fm.n}`, `{Zm.n}`, `{$m.n}`, `{N}`, `{^n}`, and `{Ex}`/`{Pn}` "at the beginning of the
/// message, right after MG").
pub fn message(args: &str, env: &dyn Operands) -> Result<Message, DmcError> {
    let mut m = Message { text: String::new(), newline: true, route: Route::Default };
    if args.trim().is_empty() {
        return Ok(m);
    }
    for item in split_top(args, ',') {
        let mut item = item.trim().to_string();
        let mut format: Option<String> = None;
        // Leading braces: routing, {N}, {^n}, or the format of the expression that follows.
        while let Some(rest) = item.strip_prefix('{') {
            let close = rest.find('}').ok_or_else(|| DmcError::new(codes::FORMAT, "`{` not closed"))?;
            let spec = rest[..close].trim().to_string();
            item = rest[close + 1..].trim().to_string();
            if spec == "N" {
                m.newline = false;
            } else if let Some(n) = spec.strip_prefix('^') {
                let n: u32 = n.trim().parse().map_err(|_| DmcError::new(codes::FORMAT, format!("{{{spec}}}")))?;
                m.text.push(char::from_u32(n).filter(|_| n < 256).ok_or_else(|| DmcError::new(codes::FORMAT, "{^n}"))?);
            } else if let Some(h) = spec.strip_prefix('E').filter(|h| h.len() == 1) {
                let c = h.as_bytes()[0];
                if !(b'A'..=b'H').contains(&c) {
                    return Err(DmcError::new(codes::FORMAT, format!("{{{spec}}}: handles are A-H")));
                }
                m.route = Route::Handle((c - b'A') as usize);
            } else if spec.starts_with('P') && spec.len() == 2 {
                m.route = Route::Serial;
            } else {
                format = Some(spec);
            }
        }
        if let Some(st) = item.strip_prefix('"') {
            let st = st.strip_suffix('"').ok_or_else(|| DmcError::new(codes::MISSING_QUOTE, "string not closed"))?;
            if st.len() > 76 {
                // MG entry: the string is "Limited to 76 characters".
                return Err(DmcError::new(codes::MISSING_QUOTE, "string longer than 76 characters"));
            }
            m.text += st;
            continue;
        }
        if item.is_empty() {
            continue;
        }
        // Trailing braces: `expr{F5.0}`, `expr{F5.0}{N}`.
        let mut expr = item.clone();
        while expr.ends_with('}') {
            let Some(at) = expr.rfind('{') else { break };
            let spec = expr[at + 1..expr.len() - 1].trim().to_string();
            expr.truncate(at);
            if spec == "N" {
                m.newline = false;
            } else {
                format = Some(spec);
            }
        }
        let v = eval(&expr, env)?;
        m.text += &match format {
            Some(f) => formatted(v, &f)?,
            None => default_format(v),
        };
    }
    Ok(m)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    struct Env(BTreeMap<String, i64>);
    impl Operands for Env {
        fn variable(&self, name: &str) -> Option<i64> {
            self.0.get(name).copied()
        }
        fn array(&self, _: &str, index: i64) -> Result<i64, DmcError> {
            Ok(index * 2 * ONE)
        }
        fn operand(&self, name: &str) -> Result<i64, DmcError> {
            if name == "TPA" { Ok(2_524_480 * ONE) } else { Err(DmcError::new(1, name)) }
        }
        fn io(&self, _: &str, n: i64) -> Result<i64, DmcError> {
            Ok(if n == 1 { ONE } else { 0 })
        }
    }

    fn env() -> Env {
        Env([("banana".to_string(), 3 * ONE), ("x".into(), 5 * ONE)].into_iter().collect())
    }

    #[test]
    fn the_references_examples() {
        let e = env();
        // `( , )` entry: MG 1+2*3 -> 9.0000, MG 1+(2*3) -> 7.0000.
        assert_eq!(default_format(eval("1+2*3", &e).unwrap()), " 9.0000");
        assert_eq!(default_format(eval("1+(2*3)", &e).unwrap()), " 7.0000");
        // `-` entry: MG banana - 1 -> 2.0000.
        assert_eq!(default_format(eval("banana - 1", &e).unwrap()), " 2.0000");
        // `%` entry: var = 10*30+60/30 evaluates as 12.
        assert_eq!(eval("10*30+60/30", &e).unwrap(), 12 * ONE);
        assert_eq!(eval("((10*30)+(60/30))", &e).unwrap(), 302 * ONE);
        // `$` entry: $7fffffff.0000 is 2147483647; @FRAC[-2.4] prints -0.4000.
        assert_eq!(eval("$7FFFFFFF.0000", &e).unwrap(), 2_147_483_647 * ONE);
        assert_eq!(default_format(eval("@FRAC[-2.4]", &e).unwrap()), " -0.4000");
        assert_eq!(default_format(eval("@ABS[-2147483647]", &e).unwrap()), " 2147483647.0000");
        // `&` entry: MG var1&var2/$10 (left to right) gives 0.9375.
        let mut v = env();
        v.0.insert("var1".into(), 0x1F * ONE);
        v.0.insert("var2".into(), 0xF * ONE);
        assert_eq!(to_f(eval("var1&var2/$10", &v).unwrap()), 0.9375);
        assert_eq!(eval("var1&(var2/$10)", &v).unwrap(), 0);
    }

    #[test]
    fn operands_functions_and_errors() {
        let e = env();
        assert_eq!(eval("_TPA>2524000", &e).unwrap(), ONE);
        assert_eq!(eval("@IN[1]+@IN[2]", &e).unwrap(), ONE);
        assert_eq!(eval("Q[3]", &e).unwrap(), 6 * ONE);
        assert_eq!(eval("1/3", &e).unwrap(), 65536 / 3, "truncated to 1/65536");
        assert_eq!(eval("7%4", &e).unwrap(), 3 * ONE);
        assert_eq!(eval("nope", &e).unwrap_err().code, codes::UNRECOGNIZED);
        assert_eq!(eval("40000*60000", &e).unwrap_err().code, codes::OUT_OF_RANGE);
        assert_eq!(eval("(1+2", &e).unwrap_err().code, codes::PARENTHESES);
        assert_eq!(eval("1/0", &e).unwrap_err().code, codes::OUT_OF_RANGE);
        assert_eq!(eval("@FOO[1]", &e).unwrap_err().code, codes::BAD_FUNCTION);
    }

    #[test]
    fn messages_and_formats() {
        let e = env();
        let m = message("\"PRR T \",x{F5.0},\" \",_TPA{F10.0}", &e).unwrap();
        assert_eq!(m.text, "PRR T 00005 0002524480");
        assert!(m.newline && m.route == Route::Default);
        let m = message("{EB}\"hi\",{^13},{^10},x{Z4.2}{N}", &e).unwrap();
        assert_eq!((m.text.as_str(), m.newline, m.route), ("hi\r\n5.00", false, Route::Handle(1)));
        assert_eq!(message("{Z10.0}x", &e).unwrap().text, "5");
        assert_eq!(message("x", &e).unwrap().text, " 5.0000");
        assert_eq!(formatted(-12 * ONE, "F5.0").unwrap(), "-00012");
        assert_eq!(formatted(200 * ONE, "$6.0").unwrap(), "$0000C8", "TP entry: 200 is $0000C8 in PF-6.0");
        assert_eq!(message("\"open", &e).unwrap_err().code, codes::MISSING_QUOTE);
        assert_eq!(message("x{Q3}", &e).unwrap_err().code, codes::FORMAT);
        assert_eq!(integer_report(&[200, -10, 0, -110]), " 200, -10, 0, -110", "TP entry's example");
    }
}
