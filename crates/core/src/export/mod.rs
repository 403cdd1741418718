//! Files prrcal writes for people and controllers (and reads back).

pub mod galil;
pub mod joints_table;
pub mod params_file;
