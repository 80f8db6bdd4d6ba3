//! Interaction control (Sec. III-B): where the EE is relative to the regions
//! around the person sets the apparent stiffness ([`supervisor`], [`region`],
//! [`stiffness`]), and the admittance filter bends the desired trajectory
//! into the compliant reference ([`admittance`], eqs. 17-18).

pub mod admittance;
pub mod region;
pub mod stiffness;
pub mod supervisor;
