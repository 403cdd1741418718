//! A Galil DMC-40x0 / DMC-41x3 controller over its Ethernet ASCII protocol: the reply
//! framing ([`reply`]), the two-handle link with its timeouts ([`link`]) and the axes as
//! typed commands ([`controller`]).

pub mod codes;
pub mod controller;
pub mod link;
pub mod reply;

pub use controller::{Axes, AxisStatus, Controller};
pub use link::{GALIL_PORT, Link, LinkError, LinkTimeouts, parse_address};
pub use reply::OtherHandle;
