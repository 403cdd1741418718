//! Names: what a column header means (label / name / target / point, SpatialAnalyzer's
//! Collection and Group, x, y, z with or without a unit), `::`-qualified point names, and
//! the numbers a tracker appends to a name it has already used (`X_L_1`, `X_L_2`).

use super::units::Unit;

/// What a column holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// The point's name.
    Label,
    /// SpatialAnalyzer's Collection.
    Collection,
    /// SpatialAnalyzer's Group (a round of the assistant points, a move of the grid).
    Group,
    /// Coordinate 0, 1, 2 (x, y, z), with the unit its header names.
    Coord(usize, Option<Unit>),
    /// The number of a grid move (grid point files).
    Move,
    /// Anything else: ignored.
    Other,
}

/// The role of a header cell. `target` names the point (SpatialAnalyzer's Target column).
pub fn role(header: &str) -> Role {
    let h = header.trim().to_ascii_lowercase();
    let squashed: String = h.chars().filter(|c| !matches!(c, ' ' | '_' | '-' | '.')).collect();
    match squashed.as_str() {
        // `PtID`: Leica's point id (the LS10 manual's job export `PtID East North Height Code`).
        "label" | "name" | "point" | "pointname" | "pointlabel" | "target" | "targetname" | "pointid" | "ptid" => {
            return Role::Label;
        }
        "collection" => return Role::Collection,
        "group" | "groupname" => return Role::Group,
        "move" | "moveno" | "movenumber" | "pose" | "poseno" | "posenumber" | "targetno" | "targetnumber"
        | "targetindex" | "index" => return Role::Move,
        _ => {}
    }
    // Leica's East, North, Height (easting, northing, elevation): x, y, z of a right-handed
    // frame with z up.
    let surveyed = [("easting", 0), ("east", 0), ("northing", 1), ("north", 1), ("height", 2), ("elevation", 2)];
    let (axis, rest) = match surveyed.iter().find(|(w, _)| h.starts_with(w)) {
        Some(&(w, a)) => (a, &h[w.len()..]),
        None => match h.chars().next() {
            Some('x') => (0, &h[1..]),
            Some('y') => (1, &h[1..]),
            Some('z') => (2, &h[1..]),
            _ => return Role::Other,
        },
    };
    let rest = rest.trim_start_matches(['_', ' ', '-']).trim();
    if rest.is_empty() {
        return Role::Coord(axis, None);
    }
    match Unit::from_word(rest) {
        Some(u) => Role::Coord(axis, Some(u)),
        None => Role::Other,
    }
}

/// A SpatialAnalyzer name `Collection::Group::Point` split into its qualifier
/// (`Collection::Group`) and the point's own name.
pub fn split_qualified(name: &str) -> (Option<&str>, &str) {
    match name.rfind("::") {
        Some(i) => (Some(&name[..i]).filter(|q| !q.is_empty()), name[i + 2..].trim()),
        None => (None, name),
    }
}

/// A name without the asterisks SpatialAnalyzer appends to make it unique, and how many
/// there were. SpatialAnalyzer's user manual (ASCII import, "Ensure unique names"): "If there
/// is a naming conflict, the offending point will have an asterisk appended", so `W_cso*` and
/// `W_cso**` are further readings of W_cso.
pub fn strip_unique_suffix(name: &str) -> (&str, usize) {
    let base = name.trim_end_matches('*');
    (base, name.len() - base.len())
}

/// `BASE_n` (`n` digits): the name and the number a tracker appended to it.
pub fn numbered(label: &str) -> Option<(&str, u32)> {
    let (base, n) = label.rsplit_once('_')?;
    if base.is_empty() || n.is_empty() || !n.chars().all(|c| c.is_ascii_digit()) {
        return None;
    }
    Some((base, n.parse().ok()?))
}

/// The trailing number of a group name (`T017`, `Move 17`, `pose_17`, `17`).
pub fn trailing_number(name: &str) -> Option<u32> {
    let digits: String =
        name.chars().rev().take_while(|c| c.is_ascii_digit()).collect::<Vec<_>>().into_iter().rev().collect();
    if digits.is_empty() { None } else { digits.parse().ok() }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_roles() {
        for h in ["label", "Name", "Point Name", "TARGET", "point"] {
            assert_eq!(role(h), Role::Label, "{h}");
        }
        assert_eq!(role("Collection"), Role::Collection);
        assert_eq!(role("Group"), Role::Group);
        assert_eq!(role("x"), Role::Coord(0, None));
        assert_eq!(role("x_mm"), Role::Coord(0, Some(Unit::Mm)));
        assert_eq!(role("Y [mm]"), Role::Coord(1, Some(Unit::Mm)));
        assert_eq!(role("z_in"), Role::Coord(2, Some(Unit::Inch)));
        assert_eq!(role("X (Inches)"), Role::Coord(0, Some(Unit::Inch)));
        assert_eq!(role("x_m"), Role::Coord(0, Some(Unit::M)));
        assert_eq!(role("quality"), Role::Other);
        assert_eq!(role("x_quality"), Role::Other);
        assert_eq!(role("Move"), Role::Move);
        // Leica's job export header: PtID East North Height Code.
        let leica: Vec<Role> = ["PtID", "East", "North", "Height", "Code"].iter().map(|h| role(h)).collect();
        assert_eq!(leica, [Role::Label, Role::Coord(0, None), Role::Coord(1, None), Role::Coord(2, None), Role::Other]);
        assert_eq!(role("Easting [m]"), Role::Coord(0, Some(Unit::M)));
    }

    #[test]
    fn qualified_and_numbered_names() {
        assert_eq!(split_qualified("A::Assist::W_cso"), (Some("A::Assist"), "W_cso"));
        assert_eq!(split_qualified("W_cso"), (None, "W_cso"));
        assert_eq!(numbered("X_L_2"), Some(("X_L", 2)));
        assert_eq!(numbered("X_2"), Some(("X", 2)));
        assert_eq!(numbered("X_L"), None);
        assert_eq!(numbered("P_"), None);
        assert_eq!(strip_unique_suffix("W_cso**"), ("W_cso", 2));
        assert_eq!(strip_unique_suffix("P"), ("P", 0));
        assert_eq!(trailing_number("T017"), Some(17));
        assert_eq!(trailing_number("Move 3"), Some(3));
        assert_eq!(trailing_number("Assist"), None);
    }
}
