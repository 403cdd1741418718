//! One servo axis of the simulated controller: its parameters, its trapezoidal profile in
//! simulated time, its switches and status.
//!
//! Command reference (`read_file` id 53751207785): SP "default 25,000" counts/s; AC and DC
//! default 256,000 counts/s^2, "rounded down to the nearest factor of 1024"; TW "n = -1
//! disables the timeout", default 32,766 ms; ER default 16,384 counts; TE is "the difference
//! between commanded (RP) and actual (TP) position"; TS bits: "Bit 7 Axis in motion Bit 6
//! Position error exceeds error limit Bit 5 Motor off Bit 4 Reserved (0) Bit 3 Forward Limit
//! switch inactive Bit 2 Reverse Limit switch inactive Bit 1 Home switch status Bit 0
//! Position Latch has occurred", with the example `TSB` = 15 for an idle servoed axis with
//! its switches inactive (home input high, latch bit 1); `_LFm` "= 0 when the limit switch
//! state will not allow motion in the positive direction".

/// Per-axis settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisParams {
    /// Speed (counts/s).
    pub sp: f64,
    /// Acceleration and deceleration (counts/s^2).
    pub ac: f64,
    pub dc: f64,
    /// MC timeout (ms), -1 disabled.
    pub tw_ms: i64,
    /// Error limit (counts), -1 disabled.
    pub er: i64,
    /// Off on error (OE): 0 off, 1 position error and abort, 2 limit switch, 3 both.
    pub oe: u8,
}

impl Default for AxisParams {
    fn default() -> Self {
        AxisParams { sp: 25_000.0, ac: 256_000.0, dc: 256_000.0, tw_ms: 32_766, er: 16_384, oe: 0 }
    }
}

/// One phase of a profile: constant acceleration from a start.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Phase {
    t: f64,
    s: f64,
    v: f64,
    a: f64,
    dur: f64,
}

/// A point-to-point profile along one axis (times in ms, distance in counts along `dir`).
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    p0: f64,
    dir: f64,
    distance: f64,
    phases: Vec<Phase>,
}

impl Profile {
    /// A trapezoid (a triangle when the distance is too short to reach the speed) from `p0`
    /// to `p1` at `now`, speed `sp` counts/s, acceleration `ac` and deceleration `dc`
    /// counts/s^2. Speed 0 never arrives.
    pub fn new(now: f64, p0: f64, p1: f64, sp: f64, ac: f64, dc: f64) -> Profile {
        let d = (p1 - p0).abs();
        let dir = if p1 >= p0 { 1.0 } else { -1.0 };
        let (v, a, de) = (sp / 1e3, ac / 1e6, dc / 1e6);
        let mut phases = Vec::new();
        if d > 0.0 {
            if v <= 0.0 {
                phases.push(Phase { t: now, s: 0.0, v: 0.0, a: 0.0, dur: f64::INFINITY });
            } else {
                let (da, dd) = (v * v / (2.0 * a), v * v / (2.0 * de));
                if da + dd <= d {
                    let (ta, tc, td) = (v / a, (d - da - dd) / v, v / de);
                    phases.push(Phase { t: now, s: 0.0, v: 0.0, a, dur: ta });
                    phases.push(Phase { t: now + ta, s: da, v, a: 0.0, dur: tc });
                    phases.push(Phase { t: now + ta + tc, s: d - dd, v, a: -de, dur: td });
                } else {
                    let vp = (2.0 * d * a * de / (a + de)).sqrt();
                    let (ta, td) = (vp / a, vp / de);
                    phases.push(Phase { t: now, s: 0.0, v: 0.0, a, dur: ta });
                    phases.push(Phase { t: now + ta, s: vp * vp / (2.0 * a), v: vp, a: -de, dur: td });
                }
            }
        }
        Profile { p0, dir, distance: d, phases: if phases.is_empty() { vec![zero_phase(now)] } else { phases } }
    }

    /// When the profile ends (ms).
    pub fn end(&self) -> f64 {
        self.phases.last().map_or(0.0, |p| p.t + p.dur)
    }

    /// When it started (ms).
    pub fn start(&self) -> f64 {
        self.phases[0].t
    }

    /// Direction of travel: +1, -1, or 0 for no motion.
    pub fn direction(&self) -> f64 {
        if self.distance > 0.0 { self.dir } else { 0.0 }
    }

    /// Distance along the direction and speed (counts/ms) at `t`.
    fn state(&self, t: f64) -> (f64, f64) {
        for p in &self.phases {
            if t < p.t + p.dur || p.dur.is_infinite() {
                let dt = (t - p.t).max(0.0);
                return ((p.s + p.v * dt + 0.5 * p.a * dt * dt).min(self.distance), (p.v + p.a * dt).max(0.0));
            }
        }
        (self.distance, 0.0)
    }

    /// Commanded position (counts) at `t`.
    pub fn position(&self, t: f64) -> f64 {
        self.p0 + self.dir * self.state(t).0
    }

    /// Where the profile ends (counts).
    pub fn final_position(&self) -> f64 {
        self.p0 + self.dir * self.distance
    }

