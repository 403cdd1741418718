//! Contour lines of a scalar function on a lattice (marching squares): the reach limit
//! (reach margin = 0) and levels of J1's condition number drawn over heatmaps.

/// Segments of the level-`level` line of `f` sampled at `xs` x `ys` (row-major,
/// `values[iy * nx + ix]`; non-finite samples end the line). Each segment is a 2-point
/// polyline; together they draw the contour.
pub fn contour(xs: &[f64], ys: &[f64], values: &[f64], level: f64) -> Vec<Vec<(f64, f64)>> {
    let nx = xs.len();
    let mut out = Vec::new();
    if nx < 2 || ys.len() < 2 || values.len() != nx * ys.len() {
        return out;
    }
    for iy in 0..ys.len() - 1 {
        for ix in 0..nx - 1 {
            // Corners counter-clockwise from the lower left.
            let c = [(ix, iy), (ix + 1, iy), (ix + 1, iy + 1), (ix, iy + 1)];
            let v: Vec<f64> = c.iter().map(|&(i, j)| values[j * nx + i] - level).collect();
            if v.iter().any(|a| !a.is_finite()) {
                continue;
            }
            // Crossing points on the four edges.
            let mut pts = Vec::with_capacity(4);
            for e in 0..4 {
                let (a, b) = (e, (e + 1) % 4);
                if (v[a] > 0.0) != (v[b] > 0.0) {
                    let t = v[a] / (v[a] - v[b]);
                    let (pa, pb) = ((xs[c[a].0], ys[c[a].1]), (xs[c[b].0], ys[c[b].1]));
                    pts.push((pa.0 + t * (pb.0 - pa.0), pa.1 + t * (pb.1 - pa.1)));
                }
            }
            match pts.len() {
                2 => out.push(pts),
                4 => {
                    // Saddle: pair the crossings by the centre's sign.
                    let centre = v.iter().sum::<f64>() / 4.0;
                    if (centre > 0.0) == (v[0] > 0.0) {
                        out.push(vec![pts[0], pts[3]]);
                        out.push(vec![pts[1], pts[2]]);
                    } else {
                        out.push(vec![pts[0], pts[1]]);
                        out.push(vec![pts[2], pts[3]]);
                    }
                }
                _ => {}
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circle_contour_lies_on_the_circle() {
        let xs: Vec<f64> = (0..41).map(|i| -2.0 + 0.1 * i as f64).collect();
        let ys = xs.clone();
        let vals: Vec<f64> = ys.iter().flat_map(|y| xs.iter().map(move |x| x * x + y * y)).collect();
        let segs = contour(&xs, &ys, &vals, 1.0);
        assert!(segs.len() > 40);
        for s in &segs {
            for (x, y) in s {
                // Linear interpolation of r^2 across a 0.1 cell: within 0.01 of the unit circle.
                assert!((x.hypot(*y) - 1.0).abs() < 0.01, "({x}, {y})");
            }
        }
        assert!(contour(&xs, &ys, &vals, 100.0).is_empty());
        assert!(contour(&xs[..1], &ys, &vals, 1.0).is_empty());
    }
}
