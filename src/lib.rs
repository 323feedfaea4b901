//! twincar builds the same full car twice — the linear 7-DOF ride model and a rapier multibody
//! assembly — and checks that both builds agree.

pub mod baseline;
pub mod channels;
pub mod cli;
pub mod compare;
pub mod engine;
pub mod error;
pub mod frf;
pub mod harness;
pub mod indices;
pub mod io;
pub mod limits;
pub mod linear;
pub mod model;
pub mod modes;
pub mod parts;
pub mod report;
pub mod road;
pub mod scenario;
pub mod speed;
pub mod study;
pub mod sweep;
pub mod vehicle;
pub mod warning;
