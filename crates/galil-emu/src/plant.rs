//! What the controller drives: where the servo settles when a profile ends, and the tracker
//! that measures the stage (`tracker`). The simulated bench (`bench_plant`) and the instant test
//! harness (`emu`) each provide one.

/// One axis as a settle sees it (encoder counts).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AxisNow {
    /// This axis' profile has ended and its servo settles now.
    pub settling: bool,
    /// Where the profile ended (RP).
    pub commanded: i64,
    /// Where the axis would read without servo error: the command less any fault's
    /// shortfall; for an axis not settling, its encoder now.
    pub proposed: i64,
    /// The encoder when the move began.
    pub before: i64,
    /// The encoder's count at joint 0 (mm = (counts - zero) / counts per mm).
    pub zero: i64,
}

/// The machine behind the controller.
pub trait Plant {
    /// The settling axes reach their positions: the encoder reading of every axis after
    /// the settle (axes not settling keep theirs). `move_no` is the BG number of the move.
    fn settle(&mut self, move_no: usize, axes: &[AxisNow]) -> Vec<i64>;
    /// The chain axes settled in position at `now` (ms, simulated): the stage stands still.
    fn still(&mut self, _now: f64) {}
    /// A chain axis began to move.
    fn moving(&mut self, _now: f64) {}
    /// When the tracker next has something to do (ms, simulated); `None`: nothing.
    fn tracker_next(&self) -> Option<f64> {
        None
    }
    /// The tracker does what is due at `now`.
    fn tracker_advance(&mut self, _now: f64) {}
}
