//! The controller's axes as typed commands over a [`Link`]. Replies and status bits as the
//! DMC-41x3 command reference (rev 1840) defines them:
//! - `TP` / `TE` / `TS` / `SC` without axes answer every axis of the controller (a DMC-4040
//!   answers four, ` 200, -10, 0, -110`), so the chains' axes are picked by letter;
//! - `TS` bits: 7 axis in motion, 6 position error exceeds the error limit, 5 motor off, 3
//!   forward limit switch inactive, 2 reverse limit switch inactive ("the limit switch bits
//!   are '1' when the switch is inactive and '0' when active");
//! - `SH` servo here, `MO` motor off, `ST` "Motors will come to a decelerated stop", `BG`
//!   refused with error 20 "Begin not valid with motor off", 21 "Begin not valid while
//!   running", 22 "Begin not possible due to Limit Switch";
//! - `PAm=`, `SPm=`, `ACm=`, `DCm=` set one axis (counts, counts/s, counts/s^2).

use super::link::{Link, LinkError};
use super::reply::numbers;

/// The letters of the axes chains 1, 2, 3 drive, and their places in a reply of all axes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Axes {
    pub letters: [char; 3],
}

impl Axes {
    /// Three distinct letters among A-H (`ABC`).
    pub fn parse(text: &str) -> Option<Axes> {
        let c: Vec<char> = text.trim().chars().map(|c| c.to_ascii_uppercase()).collect();
        let ok =
            c.len() == 3 && c.iter().all(|l| ('A'..='H').contains(l)) && c[0] != c[1] && c[1] != c[2] && c[0] != c[2];
        ok.then(|| Axes { letters: [c[0], c[1], c[2]] })
    }

    pub fn text(&self) -> String {
        self.letters.iter().collect()
    }

    fn index(l: char) -> usize {
        (l as u8 - b'A') as usize
    }
}

impl Default for Axes {
    fn default() -> Self {
        Axes { letters: ['A', 'B', 'C'] }
    }
}

/// One axis's `TS` byte.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AxisStatus(pub u8);

impl AxisStatus {
    pub fn moving(self) -> bool {
        self.0 & 0x80 != 0
    }
    pub fn position_error(self) -> bool {
        self.0 & 0x40 != 0
    }
    pub fn motor_off(self) -> bool {
        self.0 & 0x20 != 0
    }
    pub fn forward_limit(self) -> bool {
        self.0 & 0x08 == 0
    }
    pub fn reverse_limit(self) -> bool {
        self.0 & 0x04 == 0
    }
}

/// A link and the axes of the three chains.
#[derive(Debug)]
pub struct Controller {
    pub link: Link,
    pub axes: Axes,
}

impl Controller {
    pub fn new(link: Link, axes: Axes) -> Controller {
        Controller { link, axes }
    }

    /// The chains' values of an all-axes report (`TP`, `TE`, `TS`, `SC`).
    pub fn tell(&mut self, cmd: &str) -> Result<[f64; 3], LinkError> {
        let data = self.link.command(cmd)?;
        let v = numbers(&data).ok_or_else(|| LinkError::Unexpected {
            command: cmd.into(),
            data: data.clone(),
            expected: "numbers separated by commas".into(),
        })?;
        let mut out = [0.0; 3];
        for (k, l) in self.axes.letters.iter().enumerate() {
            out[k] = *v.get(Axes::index(*l)).ok_or_else(|| LinkError::Unexpected {
                command: cmd.into(),
                data: data.clone(),
                expected: format!("a value for axis {l} (the controller reported {} axes)", v.len()),
            })?;
        }
        Ok(out)
    }

    /// Encoder positions (counts).
    pub fn positions(&mut self) -> Result<[i64; 3], LinkError> {
        Ok(self.tell("TP")?.map(|v| v.round() as i64))
    }

    /// Position errors, commanded minus actual (counts).
    pub fn errors(&mut self) -> Result<[i64; 3], LinkError> {
        Ok(self.tell("TE")?.map(|v| v.round() as i64))
    }

    pub fn status(&mut self) -> Result<[AxisStatus; 3], LinkError> {
        Ok(self.tell("TS")?.map(|v| AxisStatus(v.clamp(0.0, 255.0) as u8)))
    }

    /// One command for each chain's axis: `{cmd}{axis}={value}`.
    pub fn per_axis(&mut self, cmd: &str, values: [i64; 3]) -> Result<(), LinkError> {
        for (l, v) in self.axes.letters.iter().zip(values) {
            self.link.command(&format!("{cmd}{l}={v}"))?;
        }
        Ok(())
    }

    /// `X ABC` for the chains' axes (`SH`, `MO`, `ST`, `BG`).
    pub fn all(&mut self, cmd: &str) -> Result<String, LinkError> {
        self.link.command(&format!("{cmd} {}", self.axes.text()))
    }
}
