//! Initial fields of a fluid region: each component a number or an expression of the
//! coordinates (`velocity = ["-100*x", "100*y"]`, `pressure = "1000*(1 - y)"`).
//!
//! Expressions are parsed by `exmex`: `+ - * / ^`, parentheses, the functions of its
//! float operators (`sin cos tan exp ln sqrt abs floor ...`, docs/cases.md lists them),
//! the constants `PI`, `TAU`, `E`; the variables are the coordinates `x`, `y` (and `z` in
//! 3-D), in metres.
//! A bad expression is refused when the case is read, with the key and the reason; a value
//! that comes out infinite or NaN at a particle is refused when the particles are laid.

use super::CaseError;
use crate::math::Real;
use exmex::prelude::*;
use serde::{Deserialize, Serialize};

/// A number, or an expression of the coordinates.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Value {
    /// A constant.
    Number(Real),
    /// An expression of `x`, `y`, `z` (m).
    Expr(String),
}

impl From<Real> for Value {
    fn from(v: Real) -> Self {
        Value::Number(v)
    }
}

/// A [`Value`] ready to evaluate at a point.
#[derive(Clone, Debug)]
pub enum Field {
    /// A constant.
    Constant(Real),
    /// A parsed expression and, for each of its variables in its order, the coordinate.
    Expr(Box<FlatEx<Real>>, Vec<usize>),
}

/// Names of the coordinates in `d` dimensions.
const COORDS: [&str; 3] = ["x", "y", "z"];

impl Field {
    /// Parses `v` for `d` dimensions; `file` and `key` name it in the error.
    pub fn parse(v: &Value, d: usize, file: &str, key: &str) -> Result<Self, CaseError> {
        let text = match v {
            Value::Number(n) => {
                if !n.is_finite() {
                    return Err(CaseError::new(
                        file,
                        key,
                        format!("must be finite, got {n}"),
                    ));
                }
                return Ok(Field::Constant(*n));
            }
            Value::Expr(t) => t,
        };
        let fail = |m: String| Err(CaseError::new(file, key, m));
        if text.trim().is_empty() {
            return fail("empty expression".into());
        }
        let ex = match FlatEx::<Real>::parse(&expand_exponents(text)) {
            Ok(ex) => ex,
            Err(e) => {
                let msg = e.to_string().replace(['\n', '\r'], " ");
                return fail(format!("cannot parse `{text}`: {msg}"));
            }
        };
        let mut vars = Vec::new();
        for name in ex.var_names() {
            match COORDS[..d].iter().position(|c| c == name) {
                Some(k) => vars.push(k),
                None => {
                    return fail(format!(
                        "unknown variable `{name}` in `{text}`: the coordinates are {}",
                        COORDS[..d].join(", ")
                    ))
                }
            }
        }
        let field = Field::Expr(Box::new(ex), vars);
        // one evaluation at the origin catches what parsing lets through (an operator
        // given the wrong number of arguments); non-finite values there are allowed
        if let Err(e) = field.try_at(&[0.0; 3][..d]) {
            return fail(format!("cannot evaluate `{text}`: {e}"));
        }
        Ok(field)
    }

    /// The value at `x`, or the evaluator's message.
    fn try_at(&self, x: &[Real]) -> Result<Real, String> {
        match self {
            Field::Constant(c) => Ok(*c),
            Field::Expr(ex, vars) => {
                let vals: Vec<Real> = vars.iter().map(|&k| x[k]).collect();
                ex.eval(&vals)
                    .map_err(|e| e.to_string().replace(['\n', '\r'], " "))
            }
        }
    }

    /// The value at `x` (m), which must be finite: else an error naming `file`, `key`
    /// and the point.
    pub fn at(&self, x: &[Real], file: &str, key: &str) -> Result<Real, CaseError> {
        match self.try_at(x) {
            Ok(v) if v.is_finite() => Ok(v),
            Ok(v) => Err(CaseError::new(
                file,
                key,
                format!("evaluates to {v} at {x:?}: every value must be finite"),
            )),
            Err(e) => Err(CaseError::new(
                file,
                key,
                format!("cannot evaluate at {x:?}: {e}"),
            )),
        }
    }

