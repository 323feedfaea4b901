//! The indices computed along a road: the International Roughness Index ([`iri`]), the ISO 2631-1
//! weightings with weighted RMS and VDV ([`comfort`]), the reporting-interval accounting both share
//! ([`interval`]), and the RIDE model's body-acceleration indices that combine them ([`ride`]).

pub mod comfort;
pub mod interval;
pub mod iri;
pub mod ride;
