//! The interaction-region supervisor: stiffness and spring anchor from the EE position.