    /// Whether the field is a constant.
    pub fn is_constant(&self) -> bool {
        matches!(self, Field::Constant(_))
    }
}

/// `text` with every number in scientific notation (`5e6`, `1.5E-3`) written out in
/// decimal (`5000000`, `0.0015`: the exact value, as `f64` displays it), which the parser
/// reads; names (`x2e3`) and the constant `E` are left alone.
fn expand_exponents(text: &str) -> String {
    let b = text.as_bytes();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < b.len() {
        let starts_number = (b[i].is_ascii_digit()
            || (b[i] == b'.' && b.get(i + 1).is_some_and(u8::is_ascii_digit)))
            && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_'));
        if !starts_number {
            let c = text[i..].chars().next().expect("in bounds");
            out.push(c);
            i += c.len_utf8();
            continue;
        }
        let mut j = i;
        while j < b.len() && (b[j].is_ascii_digit() || b[j] == b'.') {
            j += 1;
        }
        let mut k = j;
        if k < b.len() && (b[k] == b'e' || b[k] == b'E') {
            k += 1;
            if k < b.len() && (b[k] == b'+' || b[k] == b'-') {
                k += 1;
            }
            let digits = k;
            while k < b.len() && b[k].is_ascii_digit() {
                k += 1;
            }
            if k > digits {
                if let Ok(v) = text[i..k].parse::<Real>() {
                    out.push_str(&format!("{v}"));
                    i = k;
                    continue;
                }
            }
        }
        out.push_str(&text[i..j]);
        i = j;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str, d: usize) -> Result<Field, CaseError> {
        Field::parse(&Value::Expr(s.into()), d, "c.toml", "fluid[0].velocity[0]")
    }

    #[test]
    fn expressions_of_the_coordinates_evaluate() {
        let f = parse("-100*x + y^2", 2).unwrap();
        assert_eq!(f.at(&[0.5, 3.0], "", "").unwrap(), -41.0);
        let tg = parse("-sin(2*PI*x)*cos(2*PI*y)", 2).unwrap();
        let v = tg.at(&[0.25, 0.0], "", "").unwrap();
        assert!((v + 1.0).abs() < 1e-15, "{v}");
        // variables in any order of appearance
        let g = parse("z - 2*x", 3).unwrap();
        assert_eq!(g.at(&[1.0, 7.0, 5.0], "", "").unwrap(), 3.0);
        // scientific notation, and the constant E beside it
        let s = parse("5e6*(1 - x^2) + 1.5E-3*y + 2*E", 2).unwrap();
        let want = 5e6 * 0.75 + 1.5e-3 * 2.0 + 2.0 * std::f64::consts::E;
        assert!((s.at(&[0.5, 2.0], "", "").unwrap() - want).abs() < 1e-9);
        assert_eq!(expand_exponents("x*1e-3+2.5E+2-E"), "x*0.001+250-E");
        let c = Field::parse(&Value::Number(2.5), 2, "", "").unwrap();
        assert!(c.is_constant() && c.at(&[9.0, 9.0], "", "").unwrap() == 2.5);
    }

    #[test]
    fn bad_expressions_are_one_line_errors_naming_the_key() {
        for (text, want) in [
            ("-100*q", "unknown variable `q`"),
            ("2*z", "unknown variable `z`"),
            ("sin(x", "cannot parse"),
            ("", "empty expression"),
            ("x +* y", "cannot"),
        ] {
            let e = parse(text, 2).map(|_| ()).expect_err(text).to_string();
            assert!(e.contains("fluid[0].velocity[0]"), "{text}: {e}");
            assert!(e.contains(want), "{text}: {e}");
            assert!(!e.contains('\n'), "{text}: {e}");
        }
        let inf = parse("1/x", 2).unwrap();
        let e = inf
            .at(&[0.0, 1.0], "c.toml", "fluid[0].pressure")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("fluid[0].pressure") && e.contains("finite"),
            "{e}"
        );
    }
}
