//! The labels of the points the tracker measures (docs/model.md): the three points that set up the world frame, the assistant points
//! on the guides, the base and the platform, and the platform points read at every move.
//! Files, the checklists, the simulated stage and the pose fit all use these.

use super::TrackerPoint;
use super::world_frame::WorldFrame;

/// The world-frame points: the origin, a point on the x axis, a point on the y axis.
pub const WORLD_LABELS: [&str; 3] = ["W_cso", "W_csx", "W_csy"];

/// The platform points, in the as-built template's order: the centre P, then C1, C2, C3.
pub const PLATFORM_LABELS: [&str; 4] = ["P", "C1", "C2", "C3"];

/// The two named points on each guide (chains 1, 2, 3: the paper's guideways X, Y, Z); a
/// further label with the guide's prefix is one more point on it.
pub const GUIDE_LABELS: [[&str; 2]; 3] = [["X_L", "X_R"], ["Y_L", "Y_R"], ["Z_L", "Z_R"]];

/// The linkage ends on the sliders.
pub const SLIDER_LABELS: [&str; 3] = ["B1", "B2", "B3"];

/// The assistant-point labels an operator measures, in the checklist's order.
pub const ASSIST_LABELS: [&str; 13] =
    ["X_L", "X_R", "Y_L", "Y_R", "Z_L", "Z_R", "B1", "B2", "B3", "C1", "C2", "C3", "P"];

/// Mean tracker reading of a label (component-wise).
pub fn mean_point(points: &[TrackerPoint], label: &str) -> Option<[f64; 3]> {
    let mut s = [0.0; 3];
    let mut n = 0usize;
    for p in points.iter().filter(|p| p.label == label) {
        s[0] += p.x_mm;
        s[1] += p.y_mm;
        s[2] += p.z_mm;
        n += 1;
    }
    (n > 0).then(|| s.map(|v| v / n as f64))
}

/// World (x, y) of the mean reading of each platform label.
pub fn platform_xy(points: &[TrackerPoint], world: &WorldFrame) -> [Option<[f64; 2]>; 4] {
    PLATFORM_LABELS.map(|l| {
        mean_point(points, l).map(|p| {
            let w = world.to_world(p);
            [w[0], w[1]]
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_checklist_is_the_guides_the_sliders_then_the_platform_centre_last() {
        let mut built: Vec<&str> = GUIDE_LABELS.concat();
        built.extend(SLIDER_LABELS);
        built.extend(&PLATFORM_LABELS[1..]);
        built.push(PLATFORM_LABELS[0]);
        assert_eq!(built, ASSIST_LABELS);
    }
}
