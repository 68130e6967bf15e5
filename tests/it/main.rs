//! Integration tests: one binary (`autotests = false`), modules per area.

#![allow(
    clippy::unwrap_used,
    clippy::print_stdout,
    clippy::needless_range_loop,
    clippy::type_complexity,
    missing_docs
)]

mod cli;
mod kinematics;
mod qgmm;
mod reference;
mod urdf_errors;
