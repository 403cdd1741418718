//! The accuracy figure over a region: one type for every kind of it.
//!
//! A figure is what the stage does over a named set of poses: the RMS and the largest |dp|
//! (um) and |dtheta| (arcsec). Which kind it is (predicted after, measured after, model
//! residual, the simulator's truth) is said by whoever holds it ([`super::PredictedError`],
//! the verdict's evidence, the validation's field names), never by the figure: a predicted
//! and a measured figure stay apart because they are held apart.

/// RMS and largest |dp| (um) and |dtheta| (arcsec) over a region's poses.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AccuracyFigure {
    pub rms_um: f64,
    pub max_um: f64,
    pub rms_arcsec: f64,
    pub max_arcsec: f64,
}

impl AccuracyFigure {
    /// The figure of one move: an independent scatter of RMS `um` and `arcsec` (the stage's
    /// repeatability) in quadrature on every number.
    pub fn with_scatter(self, um: f64, arcsec: f64) -> AccuracyFigure {
        AccuracyFigure {
            rms_um: self.rms_um.hypot(um),
            max_um: self.max_um.hypot(um),
            rms_arcsec: self.rms_arcsec.hypot(arcsec),
            max_arcsec: self.max_arcsec.hypot(arcsec),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_scatter_adds_in_quadrature_to_every_number() {
        let f = AccuracyFigure { rms_um: 3.0, max_um: 6.0, rms_arcsec: 8.0, max_arcsec: 15.0 };
        let g = f.with_scatter(4.0, 6.0);
        assert_eq!((g.rms_um, g.rms_arcsec), (5.0, 10.0));
        assert!((g.max_um - 52f64.sqrt()).abs() < 1e-12 && (g.max_arcsec - 261f64.sqrt()).abs() < 1e-12);
        assert_eq!(f.with_scatter(0.0, 0.0), f, "no scatter: the calibration's own figure");
    }
}
