//! Length units: named in a column header (`x_in`, `X [mm]`) or a comment line
//! (`// Units: Inches`), converted to mm (the check that the numbers are mm is in `scale`).

/// A length unit a tracker export may use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unit {
    Mm,
    Cm,
    M,
    Inch,
}

impl Unit {
    pub const ALL: [Unit; 4] = [Unit::Mm, Unit::Cm, Unit::M, Unit::Inch];

    /// Millimetres per unit.
    pub fn mm(self) -> f64 {
        match self {
            Unit::Mm => 1.0,
            Unit::Cm => 10.0,
            Unit::M => 1000.0,
            Unit::Inch => 25.4,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Unit::Mm => "millimetres",
            Unit::Cm => "centimetres",
            Unit::M => "metres",
            Unit::Inch => "inches",
        }
    }

    /// How to name it in a header.
    pub fn suffix(self) -> &'static str {
        match self {
            Unit::Mm => "mm",
            Unit::Cm => "cm",
            Unit::M => "m",
            Unit::Inch => "in",
        }
    }

    /// A unit word (any case): `mm`, `Millimeters`, `in`, `inch`, `Inches`, `m`, `metres`, ...
    pub fn from_word(w: &str) -> Option<Unit> {
        let w = w.trim().trim_matches(|c: char| "[]()<>{}/.:".contains(c)).trim().to_ascii_lowercase();
        Some(match w.as_str() {
            "mm" | "millimeter" | "millimeters" | "millimetre" | "millimetres" => Unit::Mm,
            "cm" | "centimeter" | "centimeters" | "centimetre" | "centimetres" => Unit::Cm,
            "m" | "meter" | "meters" | "metre" | "metres" => Unit::M,
            "in" | "inch" | "inches" | "\"" => Unit::Inch,
            _ => return None,
        })
    }

    /// The unit a comment line states: `Units: Inches`, `units = mm`, `Length unit: mm`, or a
    /// unit word alone (`Millimeters`).
    pub fn from_comment(text: &str) -> Option<Unit> {
        let t = text.trim();
        if let Some(u) = Unit::from_word(t) {
            return Some(u);
        }
        let lower = t.to_ascii_lowercase();
        let i = lower.find("unit")?;
        let rest = &t[i..];
        let rest = rest.trim_start_matches(|c: char| c.is_alphabetic());
        let rest = rest.trim_start_matches([' ', ':', '=', '\t']);
        Unit::from_word(rest.split_whitespace().next()?)
    }
}

/// Where the file's unit came from.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum UnitSource {
    /// No unit named anywhere: the numbers are taken as mm (and checked against the geometry).
    #[default]
    Unstated,
    /// Named by the coordinate columns' headers.
    Header(Unit),
    /// Named by a comment line (its number and text).
    Comment { unit: Unit, line: usize, text: String },
}

impl UnitSource {
    pub fn unit(&self) -> Unit {
        match self {
            UnitSource::Unstated => Unit::Mm,
            UnitSource::Header(u) | UnitSource::Comment { unit: u, .. } => *u,
        }
    }
}

impl std::fmt::Display for UnitSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let conv = |u: Unit| if u == Unit::Mm { String::new() } else { ", converted to mm".to_string() };
        match self {
            UnitSource::Unstated => write!(f, "no unit named (taken as mm)"),
            UnitSource::Header(u) => write!(f, "{} (column headers){}", u.name(), conv(*u)),
            UnitSource::Comment { unit, line, text } => {
                write!(f, "{} (line {line} `{text}`){}", unit.name(), conv(*unit))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_words_and_comment_lines() {
        assert_eq!(Unit::from_word("[mm]"), Some(Unit::Mm));
        assert_eq!(Unit::from_word("(Inches)"), Some(Unit::Inch));
        assert_eq!(Unit::from_word("Metres"), Some(Unit::M));
        assert_eq!(Unit::from_word("quality"), None);
        assert_eq!(Unit::from_comment("Units: Inches"), Some(Unit::Inch));
        assert_eq!(Unit::from_comment("units = mm"), Some(Unit::Mm));
        assert_eq!(Unit::from_comment("Millimeters"), Some(Unit::Mm));
        assert_eq!(Unit::from_comment("Length Units: Centimeters"), Some(Unit::Cm));
        assert_eq!(Unit::from_comment("Collection Group Target X Y Z"), None);
        assert_eq!(Unit::from_comment("units: parsecs"), None);
    }
}