    /// A decelerating stop from `t` at `dc` counts/s^2 (ST, a limit switch).
    pub fn stopped(&self, t: f64, dc: f64) -> Profile {
        let (s, v) = self.state(t);
        let de = dc / 1e6;
        let stop = (s + v * v / (2.0 * de)).min(self.distance);
        let dur = if v > 0.0 { v / de } else { 0.0 };
        Profile { p0: self.p0, dir: self.dir, distance: stop, phases: vec![Phase { t, s, v, a: -de, dur }] }
    }

    /// An instant stop at `t` (AB, MO).
    pub fn aborted(&self, t: f64) -> Profile {
        let (s, _) = self.state(t);
        Profile { p0: self.p0, dir: self.dir, distance: s, phases: vec![Phase { t, s, v: 0.0, a: 0.0, dur: 0.0 }] }
    }
}

fn zero_phase(now: f64) -> Phase {
    Phase { t: now, s: 0.0, v: 0.0, a: 0.0, dur: 0.0 }
}

/// A fault armed on an axis for its current move.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Armed {
    /// The axis stops this many counts short of its target.
    Stall(i64),
    /// Halfway through the move the limit switch in the direction of travel goes active.
    Limit,
    /// Halfway through the move the error jumps this far beyond ER.
    PosErr(i64),
}

/// One axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    pub params: AxisParams,
    pub motor_off: bool,
    /// The target of the next BG (PA/PR), counts.
    pub target: i64,
    /// The commanded position when not profiling (counts).
    pub rp: f64,
    pub profile: Option<Profile>,
    /// The encoder (counts) when not profiling.
    pub tp: i64,
    /// The encoder reads where the servo settled (false between a profile's end and the
    /// stage's settling).
    pub settled: bool,
    pub stop_code: u8,
    pub forward_limit: bool,
    pub reverse_limit: bool,
    /// The encoder's count at joint 0 (DP moves it).
    pub zero: i64,
    /// A position error held by a fault (counts, signed): TP = RP - lag.
    pub lag: i64,
    pub armed: Option<Armed>,
    /// When the last profile ended (ms; the MC timeout counts from there).
    pub profile_done_ms: f64,
    /// The BG number of the axis' current or last move.
    pub move_no: usize,
    /// The encoder when that move began, and its direction (+1, -1, 0).
    pub before: i64,
    pub dir: f64,
    /// The encoder reached or passed the move's end on its way to rest (what `MC` waits
    /// for: MC and #MCTIME entries, "reach or pass the target").
    pub reached: bool,
}

impl Axis {
    pub fn new(encoder: i64) -> Axis {
        Axis {
            params: AxisParams::default(),
            motor_off: true,
            target: encoder,
            rp: encoder as f64,
            profile: None,
            tp: encoder,
            settled: true,
            stop_code: 1,
            forward_limit: false,
            reverse_limit: false,
            zero: 0,
            lag: 0,
            armed: None,
            profile_done_ms: 0.0,
            move_no: 0,
            before: encoder,
            dir: 0.0,
            reached: true,
        }
    }

    pub fn profiling(&self) -> bool {
        self.profile.is_some()
    }

    /// Commanded position RP (counts) at `t`.
    pub fn rp_at(&self, t: f64) -> f64 {
        self.profile.as_ref().map_or(self.rp, |p| p.position(t))
    }

    /// Encoder TP (counts) at `t`.
    pub fn tp_at(&self, t: f64) -> i64 {
        match &self.profile {
            Some(p) => p.position(t).round() as i64 - self.lag,
            None => self.tp,
        }
    }

    /// Position error TE = RP - TP (counts) at `t`.
    pub fn te_at(&self, t: f64) -> i64 {
        self.rp_at(t).round() as i64 - self.tp_at(t)
    }

    /// |TE| beyond the error limit.
    pub fn over_error_limit(&self, t: f64) -> bool {
        self.params.er >= 0 && self.te_at(t).abs() > self.params.er
    }

    /// TS: the status byte.
    pub fn status(&self, t: f64) -> i64 {
        let mut s = 0b11; // home input high, latch not armed (the reference's TSB = 15 example)
        if self.profiling() {
            s |= 1 << 7;
        }
        if self.over_error_limit(t) {
            s |= 1 << 6;
        }
        if self.motor_off {
            s |= 1 << 5;
        }
        if !self.forward_limit {
            s |= 1 << 3;
        }
        if !self.reverse_limit {
            s |= 1 << 2;
        }
        s
    }

    /// Begin a move to `target` at `t`.
    pub fn begin(&mut self, t: f64, move_no: usize) {
        self.before = self.tp_at(t);
        self.dir = self.direction_to_target(t);
        let p0 = self.rp_at(t);
        let p = &self.params;
        self.profile = Some(Profile::new(t, p0, self.target as f64, p.sp, p.ac, p.dc));
        self.settled = false;
        self.reached = false;
        self.stop_code = 0;
        self.move_no = move_no;
    }

    /// Direction of the current or next move toward `target` (+1, -1, 0).
    pub fn direction_to_target(&self, t: f64) -> f64 {
        let d = self.target as f64 - self.rp_at(t);
        if d > 0.0 {
            1.0
        } else if d < 0.0 {
            -1.0
        } else {
            0.0
        }
    }

