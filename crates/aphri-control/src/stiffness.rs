//! Stiffness laws: translational stiffness as a function of the signed distance to a region.
