//! The calibrated inverse kinematics as a DMC subroutine (`#IKQ`), so that the controller
//! commands calibrated moves without a PC in the loop.
//!
//! The controller's numbers are fixed point: multiples of 1/65536 (16 fraction bits), a
//! literal has at most 4 decimals, and expressions are evaluated strictly left to right
//! (no operator precedence), so every product is parenthesised. A 1/65536 step is 15 nm
//! on a value in mm and 7.6e-6 on a cosine, which would put 0.2 um on the 28 mm l3 alone:
//! the subroutine therefore
//! - works in units of 10 um (1 mm = 100 U), where 1/65536 U is 0.15 nm and the squares
//!   of the loop (at most 1.8e8 U^2) stay below 2^31;
//! - never calls @SIN/@COS: the platform angle enters as a Taylor series of the rotation
//!   dt = theta - theta0 (sin to r^5, cos to r^4, r in rad), valid for |dt| <= 6 deg with
//!   a series error below 5 nm; the angles of the chains are constants scaled by 1e4;
//! - takes the discriminant as (l2 - v)(l2 + v), v the vertex's offset across the guide,
//!   not c^2 - |w|^2 + l2^2 (whose |w|^2 of 200 mm would overflow and cancel);
//! - returns q in encoder counts, unrounded (`PA` rounds them: `@RND`).
//!
//! The closed form is that of docs/model.md#inverse-kinematics: `s_i = c - sqrt(l2^2 - v^2)`
//! with c, v the components of
//! `C_i - A_i` along and across guide i; `q_i = s_i - d0_i`.

use super::{GalilError, check};
use crate::model::params::{Chain, Params};

/// Widest rotation from theta0 the series covers (deg).
pub const IK_MAX_DT_DEG: f64 = 6.0;

/// Internal units per mm (10 um units).
const U_PER_MM: f64 = 100.0;

/// A literal the controller reads: 4 decimals, no sign (signs go to the operators).
fn lit(v: f64) -> String {
    format!("{:.4}", v.abs())
}

/// `(A*a)+(B*b)` with the signs of the constants folded into the operators (a leading
/// negative term becomes `0-(..)`: there is no unary minus before a product).
fn lin(terms: &[(&str, f64)]) -> String {
    let mut s = String::new();
    for (k, (var, c)) in terms.iter().enumerate() {
        let prod = format!("({var}*{})", lit(*c));
        match (k, *c < 0.0) {
            (0, false) => s += &prod,
            (0, true) => s += &format!("0-{prod}"),
            (_, false) => s += &format!("+{prod}"),
            (_, true) => s += &format!("-{prod}"),
        }
    }
    s
}

/// `-c` as text to append: `-1.2345` or `+1.2345`.
fn minus(c: f64) -> String {
    if c < 0.0 { format!("+{}", lit(c)) } else { format!("-{}", lit(c)) }
}

/// The calibrated IK as a program of its own: [`ik_routines`] and the error handlers
/// ([`super::handlers`]) that stop a `#CALMOVE` gone wrong. Checked against the rules.
pub fn dmc_ik(p: &Params, theta0_deg: f64, counts_per_mm: f64, axes: &str) -> Result<String, GalilError> {
    let ax: Vec<char> = axes.chars().collect();
    let mut s = ik_routines(p, theta0_deg, counts_per_mm, axes)?;
    for line in super::handlers::handler_lines(&ax) {
        s.push_str(&line);
        s.push('\n');
    }
    let problems = check::check_program(&s);
    if !problems.is_empty() {
        return Err(GalilError::Rules(problems.join("; ")));
    }
    Ok(s)
}

/// The `#IKQ` subroutine for parameters `p` about the orientation `theta0_deg`, returning
/// counts at `counts_per_mm`. Inputs `IKX`, `IKY` (mm), `IKT` (deg); outputs `IKQ1..IKQ3`
/// (counts, unrounded) and `IKERR` (0 ok, 1 orientation beyond theta0 +- 6 deg, 2 out of
/// reach). Also `#CALMOVE`, which moves the axes `axes` there. No error handlers: the grid
/// program carries these routines with its own ([`super::GalilOptions::ik`]), [`dmc_ik`]
/// adds them for a program of its own.
pub fn ik_routines(p: &Params, theta0_deg: f64, counts_per_mm: f64, axes: &str) -> Result<String, GalilError> {
    if !(counts_per_mm.is_finite() && counts_per_mm > 0.0) {
        return Err(GalilError::BadScale(counts_per_mm));
    }
    if let Some(label) = p.first_non_finite() {
        return Err(GalilError::Rules(format!("parameter {label} is not a finite number")));
    }
    let ax: Vec<char> = axes.chars().collect();
    if ax.len() != 3 {
        return Err(GalilError::BadAxes(axes.into()));
    }
    let mut l = ikq_start(theta0_deg, counts_per_mm);
    for (i, ch) in p.chains.iter().enumerate() {
        l.extend(chain_lines(i, ch, theta0_deg, counts_per_mm));
    }
    l.extend(["EN", "#IKFAR", "IKERR=1", "EN", "#IKBAD", "IKERR=2", "EN"].map(String::from));
    l.extend(calmove(axes, &ax));
    Ok(l.iter().map(|t| format!("{t}\n")).collect())
}

