//! Admittance filter of eqs. (17)-(18), integrated on R^3 x SO(3).
