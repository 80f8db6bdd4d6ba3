//! Motion control (Sec. III-A): the Cartesian outer loop ([`outer_loop`],
//! eqs. 11-13), the null-space objectives ([`objectives`], eqs. 15-16) and
//! the acceleration-level redundancy resolution with its weighting
//! ([`redundancy`], [`weighting`], eq. 14).

pub mod objectives;
pub mod outer_loop;
pub mod redundancy;
pub mod thrust_vectoring;
pub mod weighting;