/// The routines' `REM` header and the start of `#IKQ`: the rotation from theta0 checked,
/// its series (sin and 1 - cos, x 1e4), the pose in internal units.
fn ikq_start(theta0_deg: f64, counts_per_mm: f64) -> Vec<String> {
    let mut l: Vec<String> = [
        "REM prrcal calibrated inverse kinematics for a DMC-40x0",
        "REM #IKQ in: IKX IKY (mm), IKT (deg) of the platform pose",
    ]
    .map(String::from)
    .to_vec();
    l.push(format!("REM out: IKQ1 IKQ2 IKQ3 joint targets in counts ({counts_per_mm} counts/mm)"));
    l.push(format!("REM IKERR 0 ok, 1 IKT beyond {theta0_deg} +-{IK_MAX_DT_DEG} deg, 2 out of reach"));
    l.push("REM q = s - d0 (s slider coordinate from A_i, d0 encoder zero offset)".into());
    l.push("REM fixed point: 10 um units, Taylor series in dt, no @SIN/@COS".into());
    l.push("#IKQ".into());
    l.push("IKERR=0".into());
    l.push(format!("IKDT=IKT{}", minus(theta0_deg)));
    l.push(format!("JP #IKFAR,@ABS[IKDT]>{IK_MAX_DT_DEG}"));
    // R = dt in 1e-4 rad; RR = R^2.
    l.push(format!("IKR=(IKDT*{})/10000", lit(std::f64::consts::PI / 180.0 * 1e8)));
    l.push("IKRR=IKR*IKR".into());
    l.push("IKT3=(IKR*IKRR)/600000000".into());
    l.push("IKT5=(IKT3*IKRR)/2000000000".into());
    // sin(dt) x 1e4 and (1 - cos dt) x 1e4.
    l.push("IKSN=IKR-IKT3+IKT5".into());
    l.push("IKCQ=IKRR/20000".into());
    l.push("IKCM=IKCQ-((IKCQ*IKCQ)/60000)".into());
    l.push(format!("IKXU=IKX*{U_PER_MM}"));
    l.push(format!("IKYU=IKY*{U_PER_MM}"));
    l
}

/// Chain `i`'s joint target `IKQ<i+1>`: the vertex C_i - A_i along (c) and across (v) the
/// guide, `s = c -+ sqrt(l2^2 - v^2)`, out of reach (`#IKBAD`) when the root is imaginary.
fn chain_lines(i: usize, ch: &Chain, theta0_deg: f64, counts_per_mm: f64) -> Vec<String> {
    let (sa, ca) = ch.alpha.sin_cos();
    let (a_along, a_across) = (ch.xa * ca + ch.ya * sa, -ch.xa * sa + ch.ya * ca);
    let g = ch.beta - ch.alpha + theta0_deg.to_radians();
    let (lc, ls) = (ch.l3 * g.cos() * U_PER_MM, ch.l3 * g.sin() * U_PER_MM);
    let l2 = ch.l2 * U_PER_MM;
    let per_u = counts_per_mm / U_PER_MM;
    let d0c = ch.d0 * counts_per_mm;
    let root = if ch.mode.root_sign() < 0.0 { "-" } else { "+" };
    vec![
        format!("REM chain {}", i + 1),
        format!("IKA={}", lin(&[("IKXU", ca * 1e4), ("IKYU", sa * 1e4)])),
        format!("IKA=(IKA/10000){}", minus(a_along * U_PER_MM)),
        format!("IKB={}", lin(&[("IKCM", lc), ("IKSN", ls)])),
        format!("IKC=IKA{}+(IKB/10000)", minus(lc)),
        format!("IKA={}", lin(&[("IKYU", ca * 1e4), ("IKXU", -sa * 1e4)])),
        format!("IKA=(IKA/10000){}", minus(a_across * U_PER_MM)),
        format!("IKB={}", lin(&[("IKCM", ls), ("IKSN", -lc)])),
        format!("IKV=IKA{}+(IKB/10000)", minus(ls)),
        format!("IKD=({}-IKV)*({}+IKV)", lit(l2), lit(l2)),
        "JP #IKBAD,IKD<0".into(),
        format!("IKQ{}=((IKC{root}@SQR[IKD])*{}){}", i + 1, lit(per_u), minus(d0c)),
    ]
}

/// `#CALMOVE`: `#IKQ` at the pose set, then a move of the axes `axes` (letters `ax`) there,
/// its encoders reported; `#CALNO` reports an IK error instead.
fn calmove(axes: &str, ax: &[char]) -> Vec<String> {
    let mut l: Vec<String> =
        ["REM #CALMOVE: a calibrated move to IKX IKY IKT (set them, XQ #CALMOVE)", "#CALMOVE", "TNUM=0"]
            .map(String::from)
            .to_vec();
    l.push(format!("{}=0", super::handlers::STOP_FLAG));
    l.push("JS #IKQ".into());
    l.push("JP #CALNO,IKERR<>0".into());
    for a in ax {
        l.push(format!("TW{a}={}", super::DEFAULT_MC_TIMEOUT_MS));
    }
    for (k, a) in ax.iter().enumerate() {
        l.push(format!("PA{a}=@RND[IKQ{}]", k + 1));
    }
    l.push(format!("BG {axes}"));
    l.push(format!("MC {axes}"));
    l.push(super::handlers::stop_check());
    l.push(format!("MG \"PRR MOVED \",_TP{}{{F10.0}},\" \",_TP{}{{F10.0}},\" \",_TP{}{{F10.0}}", ax[0], ax[1], ax[2]));
    l.extend(["EN", "#CALNO", "MG \"PRR ERR IK \",IKERR{F1.0}", "EN"].map(String::from));
    l
}
