//! Integration tests: one binary (`autotests = false`), modules per area.

#![allow(clippy::unwrap_used, clippy::print_stdout, missing_docs)]

mod cli;
mod kinematics;
mod reference;
mod urdf_errors;
