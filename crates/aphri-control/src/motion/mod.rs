//! Motion control (Sec. III-A): the Cartesian outer loop ([`outer_loop`],
//! eqs. 11-13), the null-space objectives ([`objective`] the contract,
//! [`objectives`] the built-ins, [`null_space`] eq. 16) and
//! the acceleration-level redundancy resolution with its weighting
//! ([`redundancy`], [`weighting`], eq. 14).

pub mod null_space;
pub mod objective;
pub mod objectives;
pub mod outer_loop;
pub mod redundancy;
pub mod thrust_vectoring;
pub mod weighting;
