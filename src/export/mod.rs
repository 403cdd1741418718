//! Files prrcal writes for people and controllers (and reads back).

pub mod params_file;
