//! The colour scale of every heatmap and its legend: pure functions of the value, shared by
//! the figures and the TUI's terminal heatmaps so that both read the same.
//!
//! The scale is viridis (perceptually uniform, readable by colour-blind people and in grey),
//! interpolated linearly between 9 samples of matplotlib's table.

/// Viridis at 0, 1/8, ..., 1.
const VIRIDIS: [(u8, u8, u8); 9] = [
    (68, 1, 84),
    (71, 44, 122),
    (59, 81, 139),
    (44, 113, 142),
    (33, 144, 141),
    (39, 173, 129),
    (92, 200, 99),
    (170, 220, 50),
    (253, 231, 37),
];

/// Colour of a value on the scale from `lo` to `hi` (values outside are clamped).
/// A degenerate scale (`lo == hi`) or a non-finite value gives the middle colour.
pub fn colour(value: f64, lo: f64, hi: f64) -> (u8, u8, u8) {
    colour_at(fraction(value, lo, hi))
}

/// Where a value sits on the scale, in [0, 1]; 0.5 when that is undefined.
pub fn fraction(value: f64, lo: f64, hi: f64) -> f64 {
    let span = hi - lo;
    if !(value.is_finite() && lo.is_finite() && span.is_finite()) || span <= 0.0 {
        return 0.5;
    }
    ((value - lo) / span).clamp(0.0, 1.0)
}

/// Colour at a fraction `t` in [0, 1] of the scale.
pub fn colour_at(t: f64) -> (u8, u8, u8) {
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.5 };
    let x = t * (VIRIDIS.len() - 1) as f64;
    let i = (x.floor() as usize).min(VIRIDIS.len() - 2);
    let f = x - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    let mix = |p: u8, q: u8| (p as f64 + f * (q as f64 - p as f64)).round() as u8;
    (mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// A step of 1, 2 or 5 times a power of ten near `span / n`.
pub fn nice_step(span: f64, n: usize) -> f64 {
    let raw = span / n.max(1) as f64;
    if !(raw.is_finite() && raw > 0.0) {
        return 1.0;
    }
    let mag = 10f64.powf(raw.log10().floor());
    let r = raw / mag;
    let m = if r <= 1.0 {
        1.0
    } else if r <= 2.0 {
        2.0
    } else if r <= 5.0 {
        5.0
    } else {
        10.0
    };
    m * mag
}

/// Legend ticks: round numbers (multiples of a 1-2-5 step) inside `[lo, hi]`, about `n` of
/// them, increasing. Always includes at least one value: `[lo]` for a degenerate scale.
pub fn legend_ticks(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    if !(lo.is_finite() && hi.is_finite()) {
        return Vec::new();
    }
    if hi <= lo {
        return vec![lo];
    }
    let step = nice_step(hi - lo, n.max(1));
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    let ticks: Vec<f64> = (first..=last)
        .map(|k| {
            let v = k as f64 * step;
            // Snap rounding noise (0.30000000000000004) and -0 to the tick's own decimals.
            let d = decimals_for(step) as i32;
            let s = 10f64.powi(d);
            let r = (v * s).round() / s;
            if r == 0.0 { 0.0 } else { r }
        })
        .collect();
    if ticks.is_empty() { vec![lo, hi] } else { ticks }
}

/// Decimals that print every multiple of `step` exactly (0 for steps of 1 or more).
pub fn decimals_for(step: f64) -> usize {
    if !(step.is_finite() && step > 0.0) {
        return 0;
    }
    let d = -(step.log10().floor());
    if d <= 0.0 { 0 } else { (d as usize).min(12) }
}

/// Ticks formatted with the decimals their step needs.
pub fn tick_labels(ticks: &[f64]) -> Vec<String> {
    let step = if ticks.len() > 1 { ticks[1] - ticks[0] } else { ticks.first().map_or(1.0, |v| v.abs()) };
    let d = decimals_for(step);
    ticks.iter().map(|v| format!("{v:.d$}")).collect()
}

/// A scale symmetric about zero that covers `[lo, hi]`: for signed quantities, so that
/// zero sits in the middle of the legend.
pub fn symmetric(lo: f64, hi: f64) -> (f64, f64) {
    let m = lo.abs().max(hi.abs());
    (-m, m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ends_are_viridis_ends_and_clamped() {
        assert_eq!(colour(0.0, 0.0, 1.0), (68, 1, 84));
        assert_eq!(colour(1.0, 0.0, 1.0), (253, 231, 37));
        assert_eq!(colour(-5.0, 0.0, 1.0), colour(0.0, 0.0, 1.0));
        assert_eq!(colour(7.0, 0.0, 1.0), colour(1.0, 0.0, 1.0));
        assert_eq!(colour(0.5, 0.0, 1.0), VIRIDIS[4]);
        assert_eq!(colour(f64::NAN, 0.0, 1.0), VIRIDIS[4]);
        assert_eq!(colour(3.0, 2.0, 2.0), VIRIDIS[4]);
    }

    #[test]
    fn scale_is_monotone_in_lightness() {
        // Viridis brightens along the scale: sum of channels increases (perceived order).
        let l = |t: f64| {
            let (r, g, b) = colour_at(t);
            0.2126 * r as f64 + 0.7152 * g as f64 + 0.0722 * b as f64
        };
        let mut prev = l(0.0);
        for k in 1..=100 {
            let v = l(k as f64 / 100.0);
            assert!(v >= prev - 1e-9, "{k}");
            prev = v;
        }
    }

    #[test]
    fn ticks_are_round_and_inside() {
        let t = legend_ticks(-0.0123, 0.0312, 5);
        assert_eq!(t, vec![-0.01, 0.0, 0.01, 0.02, 0.03]);
        assert_eq!(tick_labels(&t), vec!["-0.01", "0.00", "0.01", "0.02", "0.03"]);
        let t = legend_ticks(0.0, 1.0, 4);
        assert_eq!(t, vec![0.0, 0.5, 1.0]);
        let t = legend_ticks(0.1, 0.7, 6);
        assert_eq!(t, vec![0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7]);
        assert_eq!(legend_ticks(2.0, 2.0, 5), vec![2.0]);
        assert!(legend_ticks(f64::NAN, 1.0, 5).is_empty());
        for v in legend_ticks(-3.3e-5, 1.7e-4, 5) {
            assert!((-3.3e-5..=1.7e-4).contains(&v));
        }
    }
}