    /// The profile ends now: the command stays at its final position.
    pub fn end_profile(&mut self, t: f64) {
        if let Some(p) = self.profile.take() {
            self.rp = p.final_position();
            self.tp = self.rp.round() as i64 - self.lag;
            self.profile_done_ms = t;
            if self.stop_code == 0 {
                self.stop_code = 1;
            }
        }
    }

    /// Decelerating stop (ST, limit).
    pub fn stop(&mut self, t: f64, code: u8) {
        if let Some(p) = &self.profile {
            self.profile = Some(p.stopped(t, self.params.dc));
            self.stop_code = code;
        }
    }

    /// Instant stop (AB, MO).
    pub fn abort(&mut self, t: f64, code: u8) {
        if let Some(p) = &self.profile {
            self.profile = Some(p.aborted(t));
            self.stop_code = code;
        }
    }

    /// SH: servo here, the command taken at the encoder (TE = 0); a limit latched since a
    /// motor off clears (an operator has cleared it).
    pub fn servo_here(&mut self, t: f64) {
        if self.profiling() {
            return;
        }
        if self.motor_off {
            self.forward_limit = false;
            self.reverse_limit = false;
        }
        self.motor_off = false;
        self.lag = 0;
        self.tp = self.tp_at(t);
        self.rp = self.tp as f64;
    }
}

/// AC/DC as the controller stores them: rounded down to a multiple of 1024, within
/// 1,024-1,073,740,800.
pub fn accel_value(v: f64) -> Option<f64> {
    let v = (v / 1024.0).floor() * 1024.0;
    (1024.0..=1_073_740_800.0).contains(&v).then_some(v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn a_trapezoid_reaches_its_target_in_the_textbook_time() {
        // 100,000 counts at the defaults: 25,000 counts/s, 256,000 counts/s^2 both ways.
        let p = Profile::new(0.0, 0.0, 100_000.0, 25_000.0, 256_000.0, 256_000.0);
        let (ta, da) = (25_000.0 / 256_000.0, 25_000.0f64.powi(2) / (2.0 * 256_000.0));
        let want_ms = (2.0 * ta + (100_000.0 - 2.0 * da) / 25_000.0) * 1e3;
        assert_relative_eq!(p.end(), want_ms, epsilon = 1e-9);
        assert_relative_eq!(p.position(p.end()), 100_000.0, epsilon = 1e-6);
        assert_relative_eq!(p.position(want_ms / 2.0), 50_000.0, epsilon = 1e-6);
        assert_relative_eq!(p.position(ta * 1e3), da, epsilon = 1e-6);
        // Too short for the speed: a triangle, same accel time as decel here.
        let t = Profile::new(10.0, 1000.0, 0.0, 25_000.0, 256_000.0, 256_000.0);
        let tt = 2.0 * (1000.0f64 / 256_000.0).sqrt() * 1e3;
        assert_relative_eq!(t.end(), 10.0 + tt, epsilon = 1e-9);
        assert_relative_eq!(t.position(10.0 + tt / 2.0), 500.0, epsilon = 1e-6);
        assert_eq!(t.direction(), -1.0);
        let z = Profile::new(5.0, 7.0, 7.0, 25_000.0, 256_000.0, 256_000.0);
        assert_eq!((z.end(), z.direction(), z.final_position()), (5.0, 0.0, 7.0));
    }

    #[test]
    fn stops_decelerate_or_cut_the_profile() {
        let p = Profile::new(0.0, 0.0, 100_000.0, 25_000.0, 256_000.0, 256_000.0);
        let mid = p.end() / 2.0;
        let s = p.stopped(mid, 256_000.0);
        let v = 25.0; // counts/ms at cruise
        assert_relative_eq!(s.final_position(), 50_000.0 + v * v / (2.0 * 0.256), epsilon = 1e-6);
        assert_relative_eq!(s.end(), mid + v / 0.256, epsilon = 1e-9);
        let a = p.aborted(mid);
        assert_relative_eq!(a.final_position(), 50_000.0, epsilon = 1e-6);
        assert_eq!(a.end(), mid);
    }

    #[test]
    fn status_bits_follow_the_reference() {
        let mut ax = Axis::new(2_524_480);
        assert_eq!(ax.status(0.0), 15 + 32, "motor off at power-up");
        ax.servo_here(0.0);
        assert_eq!(ax.status(0.0), 15, "TSB = 15 in the reference's example");
        ax.target = 2_600_000;
        ax.begin(0.0, 1);
        assert_eq!(ax.status(1.0) & 128, 128);
        ax.forward_limit = true;
        assert_eq!(ax.status(1.0) & 8, 0, "bit 3 clear while the forward limit is active");
        ax.lag = 20_000;
        assert!(ax.over_error_limit(1.0));
        assert_eq!(ax.status(1.0) & 64, 64);
        assert_eq!(accel_value(400_000.0), Some(399_360.0));
        assert_eq!(accel_value(1000.0), None);
    }
}
