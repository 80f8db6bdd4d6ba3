//! The paper's Table I, quoted as data (Sec. IV-A: max e_E'e_E of PSFL and
//! of the QP scheme under five 1 s pulses along x_W).

/// One numeric row of the paper's Table I.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperRow {
    /// External force, N.
    pub force_n: f64,
    /// PSFL's max squared pose error norm.
    pub psfl: f64,
    /// The QP scheme's.
    pub qp: f64,
}

/// The rows 5 to 9 N.
pub const TABLE_I: [PaperRow; 5] = [
    PaperRow {
        force_n: 5.0,
        psfl: 0.0,
        qp: 0.0,
    },
    PaperRow {
        force_n: 6.0,
        psfl: 127.2,
        qp: 0.9,
    },
    PaperRow {
        force_n: 7.0,
        psfl: 176.1,
        qp: 36.4,
    },
    PaperRow {
        force_n: 8.0,
        psfl: 190.5,
        qp: 132.7,
    },
    PaperRow {
        force_n: 9.0,
        psfl: 850.6,
        qp: 339.0,
    },
];

/// The last row, `>= 10 N`: PSFL unstable; the QP scheme "stable until 25 N".
pub const TABLE_I_LAST: (&str, &str, &str) = (">= 10 N", "unstable", "stable until 25 N");

/// The paper's PSFL limit (last stable amplitude), N.
pub const PSFL_LIMIT_N: f64 = 9.0;
/// The paper's QP limit, N.
pub const QP_LIMIT_N: f64 = 25.0;
