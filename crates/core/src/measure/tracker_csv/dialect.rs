//! The text layer of a tracker export: comment lines, the delimiter, quoted cells with their
//! columns, and numbers with a decimal point or a decimal comma.

/// What separates the columns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Delimiter {
    #[default]
    Comma,
    Semicolon,
    Tab,
    /// Runs of spaces or tabs (SpatialAnalyzer's ASCII export).
    Whitespace,
}

impl Delimiter {
    pub fn name(self) -> &'static str {
        match self {
            Delimiter::Comma => "comma-separated",
            Delimiter::Semicolon => "semicolon-separated",
            Delimiter::Tab => "tab-separated",
            Delimiter::Whitespace => "whitespace-separated",
        }
    }

    fn byte(self) -> Option<char> {
        match self {
            Delimiter::Comma => Some(','),
            Delimiter::Semicolon => Some(';'),
            Delimiter::Tab => Some('\t'),
            Delimiter::Whitespace => None,
        }
    }
}

/// One cell: its text (trimmed, unquoted) and its 1-based character column in the line.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    pub text: String,
    pub col: usize,
}

/// A line that is not blank and not a comment, with its 1-based number.
#[derive(Debug, Clone, PartialEq)]
pub struct Line<'a> {
    pub number: usize,
    pub text: &'a str,
}

/// A comment line's text after its marker (`//` or `#`), and its number.
#[derive(Debug, Clone, PartialEq)]
pub struct Comment<'a> {
    pub number: usize,
    pub text: &'a str,
}

/// The comment marker a line starts with, if any (tracker software writes `//`, people `#`).
fn comment_body(line: &str) -> Option<&str> {
    let t = line.trim_start();
    t.strip_prefix("//").or_else(|| t.strip_prefix('#'))
}

/// A line that states the unit without a comment marker (`Units: Inches`, `Units = mm`): a
/// unit line, not data. It starts with the word and holds no digit (data rows hold numbers).
fn is_unit_line(line: &str) -> bool {
    let t = line.trim();
    t.get(..4).is_some_and(|w| w.eq_ignore_ascii_case("unit"))
        && !t.chars().any(|c| c.is_ascii_digit())
        && super::units::Unit::from_comment(t).is_some()
}

/// Split text into data lines and comment lines (blank lines dropped; a BOM and `\r`
/// removed; a unit line without a marker counts as a comment).
pub fn lines(text: &str) -> (Vec<Line<'_>>, Vec<Comment<'_>>) {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let (mut data, mut comments) = (Vec::new(), Vec::new());
    for (k, raw) in text.split('\n').enumerate() {
        let l = raw.strip_suffix('\r').unwrap_or(raw);
        if l.trim().is_empty() {
            continue;
        }
        match comment_body(l) {
            Some(body) => comments.push(Comment { number: k + 1, text: body.trim() }),
            None if is_unit_line(l) => comments.push(Comment { number: k + 1, text: l.trim() }),
            None => data.push(Line { number: k + 1, text: l }),
        }
    }
    (data, comments)
}

/// Split one line into cells. Double quotes group a cell (`""` is a quote inside one).
pub fn split(line: &str, d: Delimiter) -> Vec<Cell> {
    let sep = d.byte();
    let is_sep = |c: char| match sep {
        Some(s) => c == s,
        None => c == ' ' || c == '\t',
    };
    let mut cells = Vec::new();
    let chars: Vec<char> = line.chars().collect();
    let mut i = 0;
    loop {
        // Whitespace-separated: runs of blanks are one separator, leading blanks none.
        if sep.is_none() {
            while i < chars.len() && is_sep(chars[i]) {
                i += 1;
            }
            if i >= chars.len() {
                break;
            }
        }
        let start = i;
        let mut text = String::new();
        let mut quoted = false;
        while i < chars.len() && (chars[i] == ' ' || chars[i] == '\t') && sep.is_some() && !is_sep(chars[i]) {
            i += 1;
        }
        let first_col = i;
        // Blank-separated files quote names with blanks in double or single quotes
        // (PowerInspect's point export: user names in double, generated ones in single).
        let quote = match chars.get(i) {
            Some('"') => Some('"'),
            Some('\'') if sep.is_none() => Some('\''),
            _ => None,
        };
        if let Some(q) = quote {
            quoted = true;
            i += 1;
            while i < chars.len() {
                if chars[i] == q {
                    if chars.get(i + 1) == Some(&q) {
                        text.push(q);
                        i += 2;
                        continue;
                    }
                    i += 1;
                    break;
                }
                text.push(chars[i]);
                i += 1;
            }
        }
        while i < chars.len() && !is_sep(chars[i]) {
            text.push(chars[i]);
            i += 1;
        }
        let text = if quoted { text.trim_end().to_string() } else { text.trim().to_string() };
        let col = if text.is_empty() { start + 1 } else { first_col + 1 };
        cells.push(Cell { text, col });
        if i >= chars.len() {
            break;
        }
        i += 1; // the separator
        if sep.is_some() && i >= chars.len() {
            cells.push(Cell { text: String::new(), col: i + 1 });
            break;
        }
    }
    cells
}

fn median(mut v: Vec<usize>) -> usize {
    v.sort_unstable();
    v.get(v.len() / 2).copied().unwrap_or(0)
}

/// The delimiter of the data lines: a semicolon or a tab when every line has one; between
/// commas and blanks, the one whose cells hold more numbers (`Point 1, 1.5, 2, 3` is
/// comma-separated with a blank in the name; `P 1,5 2,5 3,5` is blank-separated with decimal
/// commas); when that does not tell, a comma when every line has one and splitting at blanks
/// gives no more columns, else runs of blanks. `None`: one column.
pub fn detect_delimiter(data: &[Line<'_>]) -> Option<Delimiter> {
    let sample: Vec<&str> = data.iter().take(50).map(|l| l.text).collect();
    let fields = |d: Delimiter| -> Vec<usize> { sample.iter().map(|l| split(l, d).len()).collect() };
    let every = |d: Delimiter| !sample.is_empty() && fields(d).iter().all(|&n| n >= 2);
    for d in [Delimiter::Semicolon, Delimiter::Tab] {
        if every(d) {
            return Some(d);
        }
    }
    let numbers = |d: Delimiter| -> usize {
        let is_num = |t: &str| parse_number(t, is_decimal_comma_number(t)).is_ok();
        sample.iter().map(|l| split(l, d).iter().filter(|c| is_num(&c.text)).count()).sum()
    };
    if every(Delimiter::Comma) && every(Delimiter::Whitespace) {
        match numbers(Delimiter::Comma).cmp(&numbers(Delimiter::Whitespace)) {
            std::cmp::Ordering::Greater => return Some(Delimiter::Comma),
            std::cmp::Ordering::Less => return Some(Delimiter::Whitespace),
            std::cmp::Ordering::Equal => {}
        }
    }
    let ws = every(Delimiter::Whitespace).then(|| median(fields(Delimiter::Whitespace)));
    if every(Delimiter::Comma) {
        let c = median(fields(Delimiter::Comma));
        // As many blank-separated fields as comma-separated ones, and blanks inside most
        // comma cells: the commas are decimal commas.
        let blanks_inside =
            sample.iter().filter(|l| split(l, Delimiter::Comma).iter().any(|c| c.text.contains([' ', '\t']))).count();
        let blank_separated = ws.is_some_and(|w| w > c || (w == c && 2 * blanks_inside > sample.len()));
        if !blank_separated {
            return Some(Delimiter::Comma);
        }
    }
    ws.map(|_| Delimiter::Whitespace)
}

/// Does this cell look like a number written with a decimal comma (`-12,5`, `1,25E+01`)?
pub fn is_decimal_comma_number(t: &str) -> bool {
    let t = t.strip_prefix(['-', '+']).unwrap_or(t);
    let (mant, exp) = match t.find(['e', 'E']) {
        Some(i) => (&t[..i], Some(&t[i + 1..])),
        None => (t, None),
    };
    let Some((a, b)) = mant.split_once(',') else { return false };
    let digits = |s: &str| s.chars().all(|c| c.is_ascii_digit());
    digits(a)
        && !b.is_empty()
        && digits(b)
        && exp.is_none_or(|e| {
            let e = e.strip_prefix(['-', '+']).unwrap_or(e);
            !e.is_empty() && digits(e)
        })
}

/// A finite number; with `decimal_comma`, `,` is the decimal separator and a `.` is refused
/// (it could be a thousands separator). The message says what was found and expected.
pub fn parse_number(t: &str, decimal_comma: bool) -> Result<f64, String> {
    let s = if decimal_comma {
        if t.contains('.') {
            return Err(format!(
                "`{t}` has a decimal point, but this file writes decimal commas; expected one decimal separator throughout"
            ));
        }
        t.replace(',', ".")
    } else {
        if is_decimal_comma_number(t) {
            return Err(format!("`{t}` has a decimal comma; expected a decimal point in a comma-separated file"));
        }
        t.to_string()
    };
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(v) => Err(format!("`{t}` is {v}; expected a finite number")),
        Err(_) => Err(format!("`{t}` is not a number")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn texts(line: &str, d: Delimiter) -> Vec<String> {
        split(line, d).into_iter().map(|c| c.text).collect()
    }

    #[test]
    fn cells_and_their_columns() {
        let c = split("P, 1.5 ,\"A, B\",", Delimiter::Comma);
        assert_eq!(c.iter().map(|c| c.text.as_str()).collect::<Vec<_>>(), ["P", "1.5", "A, B", ""]);
        assert_eq!(c.iter().map(|c| c.col).collect::<Vec<_>>(), [1, 4, 9, 16]);
        assert_eq!(texts("  A  Assist\tW_cso  1.5  -2 ", Delimiter::Whitespace), ["A", "Assist", "W_cso", "1.5", "-2"]);
        assert_eq!(split("  A  B", Delimiter::Whitespace)[1].col, 6);
        assert_eq!(texts("\"Point 1\" 1 2", Delimiter::Whitespace), ["Point 1", "1", "2"]);
        assert_eq!(texts("a;;b", Delimiter::Semicolon), ["a", "", "b"]);
        assert_eq!(texts("'Point 7' 1 2 3 SP", Delimiter::Whitespace), ["Point 7", "1", "2", "3", "SP"]);
        assert_eq!(texts("O'Brien,1", Delimiter::Comma), ["O'Brien", "1"]);
    }

    #[test]
    fn delimiters_are_told_apart() {
        let d = |t: &str| detect_delimiter(&lines(t).0);
        assert_eq!(d("label,x_mm,y_mm\nP,1,2\n"), Some(Delimiter::Comma));
        assert_eq!(d("Name;X;Y;Z\nP;1,5;2;3\n"), Some(Delimiter::Semicolon));
        assert_eq!(d("Name\tX\tY\tZ\nP\t1.5\t2\t3\n"), Some(Delimiter::Tab));
        assert_eq!(d("// SA\nA Assist P 1.5 2 3\n"), Some(Delimiter::Whitespace));
        // Decimal commas between blanks are not a comma-separated file.
        assert_eq!(d("P 1,5 2,5 3,5\nC1 4,0 5,0 6,0\n"), Some(Delimiter::Whitespace));
        // A name with a blank in a comma-separated file is.
        assert_eq!(d("Point 1,1.5,2,3\n"), Some(Delimiter::Comma));
        assert_eq!(d("label, x, y\nP, 1, 2\n"), Some(Delimiter::Comma));
        // Names with blanks and a blank after each comma: still comma-separated.
        assert_eq!(d("Point 1, 1.5, 2, 3\nPoint 2, 4.5, 5, 6\n"), Some(Delimiter::Comma));
        assert_eq!(d("Name, X, Y, Z\nW cso, 0.5, 1.25, 0\n"), Some(Delimiter::Comma));
        assert_eq!(d("justonecolumn\n"), None);
    }

    #[test]
    fn comments_and_numbers() {
        let (data, comments) = lines("\u{feff}// Units: Inches\r\n\n# note\nP,1,2\r\n");
        assert_eq!(
            comments.iter().map(|c| (c.number, c.text)).collect::<Vec<_>>(),
            [(1, "Units: Inches"), (3, "note")]
        );
        assert_eq!((data[0].number, data[0].text), (4, "P,1,2"));
        // A unit line without a marker is no data line.
        let (data, comments) = lines("Units: Inches\nP 1 2 3\nUnit P2 4 5 6\n");
        assert_eq!(comments.iter().map(|c| (c.number, c.text)).collect::<Vec<_>>(), [(1, "Units: Inches")]);
        assert_eq!(data.len(), 2);
        assert_eq!(parse_number("-12,5", true), Ok(-12.5));
        assert_eq!(parse_number("1,25E+01", true), Ok(12.5));
        assert!(parse_number("1.234,5", true).unwrap_err().contains("decimal point"));
        assert!(parse_number("1,5", false).unwrap_err().contains("decimal comma"));
        assert!(parse_number("NaN", false).unwrap_err().contains("finite"));
        assert!(parse_number("abc", false).unwrap_err().contains("not a number"));
        assert!(is_decimal_comma_number("0,79") && !is_decimal_comma_number("1,2,3") && !is_decimal_comma_number(","));
    }
}
